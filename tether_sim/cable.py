"""Bliek's nonlinear extensible cable, solved by the implicit box method with Newton-Raphson.

Frames and variables (docs/model.md §1). The tether moves in the vertical x-z plane of the ground
frame (x downwind, z up, origin at the anchor). It is described along its *unstretched* arc length
``s`` (0 at the anchor, ``L`` at the top) by four unknowns per node, ``Y = [u, v, phi, eps]``:

- ``u``, ``v`` (m/s): velocity of the cable material along the local tangent ``t = (cos phi, sin phi)``
  and normal ``n = (-sin phi, cos phi)`` (the tangent turned by +90 degrees, so dt/dphi = n);
- ``phi`` (rad): inclination of the tangent above the horizontal;
- ``eps`` (-): axial strain; tension ``T(eps)`` and axial force ``N(eps)``, see :func:`constitutive`.

The equations ``M(Y) dY/dt + K(Y) dY/ds + F(Y) = 0`` (per unit unstretched length) are

    m (u_t - v phi_t) - N_s         + w sin(phi) + D_t = 0     (tangential momentum, Eq. 1)
    m (v_t + u phi_t) - T phi_s     + w cos(phi) + D_n = 0     (normal momentum, Eq. 2)
    eps_t - u_s + v phi_s                              = 0     (compatibility, Eq. 3)
    (1+eps) phi_t - v_s - u phi_s                      = 0     (compatibility, Eq. 4, sign corrected)

with ``w = m g`` and drag ``D_t = c_t rho u_r|u_r| (1+eps)``, ``D_n = c_n rho v_r|v_r| (1+eps)``, where
``u_r``, ``v_r`` are the cable velocity relative to the air projected on ``t`` and ``n``. Eq. 4 carries
``+u phi_s``: the note prints ``-u phi_s``, which a curved cable in rigid translation violates.
``N = T = EA eps`` for a taut tether; a slack one is regularised (:func:`constitutive`). With a ground
(``sim.below_anchor: contact``, :class:`GroundContact`) its force per unit length joins ``F`` like the
weight, ``F1 += -f.t``, ``F2 += -f.n`` (:func:`ground_terms_into`; docs/model.md §1.4).

Discretisation (the note's Eq. 10, off-centred in time by ``theta``). Box ``j`` spans nodes ``a = j``
and ``b = j + 1`` and the time levels ``k`` (old) and ``k+1`` (new). Its four equations are

    [M(Y_a^theta) (Y_a^new - Y_a^old) + M(Y_b^theta) (Y_b^new - Y_b^old)] / (2 dt)
      + theta     K_new (Y_b^new - Y_a^new) / ds + (1 - theta) K_old (Y_b^old - Y_a^old) / ds
      + theta (F_a^new + F_b^new) / 2 + (1 - theta) (F_a^old + F_b^old) / 2 = 0,

where ``Y^theta = theta Y^new + (1-theta) Y^old`` (M is affine in Y, so this is the time-weighted
average of M that Eq. 10 prints) and ``K_level = (K(Y_a) + K(Y_b)) / 2`` at that level. At rest
(``Y^new = Y^old``, ``u = v = 0``) it reduces to ``K (Y_b - Y_a)/ds + (F_a + F_b)/2 = 0``, which is
exactly the system :mod:`tether_sim.statics` solves, so a static shape is a discrete equilibrium.

The 4(N-1) box equations are closed by two rows at the anchor (``u = v = 0``; on a tether reeled by the
winch at the anchor, ``u_0 = (1 + eps_0) L_dot``, ``v_0 = 0``: :func:`anchor_rows`) and two at the top
(the cable velocity equals a prescribed ground-frame velocity projected on the top node's axes).

The winch (docs/model.md §1.5): the nodes stay at fixed fractions of the deployed length ``L(t)``, the
material slides along them, and the box rows gain the moving grid's convective term ``c_j M (Y_b - Y_a)/ds``
(:func:`box_rows_into`); each level has its own spacing ``ds = L/(N-1)`` and reel speed ``L_dot``, carried
in a solver's own copy of the constants (``C_DS``/``C_DS_OLD``, ``C_REEL_NEW``/``C_REEL_OLD``).
Unknowns are ordered node by node, rows anchor-first, so the Jacobian is banded with five sub- and
five super-diagonals; it is factored by LU with partial pivoting done node by node on its 6 x 8
blocks (:func:`tether_sim.newton.box_lu`), never densely.

Wind and air density are sampled at the node positions (:func:`environment_into`). Node
positions are not unknowns: they are the trapezoidal integral of ``(1+eps) t`` from the anchor
(:func:`node_positions`). Each Newton iteration re-samples the environment at the positions of the
current iterate, so the converged step satisfies the fully coupled discrete equations; the Jacobian
leaves out that (weak, non-local) dependence, which keeps it banded at the cost of a slightly
slower than quadratic convergence when the wind varies in space.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .atmosphere import atmosphere_constants, density_at
from .jit import compiled, inlined
from .params import AtmosphereParams, Params
from .wind import SteadyWind, WindKernel, winds_into

Array = NDArray[np.float64]

U, V, PHI, EPS = 0, 1, 2, 3
BANDS = (5, 5)  # (lower, upper) bandwidth of the Jacobian

# Scales that make the Newton tolerances dimensionless: velocities in m/s, angles in rad,
# strain in units of 1e-3 (the working strain of a taut tether is of that order).
STRAIN_SCALE = 1.0e-3
STATE_SCALE = np.array([1.0, 1.0, 1.0, STRAIN_SCALE])


class CableSolverError(RuntimeError):
    """The box-scheme Newton iteration failed even after step subdivision.

    Attributes ``time_s`` (the time the step was meant to reach) and ``node`` (the node with the
    largest scaled residual or the first non-finite value) locate the failure.
    """

    def __init__(self, message: str, time_s: float, node: int) -> None:
        super().__init__(f"{message} (t = {time_s:.6g} s, node {node})")
        self.time_s = time_s
        self.node = node


@dataclass(frozen=True)
class GroundContact:
    """The unilateral ground of ``sim.below_anchor: contact`` (docs/model.md §1.4), SI units.

    Forces per unit *unstretched* length of tether (like the weight ``w``), ground frame (x along
    the ground, downwind; z up). ``height`` (m) is the ground level relative to the anchor.
    """

    height: float  # m, relative to the anchor (<= 0)
    stiffness: float  # N/m^2: k_g, normal force per metre of tether per metre of penetration
    onset: float  # m: delta, the penetration over which stiffness and damping fade in (C2)
    damping: float  # N s/m^2: c_g, normal force per metre of tether per m/s of penetration rate
    friction_coefficient: float  # -: mu
    friction_velocity: float  # m/s: v_f, the regularisation of mu N tanh(x_dot/v_f)

    def static_deflection(self, weight_per_length: float) -> float:
        """Penetration (m) of a straight horizontal tether of weight ``w`` (N/m) resting on the ground.

        ``k_g r(p) = w`` with ``r(p) = p - delta/2`` beyond the onset: ``p = w/k_g + delta/2``, or inside
        the onset (``w/k_g < delta/2``) the root of ``k_g delta (t^3 - t^4/2) = w``, ``t = p/delta``.
        """
        ratio = weight_per_length / self.stiffness
        if ratio >= 0.5 * self.onset:
            return ratio + 0.5 * self.onset
        t = 0.5
        for _ in range(60):  # Newton on t^3 - t^4/2 = ratio/delta, monotone on (0, 1)
            t -= (t**3 - 0.5 * t**4 - ratio / self.onset) / (3.0 * t**2 - 2.0 * t**3)
        return t * self.onset

    def surface(self, weight_per_length: float) -> float:
        """Height (m, relative to the anchor) of the contact surface, where the ground's force begins: the ground
        level plus the static deflection, so that a tether of weight ``w`` (N/m) resting on the ground sits at
        the ground level. The one definition (the compiled code reads it from ``C_GROUND_SURFACE``)."""
        return self.height + self.static_deflection(weight_per_length)

    def potential(self, penetration: Array) -> Array:
        """Contact energy (J per metre of tether) stored at ``penetration`` (m): ``k_g`` times the integral of r."""
        p = np.maximum(np.asarray(penetration, dtype=float), 0.0)
        d = self.onset
        t = np.minimum(p / d, 1.0)
        inside = d * d * (0.25 * t**4 - 0.1 * t**5)
        beyond = 0.5 * (p - 0.5 * d) ** 2 + 0.025 * d * d
        return self.stiffness * np.where(p < d, inside, beyond)


@dataclass(frozen=True)
class CableProperties:
    """Constants of the discretised tether, derived once from the parameter tree (SI units)."""

    length: float  # m, unstretched
    nodes: int
    ds: float  # m, unstretched node spacing
    mass_per_length: float  # kg/m
    weight_per_length: float  # N/m, m g
    axial_stiffness: float  # N, E_T A_T
    drag_coefficient_tangential: float  # m: c_t in D_t = c_t rho u_r|u_r| (1+eps), 1/2 C_Dt * ref length
    drag_coefficient_normal: float  # m: c_n in D_n = c_n rho v_r|v_r| (1+eps), 1/2 C_Dn * ref length
    tension_floor: float  # N, T_f of the slack regularisation
    slack_axial_stiffness: float  # N, k_c of the slack regularisation
    atmosphere: AtmosphereParams
    ground: GroundContact | None = None  # None: no ground (sim.below_anchor fail/warn, the note's model)

    @classmethod
    def from_params(cls, params: Params, length: float | None = None, nodes: int | None = None) -> CableProperties:
        """Derived constants; ``length``/``nodes`` override the parameters (winch pay-out, refinement)."""
        tether = params.tether
        length = tether.length if length is None else float(length)
        nodes = tether.nodes if nodes is None else int(nodes)
        if nodes < 3:
            raise ValueError(f"nodes = {nodes}: a tether needs at least 3 nodes")
        area = math.pi * tether.diameter**2 / 4.0
        axial_stiffness = tether.elastic_modulus * area
        reference = {"perimeter": math.pi * tether.diameter, "diameter": tether.diameter}
        ground = None
        if params.sim.below_anchor == "contact":
            g = params.ground
            ground = GroundContact(
                height=g.height,
                stiffness=g.normal_stiffness,
                onset=g.onset,
                damping=2.0 * g.damping_ratio * math.sqrt(g.normal_stiffness * tether.mass_per_length),
                friction_coefficient=g.friction_coefficient,
                friction_velocity=g.friction_velocity,
            )
        return cls(
            ground=ground,
            length=length,
            nodes=nodes,
            ds=length / (nodes - 1),
            mass_per_length=tether.mass_per_length,
            weight_per_length=tether.mass_per_length * params.environment.gravity,
            axial_stiffness=axial_stiffness,
            drag_coefficient_tangential=0.5 * tether.drag_tangential * reference[tether.drag_tangential_reference],
            drag_coefficient_normal=0.5 * tether.drag_normal * reference[tether.drag_normal_reference],
            tension_floor=tether.tension_floor,
            slack_axial_stiffness=tether.slack_axial_stiffness_ratio * axial_stiffness,
            atmosphere=params.atmosphere,
        )

    def constants(self) -> Array:
        """The tether as one float array for compiled code (indices ``C_*`` of this module), built once."""
        cached = self.__dict__.get("_constants")
        if cached is None:
            g = self.ground
            cached = np.array([
                self.ds, self.mass_per_length, self.weight_per_length, self.axial_stiffness,
                self.drag_coefficient_tangential, self.drag_coefficient_normal, self.tension_floor,
                self.slack_axial_stiffness,
                0.0 if g is None else 1.0,
                0.0 if g is None else g.height,
                0.0 if g is None else g.stiffness,
                1.0 if g is None else g.onset,
                0.0 if g is None else g.damping,
                0.0 if g is None else g.friction_coefficient,
                1.0 if g is None else g.friction_velocity,
                0.0 if g is None else g.surface(self.weight_per_length),
                self.ds, 0.0, 0.0,  # the old level's spacing and both levels' reel speeds: a fixed length
                float(self.nodes),
                self.length,
            ])
            object.__setattr__(self, "_constants", cached)
        return cached

    def atmosphere_constants(self) -> Array:
        """The atmosphere for compiled code (:func:`tether_sim.atmosphere.atmosphere_constants`)."""
        return atmosphere_constants(self.atmosphere)

    @property
    def arc_length(self) -> Array:
        """Unstretched arc length of every node (m), anchor first."""
        return np.linspace(0.0, self.length, self.nodes)

    @property
    def axial_wave_speed(self) -> float:
        """Axial (longitudinal) wave speed sqrt(EA/m) in unstretched arc length per second (m/s)."""
        return math.sqrt(self.axial_stiffness / self.mass_per_length)


# --------------------------------------------------------------------------------------------
# Constitutive law
# --------------------------------------------------------------------------------------------


# Width (in strain) of the smooth switch that turns the axial resistance of a slack stretch on
# below zero strain. 2e-5 is a tenth of the smallest working strain of interest (a few hundred N)
# yet puts the switch's tail at exp(-eps/2e-5) < 1e-9 of k_c above eps = 4e-4, i.e. nowhere near a
# taut tether.
SLACK_SWITCH_STRAIN = 2.0e-5

# Indices of CableProperties.constants(), the tether as compiled code sees it.
C_DS, C_MASS, C_WEIGHT, C_EA, C_DRAG_T, C_DRAG_N, C_FLOOR, C_SLACK = range(8)
# ... and the ground (GroundContact; C_GROUND = 0: no ground; C_GROUND_SURFACE: the contact surface's height, m,
# GroundContact.surface)
C_GROUND, C_GROUND_HEIGHT, C_GROUND_K, C_GROUND_ONSET, C_GROUND_C, C_GROUND_MU, C_GROUND_VF = range(8, 15)
C_GROUND_SURFACE = 15
# ... and the winch (docs/model.md §1.5): a step's old level has spacing C_DS_OLD and reel speed C_REEL_OLD (m/s),
# its new level C_DS and C_REEL_NEW. A solver's own copy of the constants carries them (step.StepSolver.reel_to);
# CableProperties.constants() itself is the fixed length, C_DS_OLD = C_DS and no reeling.
C_DS_OLD, C_REEL_OLD, C_REEL_NEW = 16, 17, 18
C_NODES = 19  # the number of nodes, N (a float here)
C_LENGTH = 20  # the new level's deployed unstretched length (m), as given: C_DS = C_LENGTH / (N - 1)


@dataclass(frozen=True)
class ConstitutiveTerms:
    """Tension and axial force of the tether at every node, with their strain derivatives.

    ``T`` is the tension (N): it enters the normal momentum equation (``T phi_s``), every load
    and every output. ``dN`` and ``d2N`` (N) are the first two strain derivatives of the axial
    force ``N`` of the tangential momentum equation (``N_s = dN eps_s``); ``N = T`` except in a
    slack stretch, see :func:`constitutive`.
    """

    T: Array
    dT: Array
    dN: Array
    d2N: Array


SOFTPLUS_SATURATION = 40.0
"""Beyond ``|x|`` = 40 the softplus and its derivatives are their limits in double precision: e^-40 is
4e-18, below half an ulp of 1 and of 40, so ``x + ln(1 + e^-x)`` rounds to ``x``, ``tanh(x/2)`` to
+-1 and ln(1 + e^x) to e^x (x < -40). A taut tether's strain is far in that range for both of the
constitutive law's switches, so skipping tanh and log1p there saves most of a node's arithmetic."""


@compiled
def _softplus(x: float) -> tuple[float, float, float]:
    """ln(1 + e^x) and its first two derivatives, overflow-free."""
    if x > SOFTPLUS_SATURATION:
        return x, 1.0, 0.0
    if x < -SOFTPLUS_SATURATION:
        return math.exp(x), 0.0, 0.0
    sig = 0.5 * (1.0 + math.tanh(0.5 * x))
    return max(x, 0.0) + math.log1p(math.exp(-abs(x))), sig, sig * (1.0 - sig)


@compiled
def constitutive_at(eps: float, axial_stiffness: float, floor: float, slack_stiffness: float) -> tuple[
        float, float, float, float]:
    """``(T, dT/deps, dN/deps, d2N/deps2)`` (N) at one strain: the law of :func:`constitutive`."""
    width = floor / axial_stiffness
    sp, sp1, sp2 = _softplus((eps - width) / width)
    T = floor + floor * sp
    dT = axial_stiffness * sp1
    d2T = (axial_stiffness / width) * sp2
    s = SLACK_SWITCH_STRAIN
    _, c1, c2 = _softplus(-eps / s)
    return T, dT, dT + slack_stiffness * c1, d2T - (slack_stiffness / s) * c2


@compiled
def _constitutive_into(eps: Array, c: Array, T: Array, dT: Array, dN: Array, d2N: Array) -> None:
    for j in range(eps.size):
        T[j], dT[j], dN[j], d2N[j] = constitutive_at(eps[j], c[C_EA], c[C_FLOOR], c[C_SLACK])


def constitutive(eps: Array, props: CableProperties) -> ConstitutiveTerms:
    """The regularised elastic law of a tether that cannot push.

    Tension: a smooth floor, ``T = T_f + EA d softplus((eps - T_f/EA)/d)`` with ``d = T_f/EA``:
    ``T >= T_f > 0`` always, and ``T = EA eps`` to within ``T_f exp(-(eps EA - T_f)/T_f)``, i.e.
    exactly once the tension exceeds a few ``T_f`` (10 N by default, against working tensions of
    thousands). The floor keeps the transverse wave speed ``sqrt(T/m)`` from vanishing.

    Axial force: ``N = T - k_c s softplus(-eps/s)`` (``s`` = :data:`SLACK_SWITCH_STRAIN`), i.e. a
    slack stretch resists further shortening with stiffness ``k_c``. A planar, bending-free cable
    cannot fold the length it has in excess; the box scheme carries it as axial shortening, and
    without a resistance the axial wave speed (and with it the box scheme's coupling between
    neighbouring nodes) would vanish, leaving a free checkerboard mode and a singular Newton
    matrix. The compression force acts along the tether in the axial equation only; the tension
    ``T`` the rest of the model and all outputs see stays ``>= T_f``.
    """
    values = np.asarray(eps, dtype=float)
    flat = np.ascontiguousarray(values).ravel()
    out = [np.empty(flat.size) for _ in range(4)]
    _constitutive_into(flat, props.constants(), *out)
    return ConstitutiveTerms(*(a.reshape(values.shape) for a in out))


def tension(eps: Array, props: CableProperties) -> Array:
    """Tension (N) at strain ``eps``: see :func:`constitutive`."""
    return constitutive(np.asarray(eps, dtype=float), props).T


def strain_for_tension(tension_n: float | Array, props: CableProperties) -> Array:
    """Inverse of :func:`tension`: the strain at which the tether carries ``tension_n`` (N > T_f)."""
    t = np.asarray(tension_n, dtype=float)
    floor = props.tension_floor
    if np.any(t <= floor):
        raise ValueError(
            f"tension {t!r} N: a static tether must carry more than the tension floor {floor:g} N"
        )
    width = floor / props.axial_stiffness
    y = (t - floor) / floor
    # inverse softplus, written to stay accurate for large y
    return width + width * (y + np.log(-np.expm1(-y)))


# --------------------------------------------------------------------------------------------
# Environment (wind and density at the nodes) and node positions
# --------------------------------------------------------------------------------------------


@compiled
def positions_into(Y: Array, ds: float, x: Array, z: Array) -> None:
    """Node positions (m, ground frame, anchor at the origin): trapezoidal integral of (1+eps) t ds."""
    half = 0.5 * ds
    x[0] = 0.0
    z[0] = 0.0
    stretch = 1.0 + Y[0, EPS]
    dx_prev, dz_prev = stretch * math.cos(Y[0, PHI]), stretch * math.sin(Y[0, PHI])
    for j in range(1, Y.shape[0]):
        stretch = 1.0 + Y[j, EPS]
        dx, dz = stretch * math.cos(Y[j, PHI]), stretch * math.sin(Y[j, PHI])
        x[j] = x[j - 1] + half * (dx_prev + dx)
        z[j] = z[j - 1] + half * (dz_prev + dz)
        dx_prev, dz_prev = dx, dz


@compiled
def drift_correction_into(target_x: float, target_z: float, top_x: float, top_z: float, correction_time: float,
                          gap: Array, correction: Array) -> None:
    """The top's drift correction: node positions are integrated from the anchor, so the integrated top
    drifts slowly from the point it follows at ``(target_x, target_z)`` (m, ground frame); its velocity is
    corrected by ``gap / correction_time`` (m/s, ``sim.position_correction_time`` in s).

    ``gap`` (3,): the gap (x, z) (m) from the top node at ``(top_x, top_z)`` to the target, and the largest
    gap's length so far (m, updated); ``correction`` (2,): the velocity correction (m/s, ground frame).
    """
    gap[0], gap[1] = target_x - top_x, target_z - top_z
    gap[2] = max(gap[2], math.hypot(gap[0], gap[1]))
    correction[0], correction[1] = gap[0] / correction_time, gap[1] / correction_time


@compiled
def grounded_length(c: Array, z: Array) -> float:
    """Unstretched length (m) of tether on the ground: the nodes below the contact surface, each with its
    share of the arc length (``ds``, half at the top; the anchor's half share when node 1 is on the ground
    and the anchor at the ground level, since the anchor then rests on node 1's ground force,
    :func:`ground_terms_into`). 0 without a ground. ``z``: node heights above the anchor (m)."""
    if c[C_GROUND] == 0.0:
        return 0.0
    surface = c[C_GROUND_SURFACE]
    n = z.size
    total = 0.0
    for j in range(1, n):
        if z[j] < surface:
            total += c[C_DS] * (0.5 if j == n - 1 else 1.0)
            if j == 1 and c[C_GROUND_HEIGHT] == 0.0:
                total += 0.5 * c[C_DS]
    return total


def node_positions(Y: Array, props: CableProperties) -> tuple[Array, Array]:
    """Node positions (m, ground frame, anchor at the origin): trapezoidal integral of (1+eps) t ds."""
    x, z = np.empty(Y.shape[0]), np.empty(Y.shape[0])
    positions_into(np.ascontiguousarray(Y, dtype=float), props.ds, x, z)
    return x, z


@compiled
def environment_into(x: Array, z: Array, t: float, wind: WindKernel, atmosphere: Array,
                     density: Array, wind_x: Array, wind_z: Array) -> None:
    """Density and the wind the tether sees (:func:`tether_sim.wind.winds_into`) at nodes (x, z) (m), time t (s)."""
    for j in range(x.size):
        density[j] = density_at(atmosphere, z[j])
    winds_into(wind, x, z, t, 0, wind_x, wind_z)


def uniform_wind(speed_x: float, speed_z: float = 0.0) -> SteadyWind:
    """A steady, uniform wind (m/s, ground frame)."""
    return SteadyWind(speed_x, speed_z)


# --------------------------------------------------------------------------------------------
# Node terms M, K, F and the box equations, one node and one box at a time (compiled)
# --------------------------------------------------------------------------------------------


@compiled
def node_terms_into(Y: Array, density: Array, wind_x: Array, wind_z: Array, c: Array, terms: Array) -> None:
    """K's pieces, F and dF/dY at every node: ``terms[j] = [T, dT, dN, d2N, F1, F2, dF1 (4), dF2 (4)]``.

    ``F1 = w sin(phi) + D_t``, ``F2 = w cos(phi) + D_n`` with the drag on the velocity relative to the
    air, ``u_r = u - W.t``, ``v_r = v - W.n``; ``dF/d[u, v, phi, eps]`` analytic (``d u_r/d phi = -W_n``,
    ``d v_r/d phi = +W_t``).
    """
    w = c[C_WEIGHT]
    for j in range(Y.shape[0]):
        u, v, phi, eps = Y[j, U], Y[j, V], Y[j, PHI], Y[j, EPS]
        cs, sn = math.cos(phi), math.sin(phi)
        wind_t = wind_x[j] * cs + wind_z[j] * sn  # wind along the tangent
        wind_n = -wind_x[j] * sn + wind_z[j] * cs  # wind along the normal
        ur = u - wind_t
        vr = v - wind_n
        stretch = 1.0 + eps
        ct = c[C_DRAG_T] * density[j]
        cn = c[C_DRAG_N] * density[j]
        T, dT, dN, d2N = constitutive_at(eps, c[C_EA], c[C_FLOOR], c[C_SLACK])
        terms[j, 0], terms[j, 1], terms[j, 2], terms[j, 3] = T, dT, dN, d2N
        terms[j, 4] = w * sn + ct * ur * abs(ur) * stretch
        terms[j, 5] = w * cs + cn * vr * abs(vr) * stretch
        terms[j, 6] = 2.0 * ct * abs(ur) * stretch
        terms[j, 7] = 0.0
        terms[j, 8] = w * cs - 2.0 * ct * abs(ur) * stretch * wind_n
        terms[j, 9] = ct * ur * abs(ur)
        terms[j, 10] = 0.0
        terms[j, 11] = 2.0 * cn * abs(vr) * stretch
        terms[j, 12] = -w * sn + 2.0 * cn * abs(vr) * stretch * wind_t
        terms[j, 13] = cn * vr * abs(vr)


# Columns of the node-terms table filled by node_terms_into ...
T_T, T_DT, T_DN, T_D2N, T_F1, T_F2, T_DF1, T_DF2 = 0, 1, 2, 3, 4, 5, 6, 10
# ... and by ground_terms_into: the ground's share G of F, dG/dY, and dG/d(height of the node; of node 1 for
# the anchor)
T_G1, T_G2, T_DG1, T_DG2, T_DG1Z, T_DG2Z = 14, 15, 16, 20, 24, 25
# ... and, in the anchor's row only, d(G1_0, G2_0)/d(u_1, v_1, phi_1): the anchor rests on node 1's ground force
T_DG0 = 26
NODE_TERMS = 32


@compiled
def ground_force_at(c: Array, height: float, z_dot: float, x_dot: float) -> tuple[
        float, float, float, float, float, float]:
    """The ground's force per unit unstretched length on a node at ``height`` (m, anchor frame), moving at
    ``(x_dot, z_dot)`` (m/s, ground frame): ``(f_x, f_z, df_x/dz, df_z/dz, df_x/dz_dot, df_z/dz_dot)`` plus,
    through :func:`ground_friction_slope`, the friction's ``x_dot`` derivative.

    Penetration ``p = h_g - z``, ``t = min(p/delta, 1)``, onset ``s = 3t^2 - 2t^3`` and
    ``r = delta (t^3 - t^4/2)`` (``t < 1``) or ``p - delta/2``: ``r' = s``, ``r'' = 6 t (1 - t)/delta``, so
    the normal force ``N = k_g r + c_g p_dot s`` is twice continuously differentiable in ``p`` (Newton
    keeps its quadratic convergence across the touchdown), and ``N = max(N, 0)``: no adhesion, the
    damping never pulls. Friction ``f_x = -mu N tanh(x_dot/v_f)``. All zero above the ground.
    """
    if c[C_GROUND] == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    p = c[C_GROUND_SURFACE] - height
    if p <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    delta = c[C_GROUND_ONSET]
    k, damping = c[C_GROUND_K], c[C_GROUND_C]
    if p < delta:
        t = p / delta
        onset = t * t * (3.0 - 2.0 * t)
        ramp = delta * t * t * t * (1.0 - 0.5 * t)
        d_onset = 6.0 * t * (1.0 - t) / delta
    else:
        onset, ramp, d_onset = 1.0, p - 0.5 * delta, 0.0
    p_dot = -z_dot
    normal = k * ramp + damping * p_dot * onset
    if normal <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    dn_dp = k * onset + damping * p_dot * d_onset
    dn_dz = -dn_dp  # dp/dz = -1
    dn_dzdot = -damping * onset  # dp_dot/dz_dot = -1
    slip = math.tanh(x_dot / c[C_GROUND_VF])
    mu = c[C_GROUND_MU]
    return -mu * normal * slip, normal, -mu * slip * dn_dz, dn_dz, -mu * slip * dn_dzdot, dn_dzdot


@compiled
def ground_friction_slope(c: Array, normal: float, x_dot: float) -> float:
    """d f_x / d x_dot (N s/m^2) of the friction ``-mu N tanh(x_dot/v_f)`` at normal force ``normal`` (N/m)."""
    slip = math.tanh(x_dot / c[C_GROUND_VF])
    return -c[C_GROUND_MU] * normal * (1.0 - slip * slip) / c[C_GROUND_VF]


@compiled
def ground_terms_into(Y: Array, base: Array, alpha: float, c: Array, anchor: bool, terms: Array) -> None:
    """The ground's share of F at every node into the ``T_G*`` columns of ``terms`` (zeros without a ground).

    The height at which node ``j`` meets the ground is ``z* = base[j] + alpha z_dot_j``, with the node's
    vertical velocity ``z_dot = u sin(phi) + v cos(phi)``: ``alpha = 0`` and ``base`` the node heights
    for a level on its own (the old level, the statics); ``alpha = theta dt`` and ``base = z^k + (1-theta)
    dt z_dot^k`` for the new level of a step, i.e. the trapezoidal (theta) time integral of the node's
    own velocity from its old height. That keeps the contact local to the node (its Jacobian inside
    the band) where the integrated position would depend on every node below. ``G1 = -f.t``,
    ``G2 = -f.n`` (F is the load moved to the left-hand side, as ``w sin(phi)``), ``f = (f_x, f_z)``
    the ground's force per unit unstretched length (:func:`ground_force_at`); ``dG/d[u, v, phi, eps]``
    analytic, ``dG/dz`` (at fixed ``Y``) for the statics' march.

    The anchor node is pinned at the tether's resting level on the ground, so its own penetration says
    nothing about the ground under the first box; it carries the normal force of node 1 (no friction:
    it does not move), in its own axes: the full ground reaction when the first box lies on the ground,
    none when the tether leaves the anchor upward (docs/model.md §1.4); an anchor above the ground level
    (``ground.height < 0``) has none. ``anchor``: the first
    row of ``Y`` is the anchor node (False for a stretch that starts higher up, as in the statics' march).
    """
    n = Y.shape[0]
    for j in range(n):
        for q in range(T_G1, NODE_TERMS):
            terms[j, q] = 0.0
    if c[C_GROUND] == 0.0:
        return
    normal_1 = 0.0
    dnormal_1 = (0.0, 0.0, 0.0)
    dnormal_1_dz = 0.0
    for j in range(1 if anchor else 0, n):
        u, v, phi = Y[j, U], Y[j, V], Y[j, PHI]
        cs, sn = math.cos(phi), math.sin(phi)
        z_dot = u * sn + v * cs
        x_dot = u * cs - v * sn
        fx, fz, dfx_dz, dfz_dz, dfx_dzd, dfz_dzd = ground_force_at(c, base[j] + alpha * z_dot, z_dot, x_dot)
        if fz == 0.0:
            continue
        dfx_dxd = ground_friction_slope(c, fz, x_dot)
        # total derivatives with respect to z_dot (through z* too) and x_dot
        dfx_zd = dfx_dzd + alpha * dfx_dz
        dfz_zd = dfz_dzd + alpha * dfz_dz
        # d(z_dot)/d[u, v, phi] = [sn, cs, x_dot]; d(x_dot)/d[u, v, phi] = [cs, -sn, -z_dot]
        dzd = (sn, cs, x_dot)
        dxd = (cs, -sn, -z_dot)
        terms[j, T_G1] = -(fx * cs + fz * sn)
        terms[j, T_G2] = fx * sn - fz * cs
        for q in range(3):
            dfx = dfx_zd * dzd[q] + dfx_dxd * dxd[q]
            dfz = dfz_zd * dzd[q]
            terms[j, T_DG1 + q] = -(dfx * cs + dfz * sn)
            terms[j, T_DG2 + q] = dfx * sn - dfz * cs
        # the rotation of t and n with phi
        terms[j, T_DG1 + PHI] += fx * sn - fz * cs
        terms[j, T_DG2 + PHI] += fx * cs + fz * sn
        terms[j, T_DG1Z] = -(dfx_dz * cs + dfz_dz * sn)
        terms[j, T_DG2Z] = dfx_dz * sn - dfz_dz * cs
        if j == 1:
            normal_1 = fz
            dnormal_1 = (dfz_zd * sn, dfz_zd * cs, dfz_zd * x_dot)
            dnormal_1_dz = dfz_dz
    if not anchor or c[C_GROUND_HEIGHT] < 0.0:  # (an anchor above the ground level has no ground under it)
        return
    # the anchor: node 1's normal force, in the anchor node's axes
    cs0, sn0 = math.cos(Y[0, PHI]), math.sin(Y[0, PHI])
    terms[0, T_G1] = -normal_1 * sn0
    terms[0, T_G2] = -normal_1 * cs0
    terms[0, T_DG1 + PHI] = -normal_1 * cs0
    terms[0, T_DG2 + PHI] = normal_1 * sn0
    for q in range(3):
        terms[0, T_DG0 + q] = -dnormal_1[q] * sn0
        terms[0, T_DG0 + 3 + q] = -dnormal_1[q] * cs0
    # the anchor's dG/dz columns hold the derivative with respect to the height of node 1
    terms[0, T_DG1Z] = -dnormal_1_dz * sn0
    terms[0, T_DG2Z] = -dnormal_1_dz * cs0


@compiled
def ground_base_into(Y_old: Array, z_old: Array, dt: float, theta: float, reel_old: float, reel_new: float,
                     base: Array) -> None:
    """``base`` (m) for :func:`ground_terms_into` at the new level: ``z* = base + theta dt z_dot^{k+1}``.

    The theta time integral of each node's own height rate from its old height ``z_old``: the material's
    ``z_dot = u sin(phi) + v cos(phi)``, minus, on a reeled tether, the grid's motion along it (a grid node
    slides along the material at ``c_j = L_dot (1 - j/(N-1))``, so its height moves by ``-c_j (1+eps) sin(phi)``
    besides; docs/model.md §1.5), taken at the old level's shape with the theta-weighted reel speed so that
    the contact stays local in the Jacobian.
    """
    n = Y_old.shape[0]
    reel = theta * reel_new + (1.0 - theta) * reel_old
    for j in range(n):
        cs, sn = math.cos(Y_old[j, PHI]), math.sin(Y_old[j, PHI])
        z_dot = Y_old[j, U] * sn + Y_old[j, V] * cs
        base[j] = z_old[j] + (1.0 - theta) * dt * z_dot
        if reel != 0.0:
            base[j] -= dt * reel * (1.0 - j / (n - 1)) * (1.0 + Y_old[j, EPS]) * sn


@compiled
def box_rows_into(Y: Array, Y_old: Array, terms: Array, old_rows: Array, mass: float, ds: float, dt: float,
                  theta: float, reel: float, R: Array, offset: int) -> None:
    """The 4 (N-1) box equations (the module docstring's Eq. 10) into ``R[offset:]``, box by box.

    ``old_rows`` (N-1, 4): the old level's share, :func:`old_level_rows`. ``terms``: the node terms at
    ``Y`` (:func:`node_terms_into`). ``dt = inf`` drops the time terms (the statics' equations).
    ``ds`` (m): the node spacing of the level ``Y``; ``reel`` (m/s): the winch's reel speed ``L_dot`` at
    that level, which adds the convective term ``c_j M(Y_mean) (Y_b - Y_a)/ds`` of the moving grid,
    ``c_j = L_dot (1 - xi_j)`` at the box's centre ``xi_j = (j + 1/2)/(N - 1)`` (docs/model.md §1.5;
    0 for a fixed length).
    """
    inv2dt = 1.0 / (2.0 * dt)
    boxes = Y.shape[0] - 1
    for j in range(boxes):
        row = offset + 4 * j
        time_0 = time_1 = time_2 = time_3 = 0.0
        for node in (j, j + 1):  # M(Y^theta) (Y^new - Y^old) at both nodes of the box
            yt_u = theta * Y[node, U] + (1.0 - theta) * Y_old[node, U]
            yt_v = theta * Y[node, V] + (1.0 - theta) * Y_old[node, V]
            yt_e = theta * Y[node, EPS] + (1.0 - theta) * Y_old[node, EPS]
            d_u = Y[node, U] - Y_old[node, U]
            d_v = Y[node, V] - Y_old[node, V]
            d_p = Y[node, PHI] - Y_old[node, PHI]
            d_e = Y[node, EPS] - Y_old[node, EPS]
            time_0 += mass * (d_u - yt_v * d_p)
            time_1 += mass * (d_v + yt_u * d_p)
            time_2 += d_e
            time_3 += (1.0 + yt_e) * d_p
        a, b = j, j + 1
        diff_u = Y[b, U] - Y[a, U]
        diff_v = Y[b, V] - Y[a, V]
        diff_p = Y[b, PHI] - Y[a, PHI]
        diff_e = Y[b, EPS] - Y[a, EPS]
        mean_u = 0.5 * (Y[a, U] + Y[b, U])
        mean_v = 0.5 * (Y[a, V] + Y[b, V])
        # K_level (Y_b - Y_a) with K_level = (K(Y_a) + K(Y_b)) / 2
        space_0 = -0.5 * (terms[a, T_DN] + terms[b, T_DN]) * diff_e
        space_1 = -0.5 * (terms[a, T_T] + terms[b, T_T]) * diff_p
        space_2 = -diff_u + mean_v * diff_p
        space_3 = -diff_v - mean_u * diff_p
        if reel != 0.0:
            # the grid moves along the material: + c_j M(Y_mean) (Y_b - Y_a), M affine in Y
            grid = reel * (1.0 - (j + 0.5) / boxes)
            mean_e = 0.5 * (Y[a, EPS] + Y[b, EPS])
            space_0 += grid * mass * (diff_u - mean_v * diff_p)
            space_1 += grid * mass * (diff_v + mean_u * diff_p)
            space_2 += grid * diff_e
            space_3 += grid * (1.0 + mean_e) * diff_p
        k = theta / ds
        # the distributed loads, weight, drag and ground alike, box-averaged: (F_a + F_b)/2
        load_1 = terms[a, T_F1] + terms[a, T_G1] + terms[b, T_F1] + terms[b, T_G1]
        load_2 = terms[a, T_F2] + terms[a, T_G2] + terms[b, T_F2] + terms[b, T_G2]
        R[row] = time_0 * inv2dt + k * space_0 + 0.5 * theta * load_1 + old_rows[j, 0]
        R[row + 1] = time_1 * inv2dt + k * space_1 + 0.5 * theta * load_2 + old_rows[j, 1]
        R[row + 2] = time_2 * inv2dt + k * space_2 + old_rows[j, 2]
        R[row + 3] = time_3 * inv2dt + k * space_3 + old_rows[j, 3]


@compiled
def old_level_rows(Y_old: Array, terms_old: Array, mass: float, ds: float, theta: float, reel: float, out: Array,
                   scratch: Array) -> None:
    """The old level's share of every box into ``out`` (N-1, 4): ``(1-theta) [K_old (Y_b-Y_a)/ds + (F_a+F_b)/2]``
    (with the moving grid's convective term at the old level's reel speed ``reel``, m/s, and spacing ``ds``).

    It is :func:`box_rows_into` at ``Y = Y_old`` with full weight (``theta = 1``) on that level and no
    time term (``dt = inf``), scaled by ``1 - theta``. ``scratch``: 4 (N-1) floats of work space.
    """
    out[:, :] = 0.0
    box_rows_into(Y_old, Y_old, terms_old, out, mass, ds, math.inf, 1.0, reel, scratch, 0)
    for j in range(Y_old.shape[0] - 1):
        for r in range(4):
            out[j, r] = (1.0 - theta) * scratch[4 * j + r]


@inlined  # called box by box: a call would cost more than the block (see jit.inlined)
def box_block(j: int, Y: Array, Y_old: Array, terms: Array, mass: float, ds: float, dt: float, theta: float,
              reel: float, J: Array) -> None:
    """d(box j's 4 equations)/d(Y_a, Y_b) at the new level into ``J`` (4, 8), analytic (``reel``: the
    new level's reel speed, m/s, of the moving grid's convective term, :func:`box_rows_into`)."""
    for r in range(4):
        for q in range(8):
            J[r, q] = 0.0
    inv2dt = 1.0 / (2.0 * dt)  # 0 for dt = inf (the statics)
    a, b = j, j + 1
    for offset, node in ((0, a), (4, b)):
        yt_u = theta * Y[node, U] + (1.0 - theta) * Y_old[node, U]
        yt_v = theta * Y[node, V] + (1.0 - theta) * Y_old[node, V]
        yt_e = theta * Y[node, EPS] + (1.0 - theta) * Y_old[node, EPS]
        d_p = Y[node, PHI] - Y_old[node, PHI]
        # time term: M(Y^theta) + theta * dM/dY . delta
        J[0, offset + U] += mass * inv2dt
        J[0, offset + PHI] += -mass * yt_v * inv2dt
        J[0, offset + V] += -theta * mass * d_p * inv2dt
        J[1, offset + V] += mass * inv2dt
        J[1, offset + PHI] += mass * yt_u * inv2dt
        J[1, offset + U] += theta * mass * d_p * inv2dt
        J[2, offset + EPS] += inv2dt
        J[3, offset + PHI] += (1.0 + yt_e) * inv2dt
        J[3, offset + EPS] += theta * d_p * inv2dt
        # source term: theta/2 d(F + G)/dY
        for q in range(4):
            J[0, offset + q] += 0.5 * theta * (terms[node, T_DF1 + q] + terms[node, T_DG1 + q])
            J[1, offset + q] += 0.5 * theta * (terms[node, T_DF2 + q] + terms[node, T_DG2 + q])
    if j == 0:  # the anchor node's ground force is node 1's (ground_terms_into)
        for q in range(3):
            J[0, 4 + q] += 0.5 * theta * terms[a, T_DG0 + q]
            J[1, 4 + q] += 0.5 * theta * terms[a, T_DG0 + 3 + q]
    # space term: theta/ds * d/dY [ K_mean (Y_b - Y_a) ]
    k = theta / ds
    diff_p = Y[b, PHI] - Y[a, PHI]
    diff_e = Y[b, EPS] - Y[a, EPS]
    mean_u = 0.5 * (Y[a, U] + Y[b, U])
    mean_v = 0.5 * (Y[a, V] + Y[b, V])
    t_mean = 0.5 * (terms[a, T_T] + terms[b, T_T])
    dn_mean = 0.5 * (terms[a, T_DN] + terms[b, T_DN])
    for offset, node, sign in ((0, a, -1.0), (4, b, 1.0)):
        # row 0: -dN_mean * diff_eps
        J[0, offset + EPS] += k * (-sign * dn_mean - 0.5 * terms[node, T_D2N] * diff_e)
        # row 1: -T_mean * diff_phi
        J[1, offset + PHI] += k * (-sign * t_mean)
        J[1, offset + EPS] += k * (-0.5 * terms[node, T_DT] * diff_p)
        # row 2: -diff_u + v_mean diff_phi
        J[2, offset + U] += k * (-sign)
        J[2, offset + V] += k * (0.5 * diff_p)
        J[2, offset + PHI] += k * (sign * mean_v)
        # row 3: -diff_v - u_mean diff_phi
        J[3, offset + V] += k * (-sign)
        J[3, offset + U] += k * (-0.5 * diff_p)
        J[3, offset + PHI] += k * (-sign * mean_u)
    if reel != 0.0:
        # the moving grid: k c_j d/dY [M(Y_mean) (Y_b - Y_a)]
        kg = k * reel * (1.0 - (j + 0.5) / (Y.shape[0] - 1))
        mean_e = 0.5 * (Y[a, EPS] + Y[b, EPS])
        for offset, sign in ((0, -1.0), (4, 1.0)):
            J[0, offset + U] += kg * mass * sign
            J[0, offset + V] += kg * mass * (-0.5 * diff_p)
            J[0, offset + PHI] += kg * mass * (-sign * mean_v)
            J[1, offset + V] += kg * mass * sign
            J[1, offset + U] += kg * mass * (0.5 * diff_p)
            J[1, offset + PHI] += kg * mass * (sign * mean_u)
            J[2, offset + EPS] += kg * sign
            J[3, offset + PHI] += kg * (1.0 + mean_e) * sign
            J[3, offset + EPS] += kg * 0.5 * diff_p


@compiled
def cable_band_into(Y: Array, Y_old: Array, terms: Array, mass: float, ds: float, dt: float, theta: float,
                    reel: float, ab: Array, diagonal_row: int) -> None:
    """The anchor and box rows of the Jacobian into banded storage ``ab[diagonal_row + i - j, j] = J[i, j]``.

    Rows are anchor-first (:func:`anchor_rows`, then 4 rows per box); the top rows are the caller's
    (they depend on what the top follows). ``ab`` is not cleared here. ``reel`` (m/s): the new level's
    reel speed.
    """
    ab[diagonal_row, 0] = 1.0  # anchor: u_0 - (1 + eps_0) L_dot = 0
    ab[diagonal_row - 3, 3] = -reel  # ... its strain column
    ab[diagonal_row, 1] = 1.0  # anchor: v_0 = 0
    block = np.empty((4, 8))
    for j in range(Y.shape[0] - 1):
        box_block(j, Y, Y_old, terms, mass, ds, dt, theta, reel, block)
        for r in range(4):
            i = 2 + 4 * j + r
            for q in range(8):
                col = 4 * j + q
                ab[diagonal_row + i - col, col] += block[r, q]


@compiled
def anchor_rows(Y: Array, reel: float) -> tuple[float, float]:
    """Anchor (drum exit) rows: the material leaves the fixed exit point along its tangent at the reel speed,
    ``u_0 = (1 + eps_0) L_dot`` (``reel`` = L_dot, unstretched m/s; the stretched material moves ``1 + eps``
    times faster), ``v_0 = 0``. A fixed length (``reel`` 0) pins the anchor node."""
    return Y[0, U] - (1.0 + Y[0, EPS]) * reel, Y[0, V]


@compiled
def top_rows(Y: Array, velocity_x: float, velocity_z: float) -> tuple[float, float]:
    """Top boundary rows: cable velocity minus the prescribed ground velocity in the top node's axes."""
    top = Y.shape[0] - 1
    c, s = math.cos(Y[top, PHI]), math.sin(Y[top, PHI])
    return (Y[top, U] - (velocity_x * c + velocity_z * s), Y[top, V] - (-velocity_x * s + velocity_z * c))


@compiled
def top_band_into(Y: Array, velocity_x: float, velocity_z: float, ab: Array, diagonal_row: int) -> None:
    """d(top rows)/d(top node): the rows ``n-2`` (u) and ``n-1`` (v) of :func:`top_rows` into banded storage."""
    n = 4 * Y.shape[0]
    c, s = math.cos(Y[-1, PHI]), math.sin(Y[-1, PHI])
    ab[diagonal_row + 2, n - 4] += 1.0  # d(row u)/du
    ab[diagonal_row, n - 2] += -(-velocity_x * s + velocity_z * c)  # d(row u)/dphi = -V_n
    ab[diagonal_row + 2, n - 3] += 1.0  # d(row v)/dv
    ab[diagonal_row + 1, n - 2] += velocity_x * c + velocity_z * s  # d(row v)/dphi = +V_t


# --------------------------------------------------------------------------------------------
# Around the step's rows: the top rows of a given velocity, the banded storage, the row scales, the end forces
# --------------------------------------------------------------------------------------------


def top_velocity_rows(Y_top: Array, velocity: Array) -> Array:
    """Top boundary rows: cable velocity minus the prescribed ground velocity in the node's axes."""
    return np.array(top_rows(np.ascontiguousarray(Y_top, dtype=float).reshape(1, 4), float(velocity[0]),
                             float(velocity[1])))


def dense_from_banded(ab: Array, bands: tuple[int, int] = BANDS) -> Array:
    """Expand banded storage to a dense matrix (for tests and diagnostics only)."""
    n = ab.shape[1]
    dense = np.zeros((n, n))
    lower, upper = bands
    for j in range(n):
        for i in range(max(0, j - upper), min(n, j + lower + 1)):
            dense[i, j] = ab[upper + i - j, j]
    return dense


@compiled
def residual_scale_into(mass: float, dt: float, out: Array) -> None:
    """Row weights that turn the residual into the units of the scaled update (anchor, boxes, top)."""
    boxes = (out.size - 4) // 4
    out[0] = out[1] = 1.0
    for j in range(boxes):
        out[2 + 4 * j] = dt / mass
        out[3 + 4 * j] = dt / mass
        out[4 + 4 * j] = dt / STRAIN_SCALE
        out[5 + 4 * j] = dt
    out[2 + 4 * boxes] = out[3 + 4 * boxes] = 1.0


@compiled
def end_force_at(tension_n: float, phi: float, top: bool) -> tuple[float, float]:
    """Force (N, ground frame) of the tether on what holds one of its ends, from that end's own tension
    (N) and tangent angle ``phi`` (rad): on the body at the top (``top``), ``-T t``; on the anchor/winch, ``+T t``."""
    sign = -1.0 if top else 1.0
    return sign * tension_n * math.cos(phi), sign * tension_n * math.sin(phi)


def end_forces(Y: Array, props: CableProperties) -> tuple[Array, Array]:
    """Forces (N, ground frame) of the tether on what holds its ends: on the body at the top,
    ``-T_top t_top``, and on the anchor/winch, ``+T_0 t_0`` (:func:`end_force_at`)."""
    T_top, T_anchor = (float(t) for t in tension(Y[[-1, 0], EPS], props))
    return (np.array(end_force_at(T_top, float(Y[-1, PHI]), True)),
            np.array(end_force_at(T_anchor, float(Y[0, PHI]), False)))
