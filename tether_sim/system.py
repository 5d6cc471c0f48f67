"""The aerostat and its tether advanced together: trim, then a monolithic implicit step.

Coupling. The hull's six states ``X = (X, Z, theta, u, w, q)`` (:mod:`tether_sim.hull`) join the
tether's ``4N`` unknowns in one Newton system per step, ``z = [Y_0 .. Y_{N-1}, X]``:

* the tether's box equations and anchor rows are those of :mod:`tether_sim.cable`;
* its two top rows make the top node move with the confluence point: the cable velocity equals
  ``v_CT(X^{k+1})`` (Eq. 22, corrected) projected on the top node's tangent and normal;
* six hull rows apply the same ``theta``-weighted scheme as the boxes,
  ``(X^{k+1} - X^k)/dt = theta f(X^{k+1}, F^{k+1}) + (1 - theta) f(X^k, F^k)``, where the tether
  force on the hull ``F = -T(eps_top) (cos phi_top, sin phi_top)`` comes from the top node itself.

At ``theta = 0.5`` the whole coupled step is the trapezoidal rule in time and second order; the
coupling adds no splitting error and no stability limit of its own. The Jacobian stays banded
(7 sub- and 7 super-diagonals): the top rows reach six columns into the hull block and the hull
rows reach back to the top node's angle and strain. Wind and density are sampled at the positions
of the current iterate (as in the tether alone); their dependence on position is left out of the
Jacobian. Positions of the tether nodes are integrated from the anchor; the integrated top drifts
slowly from the hull's confluence point, and the top velocity is corrected by
``gap / sim.position_correction_time``; the gap is measured every step.

Trim. In the mean wind at the hull, the hull's moment about the confluence point fixes its pitch,
the force balance the tether's top force (:func:`tether_sim.hull.trim`); the static tether is
marched from that force down to the anchor (:func:`tether_sim.statics.static_from_top`); the hull
then sits where the top node is, and the density (and, with a wind profile, the wind) at its
altitude feed back into the trim, iterated to a fixed point. That state is an equilibrium of the
coupled discrete system: the residual at t = 0 is round-off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .atmosphere import air_density
from .cable import (
    C_DS,
    C_EA,
    C_FLOOR,
    C_GROUND_HEIGHT,
    C_LENGTH,
    C_REEL_NEW,
    C_SLACK,
    EPS,
    PHI,
    STATE_SCALE,
    CableProperties,
    _constitutive_into,
    constitutive_at,
    drift_correction_into,
    end_force_at,
    grounded_length,
    positions_into,
)
from .hull import (
    HullModel,
    confluence_point_at,
    hull_lowest_point_at,
    relative_air_at,
    rotate,
    trim,
)
from .jit import compiled
from .params import Params
from .statics import StaticShape, anchor_clearance, static_from_top
from .step import (
    COUPLED_BANDS,
    HULL_STATES,
    ReelSegment,
    SolverSpec,
    StepFailureError,
    StepSolver,
    StepWork,
    advance_reeled,
)
from .telemetry import Telemetry
from .wind import MeanWind, WindField, WindKernel, WindModel
from .wind import limits as wind_limits
from .wind.kernel import winds_into

Array = NDArray[np.float64]

BANDS = COUPLED_BANDS
"""Bandwidths (lower, upper) of the coupled Jacobian."""

_HULL_UPDATE_SCALE = np.ones(HULL_STATES)  # m, m, rad, m/s, m/s, rad/s


RECORD_COLUMNS = (
    "t_s", "x_m", "z_m", "theta_rad", "u_mps", "w_mps", "q_radps", "tension_top_N", "tension_ground_N",
    "phi_top_rad", "phi_ground_rad", "lowest_node_m", "top_gap_m", "confluence_x_m", "confluence_z_m",
    "grounded_length_m", "tether_length_m", "reel_speed_mps", "hull_clearance_m",
)
"""What :meth:`CoupledSystem.run_recorded` records at every level: time (s); the hull's six states
(ground position of the mass centre, pitch, body velocities, pitch rate); the tensions at both ends;
the tether's end angles; the lowest tether node above the anchor (m, nodes 1 .. N-1; negative:
below it); the gap between the integrated top node and the confluence point; the confluence point;
the unstretched length of tether in contact with the ground (m, :func:`tether_sim.cable.grounded_length`; 0 without a
ground); the deployed unstretched length (m) and the winch's reel speed (m/s, + pays out); the height of the
hull's lowest point above the ground level (m, :func:`tether_sim.hull.hull_lowest_point_at` less
``ground.height``; the anchor's level without a ground): zero or less is a ground strike."""

RUN_CONVERGED, RUN_STEP_FAILED, RUN_BELOW_ANCHOR, RUN_HULL_STRUCK = 0, 1, 2, 3
# Where each of RECORD_COLUMNS is in a recorded row (its index by name, for compiled code and the readers of rows)
ROW_TIME = RECORD_COLUMNS.index("t_s")
ROW_HULL = RECORD_COLUMNS.index("x_m")  # then the other five hull states, in HULL_STATES order
ROW_TENSION_TOP = RECORD_COLUMNS.index("tension_top_N")
ROW_TENSION_GROUND = RECORD_COLUMNS.index("tension_ground_N")
ROW_PHI_TOP = RECORD_COLUMNS.index("phi_top_rad")
ROW_PHI_GROUND = RECORD_COLUMNS.index("phi_ground_rad")
ROW_LOWEST_NODE = RECORD_COLUMNS.index("lowest_node_m")
ROW_TOP_GAP = RECORD_COLUMNS.index("top_gap_m")
ROW_CONFLUENCE_X = RECORD_COLUMNS.index("confluence_x_m")
ROW_CONFLUENCE_Z = RECORD_COLUMNS.index("confluence_z_m")
ROW_GROUNDED_LENGTH = RECORD_COLUMNS.index("grounded_length_m")
ROW_TETHER_LENGTH = RECORD_COLUMNS.index("tether_length_m")
ROW_REEL_SPEED = RECORD_COLUMNS.index("reel_speed_mps")
ROW_HULL_CLEARANCE = RECORD_COLUMNS.index("hull_clearance_m")
assert RECORD_COLUMNS[ROW_HULL:ROW_HULL + HULL_STATES] == (
    "x_m", "z_m", "theta_rad", "u_mps", "w_mps", "q_radps")


@compiled
def hull_clearance_at(h: Array, c: Array, X: Array) -> float:
    """Height (m) of the hull's lowest point (:func:`tether_sim.hull.hull_lowest_point_at`) above the ground
    level (``ground.height``; the anchor's level without a ground) at hull state ``X``: zero or less is a
    ground strike."""
    return hull_lowest_point_at(h, X) - c[C_GROUND_HEIGHT]


@compiled
def record_level_into(state: Array, n_cable: int, c: Array, h: Array, t: float, x: Array, z: Array,
                      row: Array) -> None:
    """One row of :data:`RECORD_COLUMNS` for the level ``state = [Y, X]`` at time ``t`` (s)."""
    Y = state[:n_cable].reshape((n_cable // 4, 4))
    X = state[n_cable:]
    positions_into(Y, c[C_DS], x, z)
    top = Y.shape[0] - 1
    row[ROW_TIME] = t
    for i in range(HULL_STATES):
        row[ROW_HULL + i] = X[i]
    row[ROW_TENSION_TOP] = constitutive_at(Y[top, EPS], c[C_EA], c[C_FLOOR], c[C_SLACK])[0]
    row[ROW_TENSION_GROUND] = constitutive_at(Y[0, EPS], c[C_EA], c[C_FLOOR], c[C_SLACK])[0]
    row[ROW_PHI_TOP], row[ROW_PHI_GROUND] = Y[top, PHI], Y[0, PHI]
    lowest = np.inf
    for j in range(1, top + 1):
        lowest = min(lowest, z[j])
    row[ROW_LOWEST_NODE] = lowest
    ct_x, ct_z, _, _ = confluence_point_at(h, X)
    row[ROW_TOP_GAP] = math.hypot(ct_x - x[top], ct_z - z[top])
    row[ROW_CONFLUENCE_X], row[ROW_CONFLUENCE_Z] = ct_x, ct_z
    row[ROW_GROUNDED_LENGTH] = grounded_length(c, z)
    row[ROW_TETHER_LENGTH] = c[C_LENGTH]
    row[ROW_REEL_SPEED] = c[C_REEL_NEW]
    row[ROW_HULL_CLEARANCE] = hull_clearance_at(h, c, X)


@compiled
def _drift_into(state: Array, n_cable: int, c: Array, h: Array, correction_time: float, x: Array, z: Array,
                gap: Array, correction: Array) -> None:
    """The drift correction of the level ``state = [Y, X]``: the integrated top node follows the hull's
    confluence point (:func:`tether_sim.cable.drift_correction_into`; ``x``, ``z`` (N,) scratch)."""
    Y = state[:n_cable].reshape((n_cable // 4, 4))
    positions_into(Y, c[C_DS], x, z)
    top = Y.shape[0] - 1
    ct_x, ct_z, _, _ = confluence_point_at(h, state[n_cable:])
    drift_correction_into(ct_x, ct_z, x[top], z[top], correction_time, gap, correction)


@compiled
def _run_recorded(spec: SolverSpec, work: StepWork, history: tuple, state: Array, time: Array, step_ends: Array,
                  first: int, last: int, correction_time: float, wind: WindKernel, x: Array, z: Array,
                  correction: Array, gap: Array, rows: Array, row_offset: int, stop_below_anchor: bool,
                  iterations: NDArray[np.int64], same_wind: bool, reel_lengths: Array, reel_speeds: Array,
                  ) -> tuple[int, int]:
    """Steps ``first .. last - 1`` (to ``step_ends[k]``), recording level ``k + 1`` in ``rows[k + 1 - row_offset]``.

    Each step is :meth:`CoupledSystem.step`'s: the drift correction from the gap at the old level, then
    :func:`tether_sim.step.advance_reeled`, with a winch (``reel_lengths``/``reel_speeds`` not empty) to the
    deployed length and reel speed at ``step_ends[k]`` (a failed step leaves them as they were). Returns
    ``(next step, status)``: :data:`RUN_CONVERGED`,
    :data:`RUN_STEP_FAILED` (that step is for the caller to subdivide) or :data:`RUN_BELOW_ANCHOR`
    (the level just recorded has a node below the anchor and ``stop_below_anchor``) or
    :data:`RUN_HULL_STRUCK` (the level just recorded has the hull at or below the ground: the run
    cannot go on, whatever the ground policy of the tether).
    """
    n_cable = state.size - HULL_STATES
    c, h = spec.cable, spec.hull
    for k in range(first, last):
        t_old, t_new = time[0], step_ends[k]
        _drift_into(state, n_cable, c, h, correction_time, x, z, gap, correction)
        reeled = reel_lengths.size > 0
        converged, taken, _ = advance_reeled(spec, work, history, state, t_old, t_new, correction, wind,
                                             same_wind or k > first, reeled, reel_lengths[k] if reeled else 0.0,
                                             reel_speeds[k] if reeled else 0.0)
        iterations[0] += taken
        if not converged:
            return k, RUN_STEP_FAILED
        time[0] = t_new
        row = rows[k + 1 - row_offset]
        record_level_into(state, n_cable, c, h, t_new, x, z, row)
        if row[ROW_HULL_CLEARANCE] <= 0.0:
            return k + 1, RUN_HULL_STRUCK
        if stop_below_anchor and row[ROW_LOWEST_NODE] < 0.0:
            return k + 1, RUN_BELOW_ANCHOR
    return last, RUN_CONVERGED


# The layout of :func:`telemetry_into`'s output: first what is reported but not checked (it follows from
# the checked numbers and the wind), then the numbers :func:`tether_sim.messages.check_telemetry` checks,
# contiguous, so that one pass finds a non-finite one.
_T_ALPHA = 0  # the hull's angle of attack, rad (hull.relative_air_at)
_T_CONFLUENCE = 1  # confluence point (x, z), m
_T_WIND_HULL = 3  # wind at the hull (x, z), m/s
_T_WIND_ANCHOR = 5  # wind at the anchor (x, z), m/s
_T_CHECKED = 7  # from here on: checked for finiteness
_T_HULL = 7  # the six hull states (x, z, theta, u, w, q)
_T_HULL_VELOCITY = 13  # mass-centre velocity in the ground frame (x, z), m/s
_T_FORCE_HULL = 15  # force of the tether on the hull (x, z), N
_T_FORCE_ANCHOR = 17  # force of the tether on the anchor (x, z), N
_T_NODES = 19  # then N node tensions (N), then N (x, z) node positions (m), anchor first


@compiled
def telemetry_into(state: Array, n_cable: int, c: Array, h: Array, wind: WindKernel, t: float, x: Array,
                   z: Array, points: Array, winds: Array, out: Array) -> int:
    """What :class:`~tether_sim.telemetry.Telemetry` reports of the level ``state = [Y, X]`` at ``t`` (s),
    in ``out`` (layout: the ``_T_*`` offsets; ``7 + 12 + 3N`` numbers, SI units, ground frame).

    The physics is the existing helpers' (:func:`~tether_sim.cable.positions_into`,
    :func:`~tether_sim.hull.confluence_point_at`,
    :func:`~tether_sim.hull.rotate`, :func:`~tether_sim.hull.relative_air_at`,
    :func:`~tether_sim.wind.kernel.winds_into`), called once per step
    instead of through their array wrappers; the node tensions must be in ``out`` already (the caller
    runs :func:`~tether_sim.cable._constitutive_into`, the very compiled loop of
    :func:`~tether_sim.cable.constitutive`: inlined here, the tension law could round differently under
    fast-math). ``x``, ``z`` (N,), ``points`` (2, 2) and ``winds`` (2, 2) are scratch. Returns the
    index of the first non-finite checked number, or -1.
    """
    nodes = n_cable // 4
    Y = state[:n_cable].reshape((nodes, 4))
    X = state[n_cable:]
    top = nodes - 1
    positions_into(Y, c[C_DS], x, z)
    # the hull and the anchor in one evaluation of the wind, as the hull sees it (first_node -1)
    points[0, 0], points[0, 1], points[1, 0], points[1, 1] = X[0], 0.0, X[1], 0.0
    winds_into(wind, points[0], points[1], t, -1, winds[0], winds[1])
    cos_th, sin_th = math.cos(X[2]), math.sin(X[2])
    out[_T_ALPHA] = relative_air_at(cos_th, sin_th, X[3], X[4], winds[0, 0], winds[1, 0])[4]
    ct_x, ct_z, _, _ = confluence_point_at(h, X)
    out[_T_CONFLUENCE], out[_T_CONFLUENCE + 1] = ct_x, ct_z
    out[_T_WIND_HULL], out[_T_WIND_HULL + 1] = winds[0, 0], winds[1, 0]
    out[_T_WIND_ANCHOR], out[_T_WIND_ANCHOR + 1] = winds[0, 1], winds[1, 1]
    for i in range(HULL_STATES):
        out[_T_HULL + i] = X[i]
    out[_T_HULL_VELOCITY], out[_T_HULL_VELOCITY + 1] = rotate(cos_th, sin_th, X[3], X[4], False)
    tensions = out[_T_NODES:_T_NODES + nodes]  # filled by the caller (cable._constitutive_into)
    # the ends' own tension along their own tangent: on the hull -T t_top, on the anchor +T_0 t_0
    out[_T_FORCE_HULL], out[_T_FORCE_HULL + 1] = end_force_at(tensions[top], Y[top, PHI], True)
    out[_T_FORCE_ANCHOR], out[_T_FORCE_ANCHOR + 1] = end_force_at(tensions[0], Y[0, PHI], False)
    base = _T_NODES + nodes
    for j in range(nodes):
        out[base + 2 * j], out[base + 2 * j + 1] = x[j], z[j]
    for i in range(_T_CHECKED, out.size):
        if not math.isfinite(out[i]):
            return i
    return -1


class TrimError(RuntimeError):
    """No trimmed state: the hull has no stable pitch, or the tether would run below the anchor."""

    event = "no_trim"


class CoupledSolverError(RuntimeError):
    """The coupled step failed even after subdivision; ``time_s`` and ``where`` locate it."""

    event = "solver_failure"

    def __init__(self, message: str, time_s: float, where: str) -> None:
        super().__init__(f"{message} (t = {time_s:.6g} s, {where})")
        self.message, self.time_s, self.where = message, time_s, where

    def __reduce__(self) -> tuple[type, tuple[str, float, str]]:  # across processes (the parallel studies)
        return type(self), (self.message, self.time_s, self.where)


@dataclass(frozen=True)
class TrimState:
    """The trimmed aerostat and tether (ground frame, anchor at the origin, SI units)."""

    hull_state: Array  # (X, Z, theta, u, w, q), at rest
    tether: StaticShape
    wind_speed_at_hull: float  # m/s
    density_at_hull: float  # kg/m^3
    alpha: float  # rad
    iterations: int

    @property
    def pitch(self) -> float:
        return float(self.hull_state[2])

    @property
    def tension_top(self) -> float:
        return self.tether.tension_top

    @property
    def tension_ground(self) -> float:
        return self.tether.tension_ground


def solve_trim(params: Params, max_iterations: int = 60) -> TrimState:
    """Trim in the mean wind of ``params``, with density (and wind profile) at the hull's altitude.

    Raises :class:`TrimError` when the hull has no stable pitch or, without a ground (``sim.below_anchor``
    fail or warn), when the trimmed tether would pass below the anchor (blown down in strong wind: the
    note's model has no ground). With ``contact`` a blown-down tether lies on the ground from the anchor
    to its touchdown point.
    """
    model = HullModel.from_params(params)
    props = CableProperties.from_params(params)
    mean = MeanWind.from_params(params.wind)

    wind_on_tether = WindField(mean, reference_x=0.0)  # the mean wind alone: (U(z), 0)

    height = 0.9 * props.length
    previous = math.nan
    iterations = 0
    for _ in range(max_iterations):
        iterations += 1
        wind_speed = float(mean.speed_at(height))
        rho = float(air_density(params.atmosphere, height))
        hull_trim = trim(model, wind_speed, rho)
        if not hull_trim.success:
            raise TrimError(f"no trim at wind {wind_speed:g} m/s: {hull_trim.message}")
        if hull_trim.tension <= props.tension_floor:
            raise TrimError(
                f"at wind {wind_speed:g} m/s the hull pulls the tether with only {hull_trim.tension:.3g} N "
                f"(tension floor {props.tension_floor:g} N): nothing holds the tether up"
            )
        shape = static_from_top(props, hull_trim.tension, hull_trim.phi_top, wind_on_tether, top_height_guess=height)
        top = np.array([shape.x[-1], shape.z[-1]])
        cm = top - hull_trim.confluence_offset
        if abs(cm[1] - height) < 1e-9 * props.length and abs(wind_speed - previous) < 1e-12:
            break
        previous, height = wind_speed, float(cm[1])
    else:
        raise TrimError(f"trim did not settle in {max_iterations} density/altitude iterations")
    lowest = anchor_clearance(shape)
    if props.ground is not None:
        # with a ground the blown-down tether lies on it (statics.static_from_top found the touchdown);
        # only a shape through the ground is refused (touchdown below the anchor's level is not solved)
        depth = props.ground.height - lowest
        if depth > props.ground.static_deflection(props.weight_per_length) + 1e-3:
            raise TrimError(
                f"at wind {wind_speed:g} m/s the trimmed tether runs {depth:.2f} m below the ground level "
                f"{props.ground.height:g} m (a touchdown below the anchor's level is not solved by the statics)"
            )
    elif lowest < -1e-6 or shape.angle_ground < 0.0:
        raise TrimError(
            f"blown down: at wind {wind_speed:g} m/s the trimmed tether leaves the anchor "
            f"{math.degrees(shape.angle_ground):.2f} deg above the horizontal and runs {-lowest:.1f} m below it "
            "(the model has no ground)"
        )
    hull_state = np.array([cm[0], cm[1], hull_trim.theta, 0.0, 0.0, 0.0])
    return TrimState(hull_state, shape, wind_speed, rho, hull_trim.alpha, iterations)


class CoupledSystem:
    """Hull and tether stepped together (see the module docstring). Build with :meth:`at_trim`.

    ``wind`` is any :class:`~tether_sim.wind.WindModel` (mean wind, gust, turbulence, a recorded
    or streamed record); it can be replaced between steps with :meth:`set_wind`.
    """

    def __init__(self, params: Params, trim_state: TrimState, wind: WindModel) -> None:
        self.params = params
        self.sim = params.sim
        self.props = CableProperties.from_params(params)
        self.model = HullModel.from_params(params)
        self.trim = trim_state
        self.wind = wind
        self._n_cable = 4 * self.props.nodes
        self._update_scale = np.concatenate((np.tile(1.0 / STATE_SCALE, self.props.nodes), _HULL_UPDATE_SCALE))
        self._solver = StepSolver(self.props, self.sim.theta, self.sim.newton_tolerance,
                                  self.sim.newton_max_iterations, self.model)
        self.stats = self._solver.stats
        self._positions_x, self._positions_z = np.zeros(self.props.nodes), np.zeros(self.props.nodes)
        # constants and scratch of the per-step compiled calls, made once (they run after every node step)
        # (the solver's own tether constants: with a winch their spacing follows the deployed length)
        self._cable_constants, self._hull_constants = self._solver.spec.cable, self.model.constants()
        self._wind_points, self._wind_values = np.zeros((2, 2)), np.zeros((2, 2))
        self._terms = np.zeros((4, self.props.nodes))
        self.reset()

    @classmethod
    def at_trim(cls, params: Params, wind: WindModel | None = None, kind: str = "steady") -> CoupledSystem:
        """Trim (:func:`solve_trim`), then build the system; without ``wind``, the wind of ``params``
        of the given ``kind`` ('steady', 'gust', 'turbulence') with its reference at the trimmed hull.
        """
        trim_state = solve_trim(params)
        if wind is None:
            wind = WindField.from_params(
                params, hull_x0=float(trim_state.hull_state[0]), kind=kind, hull_z0=float(trim_state.hull_state[1])
            )
        return cls(params, trim_state, wind)

    # -- state --------------------------------------------------------------------------------
    def reset(self, start_time: float = 0.0) -> None:
        """Back to the trimmed state, at ``start_time`` (s; default 0)."""
        self.time = float(start_time)
        self._state = np.concatenate((self.trim.tether.Y.ravel(), self.trim.hull_state))  # the flat level [Y, X]
        self._solver.set_length(self.props.length)  # the trimmed length, at rest; forgets the predictor's history
        self.top_gap = np.zeros(2)
        self.top_gap_max = 0.0

    def set_wind(self, wind: WindModel) -> None:
        self.wind = wind

    @property
    def solver(self) -> StepSolver:
        """The step's work space and predictor history (:class:`tether_sim.step.StepSolver`)."""
        return self._solver

    @property
    def Y(self) -> Array:
        """The tether's state (N x 4; a view of the level: changing it changes the system)."""
        return self._state[: self._n_cable].reshape(-1, 4)

    @Y.setter
    def Y(self, value: Array) -> None:
        self._state[: self._n_cable] = np.asarray(value, dtype=float).ravel()

    @property
    def X(self) -> Array:
        """The hull's six states (a view of the level)."""
        return self._state[self._n_cable :]

    @X.setter
    def X(self, value: Array) -> None:
        self._state[self._n_cable :] = np.asarray(value, dtype=float)

    @property
    def state_vector(self) -> Array:
        """A copy of the whole state ``z = [Y_0 .. Y_{N-1}, X]`` (tether nodes, then the hull), as Newton sees it.

        Setting it replaces the state (same layout) and forgets the step history of the predictor.
        """
        return self._state.copy()

    @state_vector.setter
    def state_vector(self, z: Array) -> None:
        z = np.asarray(z, dtype=float)
        if z.shape != (self._n_cable + HULL_STATES,):
            raise ValueError(f"state vector of shape {z.shape}: expected ({self._n_cable + HULL_STATES},)")
        if not np.all(np.isfinite(z)):
            raise ValueError("state vector: expected finite values")
        self._state[:] = z
        self._solver.forget()  # a new state: the predictor must not extrapolate from the old trajectory

    @property
    def unknown_scales(self) -> Array:
        """Typical size of each unknown of :attr:`state_vector` (m/s, rad, strain x 1e-3; hull SI units)."""
        return 1.0 / self._update_scale

    # -- stepping -----------------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Deployed unstretched tether length (m) now."""
        return self._solver.length

    @property
    def reel_speed(self) -> float:
        """The winch's reel speed (m/s, + pays out) now."""
        return self._solver.reel_speed

    def node_positions(self) -> tuple[Array, Array]:
        """The tether's node positions now (m, ground frame, anchor first), at the current deployed length."""
        x, z = np.empty(self.props.nodes), np.empty(self.props.nodes)
        positions_into(self.Y, self._cable_constants[C_DS], x, z)
        return x, z

    def step(self, dt: float | None = None, row: Array | None = None, reel: tuple[float, float] | None = None) -> None:
        """Advance by ``dt`` (default ``sim.dt``), halving on failure up to ``sim.max_subdivisions``;
        with ``row`` (a row of :data:`RECORD_COLUMNS`), record the new level in it (:meth:`record`).
        ``reel``: the winch's deployed length (m) and reel speed (m/s) at the end of the step (None: the
        length stays); between the two ends the speed is linear in time (:class:`~tether_sim.step.ReelSegment`).

        The step itself is :func:`tether_sim.step.advance_reeled` (compiled), called here directly; only
        a step that does not converge at once goes through the Python subdivision
        (:meth:`tether_sim.step.StepSolver.subdivide`, on its halves). Raises :class:`CoupledSolverError`;
        the state is then unchanged.
        """
        dt = self.sim.dt if dt is None else float(dt)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r} s: expected a positive finite step")
        correction = self._drift_correction()
        kernel = self.wind.kernel()
        solver = self._solver
        t_old, t_new = self.time, self.time + dt
        segment = solver.reel_segment(t_old, t_new, reel)
        length, speed = (segment.length_new, segment.speed_new) if segment is not None else (0.0, 0.0)
        converged, iterations, worst = advance_reeled(
            solver.spec, solver.work, solver.history, self._state, t_old, t_new, correction, kernel,
            solver.same_wind(kernel), segment is not None, length, speed,
        )
        self.stats.newton_iterations += int(iterations)
        if converged:
            self.time = t_new
        else:  # nothing changed (advance_reeled's contract): the halves, through StepSolver.subdivide
            self._subdivide(StepFailureError(t_new, int(worst)), t_old, t_new, correction, kernel, segment)
        self.stats.steps += 1
        if row is not None:
            self.record(row)

    def _drift_correction(self) -> Array:
        """Measure the gap (m) between the confluence point and the integrated top node (:attr:`top_gap`,
        its largest :attr:`top_gap_max`); the top's velocity correction (m/s,
        :func:`tether_sim.cable.drift_correction_into`)."""
        # the compiled pieces called one by one from Python, each its own compiled entry: in one compiled function
        # (the recorded run's _drift_into) their inlined arithmetic may contract differently under fast-math
        # (tether_sim.jit.FAST_MATH), and this step is held bit for bit to the steps the wrappers take
        ct_x, ct_z, _, _ = confluence_point_at(self._hull_constants, self._state[self._n_cable :])
        x, z = self._positions_x, self._positions_z
        positions_into(self.Y, self._cable_constants[C_DS], x, z)
        gap, correction = np.array([*self.top_gap, self.top_gap_max]), np.zeros(2)
        drift_correction_into(ct_x, ct_z, float(x[-1]), float(z[-1]), self.sim.position_correction_time, gap,
                              correction)
        self.top_gap, self.top_gap_max = gap[:2].copy(), float(gap[2])
        return correction

    def _subdivide(self, failure: StepFailureError, t_old: float, t_new: float, correction: Array,
                   kernel: WindKernel, reel: ReelSegment | None = None) -> None:
        """The whole step failed (``failure``): its halves, each subdivided in turn up to ``sim.max_subdivisions``
        deep in all; restores the state and raises :class:`CoupledSolverError` if that fails."""
        def leaf(a: float, b: float) -> None:
            self._solver.advance(self._state, a, b, correction, kernel, reel)
            self.time = b

        try:
            self._solver.subdivide(self._state, leaf, t_old, t_new, self.sim.max_subdivisions, failed=failure)
        except StepFailureError as failed:
            self.time = t_old
            n = self._n_cable
            where = f"tether node {failed.index // 4}" if failed.index < n else f"hull state {failed.index - n}"
            raise CoupledSolverError("coupled Newton iteration did not converge", failed.time_s, where) from None

    def run_recorded(self, step_ends: Array, rows: Array, first: int = 0, last: int | None = None,
                     stop_below_anchor: bool = False, row_offset: int = 0,
                     reel: tuple[Array, Array] | None = None) -> tuple[int, int]:
        """Take steps ``first .. last - 1`` (to ``step_ends[k]``, s), recording level k+1 in ``rows[k+1-row_offset]``.

        ``reel``: the winch's deployed lengths (m) and reel speeds (m/s) at every ``step_ends[k]`` (None:
        the length stays).
        The same steps as :meth:`step` (a step that does not converge at once is subdivided there),
        taken in compiled code; ``rows`` has a row of :data:`RECORD_COLUMNS` for each level taken
        (``row_offset`` lets a run recorded chunk by chunk reuse one buffer). Returns
        ``(next step, status)``; status :data:`RUN_BELOW_ANCHOR` stops at the first level with a node
        below the anchor when ``stop_below_anchor``, :data:`RUN_HULL_STRUCK` at the first level with the
        hull at or below the ground (always). Raises :class:`CoupledSolverError` (the state
        is then that of the last step taken; its ``next_step`` is the step that failed, so the levels up to
        it are in ``rows``).
        """
        last = len(step_ends) if last is None else last
        # the compiled loop writes rows[k + 1 - row_offset] unchecked: a buffer too small would be overrun
        needed = last + 1 - row_offset
        if rows.ndim != 2 or rows.shape[1] != len(RECORD_COLUMNS) or (last > first and rows.shape[0] < needed):
            raise ValueError(f"rows of shape {rows.shape}: expected at least ({needed}, {len(RECORD_COLUMNS)}) "
                             f"(a row of RECORD_COLUMNS for each level up to {last})")
        if not 0 <= first <= last <= len(step_ends) or row_offset > first:
            raise ValueError(f"steps {first}..{last} (row offset {row_offset}): expected 0 <= row offset <= first "
                             f"<= last <= {len(step_ends)}")
        solver = self._solver
        time_now = np.array([self.time])
        gap = np.array([*self.top_gap, self.top_gap_max])
        iterations = np.zeros(1, dtype=np.int64)
        x, z, correction = self._positions_x, self._positions_z, np.zeros(2)
        reel_lengths, reel_speeds = (np.zeros(0), np.zeros(0)) if reel is None else (
            np.ascontiguousarray(reel[0], dtype=float), np.ascontiguousarray(reel[1], dtype=float))
        k = first
        status = RUN_CONVERGED
        while k < last:
            kernel = self.wind.kernel()
            k, status = _run_recorded(
                solver.spec, solver.work, solver.history, self._state, time_now, step_ends, k, last,
                self.sim.position_correction_time, kernel, x, z, correction, gap, rows, row_offset,
                stop_below_anchor, iterations, solver.same_wind(kernel), reel_lengths, reel_speeds,
            )
            self.stats.newton_iterations += int(iterations[0])
            iterations[0] = 0
            self.stats.steps += k - first
            self.time = float(time_now[0])
            self.top_gap, self.top_gap_max = gap[:2].copy(), float(gap[2])
            if status != RUN_STEP_FAILED:
                break
            try:  # subdivides, or raises CoupledSolverError
                self.step(float(step_ends[k]) - self.time,
                          reel=None if reel is None else (float(reel_lengths[k]), float(reel_speeds[k])))
            except CoupledSolverError as exc:
                exc.next_step = k  # type: ignore[attr-defined]  # levels up to k are recorded in rows
                raise
            self.record(rows[k + 1 - row_offset])
            time_now[0] = self.time
            gap[:2], gap[2] = self.top_gap, self.top_gap_max
            k += 1
            first = k
            status = RUN_CONVERGED
            if rows[k - row_offset, ROW_HULL_CLEARANCE] <= 0.0:
                return k, RUN_HULL_STRUCK
            if stop_below_anchor and rows[k - row_offset, ROW_LOWEST_NODE] < 0.0:
                return k, RUN_BELOW_ANCHOR
        return k, status

    def record(self, row: Array) -> None:
        """The current level as one row of :data:`RECORD_COLUMNS`."""
        record_level_into(self._state, self._n_cable, self._cable_constants, self._hull_constants, self.time,
                          self._positions_x, self._positions_z, row)

    # -- observation --------------------------------------------------------------------------
    def telemetry(self) -> Telemetry:
        """Everything the simulator reports now (see :class:`~tether_sim.telemetry.Telemetry`)."""
        return self.observe()[0]

    def observe(self) -> tuple[Telemetry, bool]:
        """:meth:`telemetry`, and whether every number :func:`~tether_sim.messages.check_telemetry` checks
        is finite (found in the same compiled pass, so that a front end checks the common case for free).

        Everything comes from one call of :func:`telemetry_into` into one new array; the node positions
        and tensions of the :class:`~tether_sim.telemetry.Telemetry` are views of it (a new array each
        call: an earlier telemetry never changes). The wind at the hull and at the anchor is the wind
        model's kernel as the hull sees it, as :meth:`WindModel.velocity` gives it; positions or a time
        outside the wind's limits raise its ValueError (:mod:`tether_sim.wind.limits`).
        """
        X = self._state[self._n_cable :]
        t = self.time
        hull_x, hull_z = float(X[0]), float(X[1])
        limit = wind_limits.MAX_ABS_POSITION_M
        if not (abs(hull_x) <= limit and abs(hull_z) <= limit and abs(t) <= wind_limits.MAX_ABS_TIME_S):
            # out of the wind's limits (or NaN): the wind model's own checks raise their message
            wind_limits.points(np.array([hull_x, 0.0]), np.array([hull_z, 0.0]))
            wind_limits.time(t)
        nodes = self.props.nodes
        out = np.empty(_T_NODES + 3 * nodes)
        terms = self._terms
        terms[0] = self._state[EPS : self._n_cable : 4]  # the strains, contiguous
        _constitutive_into(terms[0], self._cable_constants, out[_T_NODES : _T_NODES + nodes], *terms[1:])
        bad = telemetry_into(self._state, self._n_cable, self._cable_constants, self._hull_constants,
                             self.wind.kernel(), t, self._positions_x, self._positions_z, self._wind_points,
                             self._wind_values, out)
        v = out[:_T_NODES].tolist()  # Python floats, as the tuples of Telemetry carry them
        u, w = v[_T_HULL + 3], v[_T_HULL + 4]
        tensions = out[_T_NODES : _T_NODES + nodes]
        telemetry = Telemetry(
            time_s=t,
            hull_position_m=(v[_T_HULL], v[_T_HULL + 1]),
            pitch_rad=v[_T_HULL + 2],
            hull_velocity_mps=(v[_T_HULL_VELOCITY], v[_T_HULL_VELOCITY + 1]),
            pitch_rate_radps=v[_T_HULL + 5],
            body_velocity_mps=(u, w),
            alpha_deg=math.degrees(v[_T_ALPHA]),
            confluence_point_m=(v[_T_CONFLUENCE], v[_T_CONFLUENCE + 1]),
            tether_force_on_hull_N=(v[_T_FORCE_HULL], v[_T_FORCE_HULL + 1]),
            tether_force_on_anchor_N=(v[_T_FORCE_ANCHOR], v[_T_FORCE_ANCHOR + 1]),
            tension_top_N=float(tensions[-1]),
            tension_ground_N=float(tensions[0]),
            node_positions_m=out[_T_NODES + nodes :].reshape(nodes, 2),
            node_tensions_N=tensions,
            wind_at_hull_mps=(v[_T_WIND_HULL], v[_T_WIND_HULL + 1]),
            wind_at_anchor_mps=(v[_T_WIND_ANCHOR], v[_T_WIND_ANCHOR + 1]),
            tether_length_m=self._solver.length,
            reel_speed_mps=self._solver.reel_speed,
        )
        return telemetry, bad < 0
