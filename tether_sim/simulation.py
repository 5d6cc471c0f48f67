"""The simulation loop every front end shares: parameters -> wind -> coupled system -> steps -> outputs.

:class:`Simulation` is the one place that

* trims the aerostat and builds its wind (:meth:`tether_sim.system.CoupledSystem.at_trim`, which
  picks the frozen field's convection speed: the mean wind at the trimmed hull);
* takes the steps (the compiled :func:`tether_sim.step.implicit_step`, subdivided on failure by
  :func:`tether_sim.step.advance_subdivided`, the state restored when even that fails);
* applies the ground policy ``sim.below_anchor`` after every step, for the command line, the studies
  and the node alike (``contact``: the tether lies on the ground, whose force is part of the step's
  equations, and the time in contact and the grounded length are booked; without a ground, ``fail``:
  :class:`GroundClearanceError`; ``warn``: counted, warned once, carried on);
* produces the telemetry and the values behind ``/diagnostics``, and resets to trim.

:class:`StreamedSimulation` is the same loop driven by a wind measured at the anchor and arriving
sample by sample (the aerostat node's ``/wind``): it owns the streamed record and the policies that
go with it (which samples are refused, how much history is kept, when a step may be taken in fast
mode). Neither imports ROS: the node only translates messages and parameters to these calls.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .hull import air_data, body_to_ground
from .messages import ERROR, OK, WARN, DiagnosticStatus, NonFiniteError, check_telemetry
from .params import Params
from .step import HULL_STATES
from .system import (
    RECORD_COLUMNS,
    ROW_GROUNDED_LENGTH,
    ROW_HULL,
    ROW_HULL_CLEARANCE,
    ROW_LOWEST_NODE,
    ROW_TIME,
    RUN_CONVERGED,
    RUN_HULL_STRUCK,
    CoupledSolverError,
    CoupledSystem,
    TrimState,
    hull_clearance_at,
    solve_trim,
)
from .telemetry import Telemetry
from .winch import CommandResult, Winch, WinchProfile, winch_motions
from .wind import (
    WIND_MODELS,
    MeanWind,
    OneCosineGust,
    RecordedWind,
    StreamingWind,
    WindField,
    WindModel,
    convection_speed,
    wind_at_times,
)

Array = NDArray[np.float64]

TIMESERIES_COLUMNS = (
    "t_s",
    "x_m",
    "z_m",
    "pitch_deg",
    "u_mps",
    "w_mps",
    "q_degps",
    "alpha_deg",
    "tension_top_N",
    "tension_ground_N",
    "gust_w_mps",
    "vx_mps",
    "vz_mps",
    "confluence_x_m",
    "confluence_z_m",
    "tether_angle_top_deg",
    "tether_angle_ground_deg",
    "top_gap_m",
    "tether_length_m",
    "reel_speed_mps",
    "hull_clearance_m",
)
"""Columns of a recorded run (``timeseries.csv``): time; mass-centre position (ground frame); pitch
(nose-up +); body velocities u (forward), w (down); pitch rate; angle of attack; tensions at the hull
and at the anchor; the vertical gust at the hull's reference position; mass-centre velocity (ground
frame); confluence point; tether tangent angles above the horizontal at both ends; the distance
between the tether's integrated top node and the hull's confluence point; the deployed unstretched
tether length and the winch's reel speed (+ pays out); the height of the hull's lowest point above the
ground (:func:`tether_sim.hull.hull_lowest_point_at`: zero or less ends the run, :class:`HullStrikeError`)."""

PROGRESS_STEPS = 2000
"""Steps a recorded run takes in compiled code between two progress reports."""



class GroundClearanceError(RuntimeError):
    """The moving tether passed below the anchor (``sim.below_anchor: fail``): the note's model has no ground."""

    event = "below_anchor"


class HullStrikeError(RuntimeError):
    """The aerostat struck the ground: the lowest point of its hull reached the ground level.

    A physical end of the run, not a solver failure: the model has no hull-ground contact, so nothing
    after it is computed. ``time_s`` is the first level at or below the ground (s), ``vertical_speed_mps``
    the mass centre's vertical velocity there (m/s, up +), ``altitude_m`` the mass centre's height above
    the anchor (m).
    """

    event = "ground_strike"

    def __init__(self, time_s: float, vertical_speed_mps: float, altitude_m: float, pitch_deg: float) -> None:
        self.time_s, self.vertical_speed_mps = time_s, vertical_speed_mps
        self.altitude_m, self.pitch_deg = altitude_m, pitch_deg
        super().__init__(
            f"the aerostat struck the ground at t = {time_s:.2f} s, vertical speed {vertical_speed_mps:+.2f} m/s "
            f"(mass centre {altitude_m:.1f} m above the anchor, pitch {pitch_deg:+.1f} deg)"
        )

    def __reduce__(self) -> tuple[type, tuple[float, float, float, float]]:  # across processes
        return type(self), (self.time_s, self.vertical_speed_mps, self.altitude_m, self.pitch_deg)

    @classmethod
    def from_row(cls, row: Array) -> HullStrikeError:
        """The strike at a recorded level (a row of :data:`~tether_sim.system.RECORD_COLUMNS`)."""
        r = dict(zip(RECORD_COLUMNS, (float(v) for v in row), strict=True))
        vz = body_to_ground(r["theta_rad"], r["u_mps"], r["w_mps"])[1]
        return cls(r["t_s"], float(vz), r["z_m"], math.degrees(r["theta_rad"]))


class HullNearGroundWarning(UserWarning):
    """The hull came within its radius of the ground (its lowest point, hull.hull_lowest_point_at)."""


RUN_ENDING_ERRORS = (CoupledSolverError, GroundClearanceError, HullStrikeError)
"""What ends a recorded run part-way: the solver cannot go on, the tether passes below the anchor with no
ground, or the hull strikes the ground. :meth:`Simulation.run` books the levels before it and attaches them."""


@dataclass
class GroundReport:
    """The tether and the ground over a run: how often, when first and how deep a node went below the
    anchor's level (any policy; with ``contact`` a grounded node rests a few millimetres about it), and
    with ``sim.below_anchor: contact`` the time in contact (s, steps that ended with tether on the
    ground) and the grounded length (m, unstretched; largest and at the last level)."""

    levels: int = 0
    first_s: float | None = None
    deepest_m: float = 0.0
    lowest_m: float = math.inf  # the lowest tether node above the anchor at any level (m)
    hull_clearance_min_m: float = math.inf  # the hull's lowest point above the ground at any level (m)
    hull_near_ground_first_s: float | None = None  # first level with the hull within its radius of the ground
    contact_s: float = 0.0
    grounded_max_m: float = 0.0
    grounded_last_m: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "below_anchor_steps": self.levels,
            "below_anchor_first_s": self.first_s,
            "below_anchor_deepest_m": self.deepest_m,
            "tether_clearance_min_m": self.lowest_m,
            "ground_contact_s": self.contact_s,
            "grounded_length_max_m": self.grounded_max_m,
            "grounded_length_final_m": self.grounded_last_m,
            "hull_clearance_min_m": self.hull_clearance_min_m,
            "hull_near_ground_first_s": self.hull_near_ground_first_s,
        }


class ColumnStatistics:
    """Mean, population std, extremes and the times of the extremes of one column, accumulated in chunks.

    Chunks combine by Chan's pairwise update of the mean and the sum of squared deviations, so the
    result equals the whole-record figures to round-off whatever the chunking.
    """

    def __init__(self) -> None:
        self.count = 0
        self.mean = 0.0
        self._m2 = 0.0
        self.min = math.inf
        self.max = -math.inf
        self.time_of_min = math.nan
        self.time_of_max = math.nan

    def update(self, values: Array, times: Array) -> None:
        n = values.size
        if n == 0:
            return
        mean = float(np.mean(values))
        m2 = float(np.sum((values - mean) ** 2))
        total = self.count + n
        delta = mean - self.mean
        self.mean += delta * n / total
        self._m2 += m2 + delta * delta * self.count * n / total
        self.count = total
        i_min, i_max = int(np.argmin(values)), int(np.argmax(values))
        if values[i_min] < self.min:
            self.min, self.time_of_min = float(values[i_min]), float(times[i_min])
        if values[i_max] > self.max:
            self.max, self.time_of_max = float(values[i_max]), float(times[i_max])

    @property
    def std(self) -> float:
        """Population standard deviation (ddof 0)."""
        return math.sqrt(self._m2 / self.count) if self.count else math.nan


class RunStatistics(dict):
    """:class:`ColumnStatistics` of every recorded column over every level of a run, by column name."""

    def update(self, columns: dict[str, Array]) -> None:  # type: ignore[override]
        for name, values in columns.items():
            self.setdefault(name, ColumnStatistics()).update(values, columns["t_s"])


class Simulation:
    """The aerostat on its tether, from trim, stepped at ``sim.dt`` (see the module docstring).

    ``wind``: any :class:`~tether_sim.wind.WindModel`; without one, the wind of ``params`` of the
    given ``kind`` (:data:`~tether_sim.wind.WIND_MODELS`: 'steady', 'gust', 'turbulence'), its
    reference at the trimmed hull.
    """

    def __init__(self, params: Params, wind: WindModel | None = None, kind: str = "steady") -> None:
        self.params = params
        self.system = CoupledSystem.at_trim(params, wind=wind, kind=kind)
        self.dt = params.sim.dt
        self.ground_policy = params.sim.below_anchor
        self.fail_below_anchor = self.ground_policy == "fail"
        self.ground = GroundReport()
        self.statistics = RunStatistics()
        self.failure = ""
        self._row = np.zeros(len(RECORD_COLUMNS))
        self.winch = Winch(params.winch, params.tether.length)
        """The winch at the anchor (:mod:`tether_sim.winch`): braked at ``tether.length`` until commanded."""

    # -- state ----------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return self.system.time

    @property
    def steps(self) -> int:
        """Whole steps since t = 0."""
        return round(self.system.time / self.dt)

    @property
    def trim(self) -> TrimState:
        return self.system.trim

    @property
    def wind(self) -> WindModel:
        return self.system.wind

    def set_wind(self, wind: WindModel) -> None:
        self.system.set_wind(wind)

    def reset(self, start_time: float = 0.0) -> None:
        """Back to trim at ``start_time`` (s); forgets a failure and the ground report."""
        self.system.reset(start_time)
        self.winch.reset(self.params.tether.length, start_time)
        self.ground = GroundReport()
        self.failure = ""

    def command_winch(self, speed_mps: float, time_s: float | None = None) -> CommandResult:
        """A reel-speed command (m/s, + pays out) at ``time_s`` (s; default now): :meth:`Winch.command`
        (clipped to ``winch.max_speed``; ValueError for NaN/inf, the last valid command kept)."""
        return self.winch.command(speed_mps, self.time if time_s is None else time_s)

    # -- stepping -------------------------------------------------------------------------
    def step(self, dt: float | None = None) -> None:
        """One step (default ``sim.dt``), then the ground policy.

        Raises :class:`~tether_sim.system.CoupledSolverError` (state unchanged), :class:`HullStrikeError`
        (the step is taken: its level has the hull at or below the ground) or, with
        ``sim.below_anchor: fail``, :class:`GroundClearanceError` (the step is taken).
        """
        system = self.system
        t_old = system.time
        row = self._row
        winch = self.winch
        motion = winch.motion(t_old + (self.dt if dt is None else float(dt)))
        moving = motion.speed_mps != 0.0 or winch.state.speed_mps != 0.0
        system.step(dt, row, reel=(motion.length_m, motion.speed_mps) if moving else None)
        winch.accept(motion)
        # one level: the ground policy on its scalars (the batch form costs a dozen numpy calls a step)
        lowest = float(row[ROW_LOWEST_NODE])
        grounded = float(row[ROW_GROUNDED_LENGTH])
        below = lowest < 0.0
        self._book_ground(lowest, system.time - t_old if grounded > 0.0 else 0.0, grounded, grounded,
                          int(below), -lowest if below else 0.0, float(row[ROW_TIME]), -lowest)
        clearance = float(row[ROW_HULL_CLEARANCE])
        self._book_hull(clearance, float(row[ROW_TIME]))
        if clearance <= 0.0:
            raise HullStrikeError.from_row(row)

    def advance(self) -> Telemetry | None:
        """:meth:`step` for a front end that must keep running: the telemetry, or None after a failure.

        A solver failure, a ground strike of the hull, a pass below the anchor (``fail``), a non-finite
        state or any other exception sets :attr:`failure` (the reason) and holds the last good state until
        :meth:`reset`.
        """
        if self.failure:
            return None
        saved = self.system.state_vector, self.system.time, self.winch.state, self.system.solver.reel_snapshot()
        try:
            self.step()
            telemetry, finite = self.system.observe()
            if not finite:
                check_telemetry(telemetry)  # raises, naming the first non-finite number
        except CoupledSolverError as exc:
            self.failure = f"solver failure, holding the last good state (t = {self.time:.3f} s): {exc}"
            return None
        except Exception as exc:  # a ground strike, GroundClearanceError (fail), NonFiniteError, or a fault in the step
            self.system.state_vector, self.system.time = saved[0], saved[1]
            self.winch.accept(saved[2])
            self.system.solver.restore_reel(saved[3])
            kind = ("non-finite state, nothing published" if isinstance(exc, NonFiniteError)
                    else "ground strike" if isinstance(exc, HullStrikeError)
                    else "below the anchor" if isinstance(exc, GroundClearanceError)
                    else f"simulator error ({type(exc).__name__})")
            self.failure = f"{kind}, holding the last good state (t = {self.time:.3f} s): {exc}"
            return None
        return telemetry

    def telemetry(self) -> Telemetry:
        """Everything the simulator reports now (:class:`~tether_sim.telemetry.Telemetry`)."""
        return self.system.telemetry()

    def diagnostics(self) -> dict[str, str]:
        """The simulator's figures for ``/diagnostics`` (strings)."""
        stats = self.system.stats
        return {
            "time_s": f"{self.time:.3f}",
            "dt_s": f"{self.dt:g}",
            "steps": str(stats.steps),
            "newton_iterations": str(stats.newton_iterations),
            "subdivisions": str(stats.subdivisions),
            "ground_policy": self.ground_policy,
            "below_anchor_steps": str(self.ground.levels),
            "below_anchor_deepest_m": f"{self.ground.deepest_m:.2f}",
            "ground_contact_s": f"{self.ground.contact_s:.1f}",
            "grounded_length_m": f"{self.ground.grounded_last_m:.1f}",
            "hull_clearance_m": f"{self.hull_clearance():.2f}",
            "hull_clearance_min_m": f"{self.ground.hull_clearance_min_m:.2f}",
        }

    def hull_clearance(self) -> float:
        """The height (m) of the hull's lowest point above the ground level now (:data:`TIMESERIES_COLUMNS`'
        ``hull_clearance_m``; zero or less is a ground strike)."""
        system = self.system
        return float(hull_clearance_at(system.model.constants(), system.props.constants(), system.X))

    def winch_diagnostics(self) -> dict[str, str]:
        """The winch's state for ``/diagnostics`` (strings): length, speed, command, brake, limit, timeout."""
        state, winch = self.winch.state, self.winch
        return {
            "winch_length_m": f"{state.length_m:.3f}",
            "winch_speed_mps": f"{state.speed_mps:.3f}",
            "winch_command_mps": f"{winch.commanded_mps:.3f}",
            "winch_brake": "engaged" if state.brake else "released",
            "winch_limit": state.limit or "none",
            "winch_command_timeout": "timed out" if state.timed_out else "ok",
            "winch_commands_clipped": str(winch.clipped_commands),
            "winch_commands_refused": str(winch.refused_commands),
        }

    # -- recorded runs (the studies) ------------------------------------------------------
    def run(self, duration: float, start_time: float = 0.0, progress: Callable[[float], None] | None = None,
            telemetry_sink: Callable[[Telemetry], None] | None = None, record_every: int = 1,
            winch_profile: WinchProfile | None = None) -> dict[str, Array]:
        """From trim at ``start_time`` (s, <= 0, a whole number of steps) to ``duration`` (s).

        ``winch_profile``: the winch's reel-speed command against time (:class:`~tether_sim.winch.WinchProfile`,
        sampled at each step's start); None: the winch stays braked at ``tether.length``.

        Returns the :data:`TIMESERIES_COLUMNS` of every ``record_every``-th level (and the last one);
        :attr:`statistics` has the mean, std, extremes and their times of every column over *every*
        level, and :attr:`ground` the ground report. A run that ends part-way raises one of
        :data:`RUN_ENDING_ERRORS`, with the levels taken before it booked (statistics, ground report)
        and kept in the exception's ``partial_columns`` (the same columns as a finished run's).
        The steps run in compiled code (:meth:`~tether_sim.system.CoupledSystem.run_recorded`) in chunks
        of :data:`PROGRESS_STEPS`, recorded in one reused buffer, so memory grows only with the kept record; with a
        ``telemetry_sink`` (a bag being written) they are taken one at a time.
        """
        if not (isinstance(record_every, int) and record_every >= 1):
            raise ValueError(f"record_every = {record_every!r}: expected a whole number of steps >= 1")
        system = self.system
        self.reset(start_time)
        self.statistics = RunStatistics()
        n_steps = max(1, math.ceil((duration - start_time) / self.dt - 1e-9))
        step_ends = np.minimum(start_time + np.arange(1, n_steps + 1) * self.dt, duration)
        buffer = np.empty((PROGRESS_STEPS + 1, len(RECORD_COLUMNS)))
        kept: list[dict[str, Array]] = []
        reel = None
        if winch_profile is not None:
            lengths, speeds, _ = winch_motions(self.winch, winch_profile, step_ends)
            reel = (lengths, speeds)

        def take(levels: Array, first_level: int) -> None:
            """Book recorded levels ``first_level ..``: ground policy, statistics, the kept record."""
            # each level after the first ends a step: the steps' lengths, for the time in contact
            index = first_level + np.arange(levels.shape[0])
            durations = np.where(index == 0, 0.0, step_ends[np.maximum(index - 1, 0)]
                                 - np.where(index > 1, step_ends[np.maximum(index - 2, 0)], start_time))
            self._check_ground(levels, durations)
            columns = self._columns(levels)
            self.statistics.update(columns)
            keep = (index % record_every == 0) | (index == n_steps)
            kept.append({name: values[keep] for name, values in columns.items()})

        def record() -> dict[str, Array]:
            return {name: np.concatenate([chunk[name] for chunk in kept]) for name in TIMESERIES_COLUMNS}

        system.record(buffer[0])
        if telemetry_sink is not None:
            telemetry_sink(system.telemetry())
        take(buffer[:1], 0)
        k = first = 0
        try:
            while k < n_steps:
                first = k
                if telemetry_sink is None:
                    k, status = system.run_recorded(step_ends, buffer, k, min(k + PROGRESS_STEPS, n_steps),
                                                    stop_below_anchor=self.fail_below_anchor, row_offset=first,
                                                    reel=reel)
                else:
                    system.step(float(step_ends[k]) - system.time,
                                reel=None if reel is None else (float(reel[0][k]), float(reel[1][k])))
                    k += 1
                    system.record(buffer[1])
                    telemetry_sink(system.telemetry())
                    status = RUN_HULL_STRUCK if buffer[1, ROW_HULL_CLEARANCE] <= 0.0 else RUN_CONVERGED
                take(buffer[1 : k - first + 1], first + 1)
                if status == RUN_HULL_STRUCK:
                    raise HullStrikeError.from_row(buffer[k - first])
                if progress is not None:
                    progress(k / n_steps)
        except CoupledSolverError as exc:
            # the levels the compiled loop took before the step that failed are in the buffer: book them
            taken = getattr(exc, "next_step", first)
            if taken > first:
                take(buffer[1 : taken - first + 1], first + 1)
            exc.partial_columns = record()  # type: ignore[attr-defined]
            raise
        except (GroundClearanceError, HullStrikeError) as exc:
            exc.partial_columns = record()  # type: ignore[attr-defined]
            raise
        return record()

    def _check_ground(self, rows: Array, durations: Array) -> None:
        """The ground policy on recorded levels (``durations``: the steps that ended at them, s): with
        ``contact`` book the time in contact and the grounded length; without a ground count the levels
        below the anchor (``warn``, warned once) or stop (``fail``)."""
        lowest = rows[:, ROW_LOWEST_NODE]
        if not lowest.size:
            return
        clearance = rows[:, ROW_HULL_CLEARANCE]
        closest = int(np.argmin(clearance))
        self._book_hull(float(clearance[closest]), float(rows[closest, ROW_TIME]), rows[:, ROW_TIME], clearance)
        grounded = rows[:, ROW_GROUNDED_LENGTH]
        below = np.flatnonzero(lowest < 0.0)
        first = int(below[0]) if below.size else 0
        self._book_ground(float(np.min(lowest)), float(np.sum(durations[grounded > 0.0])), float(np.max(grounded)),
                          float(grounded[-1]), int(below.size), float(-lowest[below].min()) if below.size else 0.0,
                          float(rows[first, ROW_TIME]), float(-lowest[first]))

    def _book_hull(self, clearance_m: float, time_s: float, times: Array | None = None,
                   clearances: Array | None = None) -> None:
        """The hull's clearance above the ground (m) at a level at ``time_s`` (s), or the smallest of a batch of
        levels (``times``, ``clearances``): the smallest over the run, and a warning the first time the hull comes
        within its radius of the ground (a strike, clearance <= 0, is the caller's to raise)."""
        ground = self.ground
        ground.hull_clearance_min_m = min(ground.hull_clearance_min_m, clearance_m)
        radius = self.system.model.radius
        if clearance_m >= radius or ground.hull_near_ground_first_s is not None:
            return
        if times is not None and clearances is not None:
            near = int(np.flatnonzero(clearances < radius)[0])
            time_s, clearance_m = float(times[near]), float(clearances[near])
        ground.hull_near_ground_first_s = time_s
        warnings.warn(f"at t = {time_s:.2f} s the hull's lowest point is {clearance_m:.2f} m above the ground, "
                      f"within its radius ({radius:.2f} m)", HullNearGroundWarning, stacklevel=4)

    def _book_ground(self, lowest_m: float, contact_s: float, grounded_max_m: float, grounded_last_m: float,
                     below_levels: int, deepest_m: float, first_below_s: float, first_depth_m: float) -> None:
        """The ground policy on levels summed up: the lowest node (m), the time in contact (s), the largest
        and the last grounded length (m), how many levels are below the anchor, the deepest (m), and the
        first such level's time (s) and depth (m). :meth:`_check_ground` (a batch) and :meth:`step` (one
        level) both book here, so the policy has one form."""
        ground = self.ground
        ground.lowest_m = min(ground.lowest_m, lowest_m)
        ground.contact_s += contact_s
        ground.grounded_max_m = max(ground.grounded_max_m, grounded_max_m)
        ground.grounded_last_m = grounded_last_m
        if below_levels == 0:
            return
        if self.ground_policy == "contact":  # the ground holds the tether: a fact for the report
            if ground.levels == 0:
                ground.first_s = first_below_s
            ground.levels += below_levels
            ground.deepest_m = max(ground.deepest_m, deepest_m)
            return
        message = (
            f"at t = {first_below_s:.2f} s the tether runs {first_depth_m:.2f} m below the anchor "
            "(blown down; the model has no ground)"
        )
        if self.fail_below_anchor:
            raise GroundClearanceError(message)
        if ground.levels == 0:
            warnings.warn(message + "; carrying on (sim.below_anchor: warn)", stacklevel=4)
            ground.first_s = first_below_s
        ground.levels += below_levels
        ground.deepest_m = max(ground.deepest_m, deepest_m)

    def _columns(self, rows: Array) -> dict[str, Array]:
        """The :data:`TIMESERIES_COLUMNS` from the recorded levels (:data:`~tether_sim.system.RECORD_COLUMNS`)."""
        r = {name: rows[:, i] for i, name in enumerate(RECORD_COLUMNS)}
        t = r["t_s"]
        wind_x, wind_z = wind_at_times(self.wind.kernel(), r["x_m"], r["z_m"], t)
        alpha = air_data(rows[:, ROW_HULL:ROW_HULL + HULL_STATES].T, np.vstack((wind_x, wind_z)))[0]
        vx, vz = body_to_ground(r["theta_rad"], r["u_mps"], r["w_mps"])
        values = {
            "pitch_deg": np.degrees(r["theta_rad"]),
            "q_degps": np.degrees(r["q_radps"]),
            "alpha_deg": np.degrees(alpha),
            "gust_w_mps": self.wind.vertical_gust_at_reference(t),
            "vx_mps": vx,
            "vz_mps": vz,
            "tether_angle_top_deg": np.degrees(r["phi_top_rad"]),
            "tether_angle_ground_deg": np.degrees(r["phi_ground_rad"]),
        }
        return {name: np.ascontiguousarray(values.get(name, r.get(name)), dtype=float) for name in TIMESERIES_COLUMNS}


def winch_status(name: str, simulation: Simulation) -> DiagnosticStatus:
    """The winch's status for ``/diagnostics`` (``name``: the node's): ``"<name>: winch"``.

    WARN when the command timed out (no valid command for longer than ``winch.command_timeout``: the
    winch decelerates to rest and brakes) or when it is held at a length limit while commanded towards
    it; OK otherwise. The values are :meth:`Simulation.winch_diagnostics`.
    """
    winch = simulation.winch
    state, p = winch.state, winch.params
    if state.timed_out:
        level = WARN
        message = (f"command timed out (none valid for more than {p.command_timeout:g} s): "
                   + (f"brake engaged at {state.length_m:.2f} m" if state.brake
                      else f"decelerating, {state.speed_mps:+.3f} m/s"))
    elif state.limit:
        level = WARN
        bound = p.max_length if state.limit == "max" else p.min_length
        towards = "pay out" if state.limit == "max" else "haul in"
        message = (f"held at the {state.limit} length limit ({bound:g} m), brake engaged, while commanded to "
                   f"{towards} at {winch.commanded_mps:+.3f} m/s")
    else:
        level = OK
        message = (f"brake engaged at {state.length_m:.2f} m" if state.brake
                   else f"reeling at {state.speed_mps:+.3f} m/s (+ pays out), length {state.length_m:.2f} m")
    return DiagnosticStatus(level, f"{name}: winch", message, values=simulation.winch_diagnostics())


ANCHOR_WIND_MODELS = (*WIND_MODELS, "file")
"""What ``gust_node`` can publish: the parameter tree's wind models, or a recorded wind ('file')."""


def anchor_wind(params: Params, model: str, file: str = "") -> WindField | RecordedWind:
    """The wind an anemometer at the anchor measures: ``model`` of :data:`ANCHOR_WIND_MODELS`.

    The parameter tree's models have their reference at the anchor (a gust's front passes it at
    ``gust.start``) and are carried at :func:`tether_sim.wind.convection_speed` of the trimmed hull's
    height, as the simulator carries what it receives; 'file' is :meth:`RecordedWind.from_file`.
    Raises ValueError (a bad model or file) or :class:`~tether_sim.system.TrimError`.
    """
    if model not in ANCHOR_WIND_MODELS:
        raise ValueError(f"model = {model!r}: expected one of " + ", ".join(repr(m) for m in ANCHOR_WIND_MODELS))
    if model == "file":
        return RecordedWind.from_file(file)
    hull_z0 = None if params.wind.profile == "uniform" else float(solve_trim(params).hull_state[1])
    return WindField.from_params(params, hull_x0=0.0, kind=model, hull_z0=hull_z0)


def with_triggered_gust(wind: WindField | RecordedWind, params: Params, onset_time: float) -> WindField | RecordedWind:
    """``wind`` and the one-cosine gust of ``params.gust`` with its front at the anchor at ``onset_time`` (s)."""
    gust = params.gust
    return wind.with_gust(OneCosineGust(gust.speed, gust.length, onset_time, 0.0, wind.convection_speed))


class StreamedSimulation:
    """A :class:`Simulation` driven by the wind measured at the anchor, sample by sample (``/wind``).

    The record (:class:`~tether_sim.wind.StreamingWind`) is carried downwind to the hull and along the
    tether at the mean wind at the trimmed hull. Policies:

    * :meth:`receive` refuses a sample not later than the last one (and a front end refuses malformed
      ones first); after a refusal the simulator may step up to the refused stamp on the last good wind;
    * in fast mode a step to ``t`` is taken only once a sample at or after ``t`` is held
      (:meth:`wind_ready`), so a run is reproducible whatever the timing; :meth:`pump` is that
      lockstep protocol;
    * every 50 steps the record forgets what no tether node can need any more (:meth:`advance`).
    """

    HISTORY_EVERY_STEPS = 50

    def __init__(self, params: Params) -> None:
        self.simulation = Simulation(params)
        self.params = params
        self.x_hull = float(self.simulation.system.X[0])
        self.mean = MeanWind.from_params(params.wind)
        self.convection_speed = convection_speed(self.mean, float(self.simulation.system.X[1]))
        self.received = 0
        self.refused = 0
        self.last_refusal = ""
        self._refused_reported = 0
        self.initial_published = False
        self._new_wind()

    def _new_wind(self) -> None:
        self.wind = StreamingWind(self.mean, convection_speed=self.convection_speed, reference_x=self.x_hull,
                                  gusts_on_tether=self.params.wind.gusts_on_tether)
        self.simulation.set_wind(self.wind)
        self._refused_until = -math.inf

    @property
    def time(self) -> float:
        return self.simulation.time

    @property
    def failure(self) -> str:
        return self.simulation.failure

    def trim_summary(self) -> str:
        """One line on the trim: the hull's place (m), the top tension (N) and a gust's travel time to the hull (s)."""
        trim = self.simulation.trim
        return (f"trimmed at x = {self.x_hull:.1f} m, z = {trim.hull_state[1]:.1f} m, top tension "
                f"{trim.tension_top:.0f} N; a gust at the anchor reaches the hull "
                f"{self.x_hull / self.convection_speed:.1f} s later")

    def fail(self, where: str, exc: BaseException) -> None:
        """A front end's fault ``exc`` while ``where`` (e.g. 'publishing'): a failure like a solver's, the state
        held as it is (the last step completed or none was begun), reported until :meth:`reset`."""
        if not self.simulation.failure:
            self.simulation.failure = (f"simulator error ({type(exc).__name__} while {where}), holding the last good "
                                       f"state (t = {self.time:.3f} s): {exc}")

    # -- the winch --------------------------------------------------------------------------
    def command_winch(self, speed_mps: float, source: str) -> CommandResult:
        """A reel-speed command (m/s, + pays out) from ``source`` (e.g. the topic) now: :meth:`Winch.command`
        (clipped to ``winch.max_speed``; ValueError for NaN/inf; CommandSourceError while another source holds the
        winch)."""
        return self.simulation.winch.command(speed_mps, self.time, source)

    # -- the wind ---------------------------------------------------------------------------
    def receive(self, t: float, wind_x: float, wind_z: float) -> None:
        """Add the sample (m/s) measured at ``t`` (s, simulation time).

        Raises ValueError naming the reason if it is refused (out of range, or not after the last
        sample); the caller then books it with :meth:`refuse`.
        """
        if not self.wind.append(t, wind_x, wind_z):
            raise ValueError(f"stamp {t:.3f} s is not after the last sample ({self.wind.latest_time:.3f} s)")
        self.received += 1

    def refuse(self, t: float, reason: str) -> None:
        """Book a refused sample stamped ``t`` (s): the simulator may step past it on the last good wind."""
        self.received += 1
        self.refused += 1
        self.last_refusal = reason
        if math.isfinite(t):
            self._refused_until = max(self._refused_until, t)

    def wind_ready(self, t: float) -> bool:
        """True when the wind at the anchor up to ``t`` (s) is final (held, or refused past ``t``)."""
        return self.wind.covers(t) or self._refused_until >= t - 1e-9

    def shift_origin(self, shift: float) -> None:
        """Real time: step 0 is now, ``shift`` s after the node's start; the samples move to the new time axis."""
        old = self.wind
        self._new_wind()
        for t, wx, wz in zip(old.time[: len(old)], old.wind_x[: len(old)], old.wind_z[: len(old)], strict=True):
            self.wind.append(float(t) - shift, float(wx), float(wz))

    # -- stepping ---------------------------------------------------------------------------
    def advance(self) -> Telemetry | None:
        """One step (:meth:`Simulation.advance`), then the record's history policy."""
        telemetry = self.simulation.advance()
        if telemetry is not None and self.simulation.steps % self.HISTORY_EVERY_STEPS == 0:
            reach = max(abs(float(self.simulation.system.X[0])), self.x_hull)
            self.wind.discard_before(self.time - 1.5 * reach / self.convection_speed - 10.0)
        return telemetry

    def pump(self, publish: Callable[[Telemetry, int], bool], announce: Callable[[float], None],
             finished: Callable[[], bool]) -> None:
        """Fast mode: take every step whose wind is held, publishing each; announce the next step's time.

        ``publish(telemetry, steps)`` returns False to stop; ``announce(t)`` publishes the clock of the
        step to ``t`` (s) before it is taken; ``finished()`` is True when the run is over.
        """
        dt = self.simulation.dt
        while not self.failure:
            steps = self.simulation.steps
            if steps == 0 and not self.initial_published:
                if not self.wind_ready(0.0):
                    return
                self.initial_published = True
                if not publish(self.simulation.telemetry(), 0) or finished():
                    return
                announce(dt)
                continue
            if not self.wind_ready((steps + 1) * dt):
                return
            telemetry = self.advance()
            if telemetry is None or not publish(telemetry, steps + 1) or finished():
                return
            announce((steps + 2) * dt)

    def reset(self, restart_wind: bool) -> None:
        """Back to trim at t = 0; ``restart_wind``: forget the record too (fast mode: the clock restarts)."""
        self.simulation.reset()
        if restart_wind:
            self._new_wind()
        self._refused_until = -math.inf
        self.initial_published = False

    def statuses(self, name: str, mode: str, pacing: dict[str, str] | None, overruns: int) -> list[DiagnosticStatus]:
        """The simulator's, the wind input's and the winch's (:func:`winch_status`) statuses for
        ``/diagnostics`` (``name``: the node's)."""
        values = {"mode": mode, **self.simulation.diagnostics()}
        if pacing is not None:
            values.update(pacing)
            level = WARN if overruns else OK
            message = f"real time, {overruns} overruns in {pacing.get('steps', '0')} steps"
        else:
            level, message = OK, "fast mode (simulated time on /clock)"
        clearance, radius = self.simulation.hull_clearance(), self.simulation.system.model.radius
        if clearance < radius and level < WARN:
            level, message = WARN, (f"the hull's lowest point is {clearance:.2f} m above the ground, within its "
                                    f"radius ({radius:.2f} m)")
        if self.failure:
            level, message = ERROR, self.failure
        fresh = self.refused - self._refused_reported
        self._refused_reported = self.refused
        latest = self.wind.latest_time
        return [
            DiagnosticStatus(level, f"{name}: simulator", message, values=values),
            DiagnosticStatus(
                WARN if fresh else OK,
                f"{name}: wind input",
                f"{fresh} /wind messages refused since the last report" if fresh else "ok",
                values={
                    "received": str(self.received),
                    "refused": str(self.refused),
                    "last_refusal": self.last_refusal,
                    "latest_sample_time_s": "none" if latest is None else f"{latest:.3f}",
                },
            ),
            self._winch_status(name),
        ]

    def _winch_status(self, name: str) -> DiagnosticStatus:
        """:func:`winch_status`, with the command source in force (:meth:`Winch.source_in_force`)."""
        status = winch_status(name, self.simulation)
        winch = self.simulation.winch
        source = winch.source_in_force(self.time)
        values = {**status.values, "winch_command_source": source or "none",
                  "winch_commands_other_source": str(winch.foreign_commands)}
        message = f"{status.message}; commanded on {source}" if source else status.message
        return DiagnosticStatus(status.level, status.name, message, status.hardware_id, values)


__all__ = [
    "ANCHOR_WIND_MODELS",
    "PROGRESS_STEPS",
    "TIMESERIES_COLUMNS",
    "ColumnStatistics",
    "GroundClearanceError",
    "GroundReport",
    "RunStatistics",
    "Simulation",
    "StreamedSimulation",
    "anchor_wind",
    "winch_status",
    "with_triggered_gust",
]
