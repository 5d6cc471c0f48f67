"""Bliek's nonlinear extensible cable, solved by the implicit box method with Newton-Raphson.

Frames and variables (model.md §1). The tether moves in the vertical x-z plane of the ground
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
``N = T = EA eps`` for a taut tether; a slack one is regularised (:func:`constitutive`).

Discretisation (the note's Eq. 10, off-centred in time by ``theta``). Box ``j`` spans nodes ``a = j``
and ``b = j + 1`` and the time levels ``k`` (old) and ``k+1`` (new). Its four equations are

    [M(Y_a^theta) (Y_a^new - Y_a^old) + M(Y_b^theta) (Y_b^new - Y_b^old)] / (2 dt)
      + theta     K_new (Y_b^new - Y_a^new) / ds + (1 - theta) K_old (Y_b^old - Y_a^old) / ds
      + theta (F_a^new + F_b^new) / 2 + (1 - theta) (F_a^old + F_b^old) / 2 = 0,

where ``Y^theta = theta Y^new + (1-theta) Y^old`` (M is affine in Y, so this is the time-weighted
average of M that Eq. 10 prints) and ``K_level = (K(Y_a) + K(Y_b)) / 2`` at that level. At rest
(``Y^new = Y^old``, ``u = v = 0``) it reduces to ``K (Y_b - Y_a)/ds + (F_a + F_b)/2 = 0``, which is
exactly the system :mod:`tether_sim.statics` solves, so a static shape is a discrete equilibrium.

The 4(N-1) box equations are closed by two rows at the anchor (``u = v = 0``) and two at the top
(the cable velocity equals a prescribed ground-frame velocity projected on the top node's axes).
Unknowns are ordered node by node, rows anchor-first, so the Jacobian is banded with five sub- and
five super-diagonals; it is solved by banded LU (LAPACK ``gbsv``), never densely.

Wind and air density enter through an :class:`Environment` sampled at the node positions. Node
positions are not unknowns: they are the trapezoidal integral of ``(1+eps) t`` from the anchor
(:func:`node_positions`). Each Newton iteration re-samples the environment at the positions of the
current iterate, so the converged step satisfies the fully coupled discrete equations; the Jacobian
leaves out that (weak, non-local) dependence, which keeps it banded at the cost of a slightly
slower than quadratic convergence when the wind varies in space.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .atmosphere import air_density
from .newton import NewtonConvergenceError, NewtonSettings, newton_solve
from .params import AtmosphereParams, Params

Array = NDArray[np.float64]
WindFunction = Callable[[Array, Array, float], tuple[Array, Array]]
"""``wind(x, z, t) -> (W_x, W_z)``: air velocity (m/s, ground frame) at points x, z (m) at time t (s)."""

U, V, PHI, EPS = 0, 1, 2, 3
BANDS = (5, 5)  # (lower, upper) bandwidth of the Jacobian

# Scales that make the Newton tolerances dimensionless: velocities in m/s, angles in rad,
# strain in units of 1e-3 (the working strain of a taut tether is of that order).
_STATE_SCALE = np.array([1.0, 1.0, 1.0, 1.0e-3])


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
        return cls(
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


def _softplus(x: Array) -> tuple[Array, Array, Array]:
    """ln(1 + e^x) and its first two derivatives, overflow-free."""
    sig = 0.5 * (1.0 + np.tanh(0.5 * x))
    return np.logaddexp(0.0, x), sig, sig * (1.0 - sig)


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
    ea = props.axial_stiffness
    floor = props.tension_floor
    width = floor / ea
    sp, sp1, sp2 = _softplus((eps - width) / width)
    T = floor + floor * sp
    dT = ea * sp1
    d2T = (ea / width) * sp2
    k_c = props.slack_axial_stiffness
    s = SLACK_SWITCH_STRAIN
    _, c1, c2 = _softplus(-eps / s)
    return ConstitutiveTerms(T=T, dT=dT, dN=dT + k_c * c1, d2N=d2T - (k_c / s) * c2)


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


@dataclass(frozen=True)
class Environment:
    """Air density (kg/m^3) and wind (m/s, ground frame) at every node at one time level."""

    density: Array
    wind_x: Array
    wind_z: Array


def node_positions(Y: Array, props: CableProperties) -> tuple[Array, Array]:
    """Node positions (m, ground frame, anchor at the origin): trapezoidal integral of (1+eps) t ds."""
    stretch = 1.0 + Y[:, EPS]
    dx = stretch * np.cos(Y[:, PHI])
    dz = stretch * np.sin(Y[:, PHI])
    half = 0.5 * props.ds
    x = np.concatenate(([0.0], np.cumsum(half * (dx[:-1] + dx[1:]))))
    z = np.concatenate(([0.0], np.cumsum(half * (dz[:-1] + dz[1:]))))
    return x, z


def sample_environment(
    x: Array, z: Array, t: float, wind: WindFunction | None, atmosphere: AtmosphereParams
) -> Environment:
    """Wind and density at points (x, z) (m above the anchor) at time t (s)."""
    density = air_density(atmosphere, z)
    if wind is None:
        zeros = np.zeros_like(x)
        return Environment(density, zeros, zeros.copy())
    wind_x, wind_z = wind(x, z, t)
    wind_x = np.broadcast_to(np.asarray(wind_x, float), x.shape)
    wind_z = np.broadcast_to(np.asarray(wind_z, float), x.shape)
    return Environment(density, wind_x, wind_z)


def uniform_wind(speed_x: float, speed_z: float = 0.0) -> WindFunction:
    """A steady, uniform wind (m/s, ground frame)."""

    def wind(x: Array, z: Array, t: float) -> tuple[Array, Array]:
        return np.full_like(x, speed_x), np.full_like(x, speed_z)

    return wind


# --------------------------------------------------------------------------------------------
# Node terms M, K, F and their derivatives
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _NodeTerms:
    """K(Y) z pieces, F(Y) and dF/dY at every node of one time level (arrays of shape (N,))."""

    T: Array
    dT: Array
    dN: Array
    d2N: Array
    F1: Array
    F2: Array
    dF1: Array  # (N, 4): d F1 / d [u, v, phi, eps]
    dF2: Array  # (N, 4)


def _node_terms(Y: Array, env: Environment, props: CableProperties) -> _NodeTerms:
    u, v, phi, eps = Y[:, U], Y[:, V], Y[:, PHI], Y[:, EPS]
    c, s = np.cos(phi), np.sin(phi)
    wind_t = env.wind_x * c + env.wind_z * s  # wind along the tangent
    wind_n = -env.wind_x * s + env.wind_z * c  # wind along the normal
    ur = u - wind_t
    vr = v - wind_n
    stretch = 1.0 + eps
    ct = props.drag_coefficient_tangential * env.density
    cn = props.drag_coefficient_normal * env.density
    w = props.weight_per_length
    law = constitutive(eps, props)
    F1 = w * s + ct * ur * np.abs(ur) * stretch
    F2 = w * c + cn * vr * np.abs(vr) * stretch
    dF1 = np.zeros((len(u), 4))
    dF2 = np.zeros((len(u), 4))
    dF1[:, U] = 2.0 * ct * np.abs(ur) * stretch
    dF1[:, PHI] = w * c - 2.0 * ct * np.abs(ur) * stretch * wind_n  # d u_r / d phi = -W_n
    dF1[:, EPS] = ct * ur * np.abs(ur)
    dF2[:, V] = 2.0 * cn * np.abs(vr) * stretch
    dF2[:, PHI] = -w * s + 2.0 * cn * np.abs(vr) * stretch * wind_t  # d v_r / d phi = +W_t
    dF2[:, EPS] = cn * vr * np.abs(vr)
    return _NodeTerms(law.T, law.dT, law.dN, law.d2N, F1, F2, dF1, dF2)


def _m_times(Y: Array, Z: Array, m: float) -> Array:
    """M(Y) Z row by row, for arrays of nodes (M is affine in Y)."""
    out = np.empty_like(Z)
    out[:, 0] = m * (Z[:, U] - Y[:, V] * Z[:, PHI])
    out[:, 1] = m * (Z[:, V] + Y[:, U] * Z[:, PHI])
    out[:, 2] = Z[:, EPS]
    out[:, 3] = (1.0 + Y[:, EPS]) * Z[:, PHI]
    return out


def _k_mean_times(Ya: Array, Yb: Array, ta: _NodeTerms, tb: _NodeTerms, sa: slice, sb: slice) -> Array:
    """K_level (Y_b - Y_a) with K_level = (K(Y_a) + K(Y_b))/2, for every box."""
    diff = Yb - Ya
    mean = 0.5 * (Ya + Yb)
    out = np.empty_like(diff)
    out[:, 0] = -0.5 * (ta.dN[sa] + tb.dN[sb]) * diff[:, EPS]
    out[:, 1] = -0.5 * (ta.T[sa] + tb.T[sb]) * diff[:, PHI]
    out[:, 2] = -diff[:, U] + mean[:, V] * diff[:, PHI]
    out[:, 3] = -diff[:, V] - mean[:, U] * diff[:, PHI]
    return out


# --------------------------------------------------------------------------------------------
# The discrete system: residual and banded Jacobian
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OldLevel:
    """Everything the box equations need from time level k (computed once per step)."""

    Y: Array
    space_and_source: Array  # (N-1, 4): (1-theta) [K_old (Y_b - Y_a)/ds + (F_a + F_b)/2]

    @classmethod
    def build(cls, Y: Array, env: Environment, props: CableProperties, theta: float) -> OldLevel:
        terms = _node_terms(Y, env, props)
        a, b = slice(0, -1), slice(1, None)
        space = _k_mean_times(Y[a], Y[b], terms, terms, a, b) / props.ds
        source = np.zeros_like(space)
        source[:, 0] = 0.5 * (terms.F1[a] + terms.F1[b])
        source[:, 1] = 0.5 * (terms.F2[a] + terms.F2[b])
        return cls(Y=Y.copy(), space_and_source=(1.0 - theta) * (space + source))


def top_velocity_rows(Y_top: Array, velocity: Array) -> Array:
    """Top boundary rows: cable velocity minus the prescribed ground velocity in the node's axes."""
    c, s = math.cos(Y_top[PHI]), math.sin(Y_top[PHI])
    vx, vz = velocity
    return np.array([Y_top[U] - (vx * c + vz * s), Y_top[V] - (-vx * s + vz * c)])


def residual(
    Y: Array,
    old: OldLevel,
    env: Environment,
    props: CableProperties,
    dt: float,
    theta: float,
    top_velocity: Array,
) -> Array:
    """The 4N equations of one step (anchor rows, box rows, top rows), for the new level ``Y``."""
    return residual_and_terms(Y, old, env, props, dt, theta, top_velocity)[0]


def residual_and_terms(
    Y: Array,
    old: OldLevel,
    env: Environment,
    props: CableProperties,
    dt: float,
    theta: float,
    top_velocity: Array,
) -> tuple[Array, _NodeTerms]:
    """:func:`residual`, and the node terms it computed (the Jacobian at the same ``Y`` reuses them)."""
    terms = _node_terms(Y, env, props)
    a, b = slice(0, -1), slice(1, None)
    Y_theta = theta * Y + (1.0 - theta) * old.Y
    delta = Y - old.Y
    m = props.mass_per_length
    boxes = (_m_times(Y_theta[a], delta[a], m) + _m_times(Y_theta[b], delta[b], m)) / (2.0 * dt)
    boxes += theta * _k_mean_times(Y[a], Y[b], terms, terms, a, b) / props.ds
    boxes[:, 0] += 0.5 * theta * (terms.F1[a] + terms.F1[b])
    boxes[:, 1] += 0.5 * theta * (terms.F2[a] + terms.F2[b])
    boxes += old.space_and_source
    return np.concatenate((Y[0, :2], boxes.ravel(), top_velocity_rows(Y[-1], top_velocity))), terms


def box_jacobian(
    Y: Array,
    old: OldLevel,
    env: Environment,
    props: CableProperties,
    dt: float,
    theta: float,
    terms: _NodeTerms | None = None,
) -> Array:
    """d(box equations)/d(Y_a, Y_b) at the new level: shape (N-1, 4, 8), analytic.

    ``terms``: the node terms at ``Y`` (from :func:`residual_and_terms`), computed if not given.
    """
    if terms is None:
        terms = _node_terms(Y, env, props)
    n_boxes = props.nodes - 1
    m = props.mass_per_length
    a, b = slice(0, -1), slice(1, None)
    Y_theta = theta * Y + (1.0 - theta) * old.Y
    delta = Y - old.Y
    J = np.zeros((n_boxes, 4, 8))
    inv2dt = 1.0 / (2.0 * dt)
    for offset, side in ((0, a), (4, b)):
        Yt, d = Y_theta[side], delta[side]
        # time term: M(Y^theta) + theta * dM/dY . delta
        J[:, 0, offset + U] += m * inv2dt
        J[:, 0, offset + PHI] += -m * Yt[:, V] * inv2dt
        J[:, 0, offset + V] += -theta * m * d[:, PHI] * inv2dt
        J[:, 1, offset + V] += m * inv2dt
        J[:, 1, offset + PHI] += m * Yt[:, U] * inv2dt
        J[:, 1, offset + U] += theta * m * d[:, PHI] * inv2dt
        J[:, 2, offset + EPS] += inv2dt
        J[:, 3, offset + PHI] += (1.0 + Yt[:, EPS]) * inv2dt
        J[:, 3, offset + EPS] += theta * d[:, PHI] * inv2dt
        # source term: theta/2 dF/dY
        J[:, 0, offset : offset + 4] += 0.5 * theta * terms.dF1[side]
        J[:, 1, offset : offset + 4] += 0.5 * theta * terms.dF2[side]
    # space term: theta/ds * d/dY [ K_mean (Y_b - Y_a) ]
    k = theta / props.ds
    diff = Y[b] - Y[a]
    mean = 0.5 * (Y[a] + Y[b])
    t_mean = 0.5 * (terms.T[a] + terms.T[b])
    dn_mean = 0.5 * (terms.dN[a] + terms.dN[b])
    for offset, side, sign in ((0, a, -1.0), (4, b, 1.0)):
        # row 0: -dN_mean * diff_eps
        J[:, 0, offset + EPS] += k * (-sign * dn_mean - 0.5 * terms.d2N[side] * diff[:, EPS])
        # row 1: -T_mean * diff_phi
        J[:, 1, offset + PHI] += k * (-sign * t_mean)
        J[:, 1, offset + EPS] += k * (-0.5 * terms.dT[side] * diff[:, PHI])
        # row 2: -diff_u + v_mean diff_phi
        J[:, 2, offset + U] += k * (-sign)
        J[:, 2, offset + V] += k * (0.5 * diff[:, PHI])
        J[:, 2, offset + PHI] += k * (sign * mean[:, V])
        # row 3: -diff_v - u_mean diff_phi
        J[:, 3, offset + V] += k * (-sign)
        J[:, 3, offset + U] += k * (-0.5 * diff[:, PHI])
        J[:, 3, offset + PHI] += k * (-sign * mean[:, U])
    return J


def _band_indices(nodes: int) -> tuple[Array, Array]:
    """Row and column indices in LAPACK banded storage of every box-Jacobian entry."""
    p = np.arange(4)[None, :, None]
    q = np.arange(8)[None, None, :]
    boxes = np.arange(nodes - 1)[:, None, None]
    rows = np.broadcast_to(BANDS[1] + 2 + p - q, (nodes - 1, 4, 8))
    cols = np.broadcast_to(4 * boxes + q, (nodes - 1, 4, 8))
    return rows, cols


def banded_jacobian(
    Y: Array,
    old: OldLevel,
    env: Environment,
    props: CableProperties,
    dt: float,
    theta: float,
    top_velocity: Array,
    terms: _NodeTerms | None = None,
) -> Array:
    """The full 4N x 4N Jacobian in LAPACK banded storage (11 x 4N), ``ab[5 + i - j, j] = J[i, j]``."""
    n = 4 * props.nodes
    ab = np.zeros((BANDS[0] + BANDS[1] + 1, n))
    rows, cols = _band_indices(props.nodes)
    ab[rows, cols] = box_jacobian(Y, old, env, props, dt, theta, terms)
    mid = BANDS[1]
    ab[mid, 0] = 1.0  # anchor: u_0 = 0
    ab[mid, 1] = 1.0  # anchor: v_0 = 0
    # top rows i = n-2 (u), n-1 (v); columns of the top node's u, v, phi are n-4, n-3, n-2
    c, s = math.cos(Y[-1, PHI]), math.sin(Y[-1, PHI])
    vx, vz = top_velocity
    ab[mid + 2, n - 4] = 1.0  # d(row u)/du
    ab[mid, n - 2] = -(-vx * s + vz * c)  # d(row u)/dphi = -V_n
    ab[mid + 2, n - 3] = 1.0  # d(row v)/dv
    ab[mid + 1, n - 2] = vx * c + vz * s  # d(row v)/dphi = +V_t
    return ab


def dense_from_banded(ab: Array) -> Array:
    """Expand banded storage to a dense matrix (for tests and diagnostics only)."""
    n = ab.shape[1]
    dense = np.zeros((n, n))
    lower, upper = BANDS
    for j in range(n):
        for i in range(max(0, j - upper), min(n, j + lower + 1)):
            dense[i, j] = ab[upper + i - j, j]
    return dense


def residual_scale(props: CableProperties, dt: float) -> Array:
    """Row weights that turn the residual into the same units as the scaled update."""
    box = np.array([dt / props.mass_per_length, dt / props.mass_per_length, dt / _STATE_SCALE[EPS], dt])
    return np.concatenate(([1.0, 1.0], np.tile(box, props.nodes - 1), [1.0, 1.0]))


def end_forces(Y: Array, props: CableProperties) -> tuple[Array, Array]:
    """Forces (N, ground frame) of the tether on what holds its ends: on the body at the top,
    ``-T_top t_top``, and on the anchor/winch, ``+T_0 t_0`` (each end's own tension and tangent)."""
    T_top, T_anchor = tension(Y[[-1, 0], EPS], props)
    top = -T_top * np.array([math.cos(Y[-1, PHI]), math.sin(Y[-1, PHI])])
    anchor = T_anchor * np.array([math.cos(Y[0, PHI]), math.sin(Y[0, PHI])])
    return top, anchor


def extrapolate(current: Array, history: list[tuple[Array, float]], dt: float) -> Array:
    """Newton's first guess for the next level: the polynomial through the last levels, at ``dt`` ahead.

    ``history`` holds up to two earlier states, each with the step that led from it to its
    successor (oldest first). Quadratic through three levels when there are three, linear with two,
    the current state otherwise. A quadratic guess errs by O(dt^3), which saves a Newton iteration
    per step against the linear one on smooth motion.
    """
    if not history:
        return current.copy()
    y1, h1 = history[-1]  # y1 -> current took h1
    if len(history) < 2:
        return current + (dt / h1) * (current - y1)
    y0, h0 = history[-2]  # y0 -> y1 took h0
    # Lagrange interpolation through (t=-h1-h0, y0), (-h1, y1), (0, current), evaluated at t = dt
    t0, t1 = -h1 - h0, -h1
    l0 = (dt - t1) * dt / ((t0 - t1) * t0)
    l1 = (dt - t0) * dt / ((t1 - t0) * t1)
    l2 = (dt - t0) * (dt - t1) / (t0 * t1)
    return l0 * y0 + l1 * y1 + l2 * current


# --------------------------------------------------------------------------------------------
# The tether: state, step, subdivision
# --------------------------------------------------------------------------------------------


@dataclass
class StepStats:
    """Solver statistics accumulated over a run."""

    steps: int = 0
    newton_iterations: int = 0
    subdivisions: int = 0


class Tether:
    """The dynamic tether: owns its state ``Y`` (N x 4) and advances it by the box method.

    The anchor is pinned at the origin. The top follows a point whose ground-frame velocity is
    prescribed; because node positions are integrated, not solved for, the integrated top slowly
    drifts from that point, so when the point's position is also given the top velocity is
    corrected by ``gap / sim.position_correction_time`` (the gap of the previous level). The gap
    is measured and kept in :attr:`top_gap`.
    """

    def __init__(
        self,
        Y0: Array,
        params: Params,
        wind: WindFunction | None = None,
        time: float = 0.0,
        props: CableProperties | None = None,
    ) -> None:
        self.props = props if props is not None else CableProperties.from_params(params)
        if Y0.shape != (self.props.nodes, 4):
            raise ValueError(f"state shape {Y0.shape}: expected ({self.props.nodes}, 4)")
        if not np.all(np.isfinite(Y0)):
            raise ValueError("initial tether state contains non-finite values")
        self.sim = params.sim
        self.wind = wind
        self.Y = np.array(Y0, dtype=float)
        self.time = float(time)
        self._history: list[tuple[Array, float]] = []  # (state, step that led to it), newest last
        self.stats = StepStats()
        self.top_gap = np.zeros(2)
        self._scale_update = np.tile(1.0 / _STATE_SCALE, self.props.nodes)

    # -- observation ---------------------------------------------------------------------
    def positions(self) -> tuple[Array, Array]:
        """Node positions (m, ground frame)."""
        return node_positions(self.Y, self.props)

    def tensions(self) -> Array:
        """Tension at every node (N), anchor first."""
        return tension(self.Y[:, EPS], self.props)

    def top_force_on_body(self) -> Array:
        """Force (N, ground frame) the tether exerts on the body at its top: -T t_top."""
        return end_forces(self.Y, self.props)[0]

    def anchor_force_on_ground(self) -> Array:
        """Force (N, ground frame) the tether exerts on the anchor/winch: +T t_anchor."""
        return end_forces(self.Y, self.props)[1]

    def environment(self, Y: Array, t: float) -> Environment:
        x, z = node_positions(Y, self.props)
        return sample_environment(x, z, t, self.wind, self.props.atmosphere)

    def set_top_velocity(self, velocity: Array) -> None:
        """Give the top node a ground-frame velocity now (start a prescribed motion without a jump)."""
        self.Y[-1, :2] = 0.0
        self.Y[-1, :2] = -top_velocity_rows(self.Y[-1], np.asarray(velocity, float))

    # -- stepping ------------------------------------------------------------------------
    def step(
        self,
        dt: float,
        top_velocity: Callable[[float], Array],
        top_target: Callable[[float], Array] | None = None,
    ) -> None:
        """Advance by ``dt`` (s).

        ``top_velocity(t)`` is the ground-frame velocity (m/s) of the point the top follows;
        ``top_target(t)`` (optional) its position (m, ground frame) for the drift correction.
        Raises :class:`CableSolverError` if the step fails after ``sim.max_subdivisions`` halvings.
        """
        t_new = self.time + dt
        correction = np.zeros(2)
        if top_target is not None:
            x, z = self.positions()
            self.top_gap = np.asarray(top_target(self.time), float) - np.array([x[-1], z[-1]])
            correction = self.top_gap / self.sim.position_correction_time
        self._advance(self.time, t_new, top_velocity, correction, depth=0)
        self.stats.steps += 1

    def _advance(
        self,
        t_old: float,
        t_new: float,
        top_velocity: Callable[[float], Array],
        correction: Array,
        depth: int,
    ) -> None:
        dt = t_new - t_old
        velocity = np.asarray(top_velocity(t_new), float) + correction
        try:
            Y_new = self._newton(dt, t_new, velocity)
        except CableSolverError:
            if depth >= self.sim.max_subdivisions:
                raise
            self.stats.subdivisions += 1
            t_mid = 0.5 * (t_old + t_new)
            self._advance(t_old, t_mid, top_velocity, correction, depth + 1)
            self._advance(t_mid, t_new, top_velocity, correction, depth + 1)
            return
        self._history = [*self._history[-1:], (self.Y, dt)]
        self.Y = Y_new
        self.time = t_new

    def _predict(self, dt: float) -> Array:
        return extrapolate(self.Y, self._history, dt)

    def _newton(self, dt: float, t_new: float, velocity: Array) -> Array:
        props, theta = self.props, self.sim.theta
        old = OldLevel.build(self.Y, self.environment(self.Y, self.time), props, theta)

        def evaluate(z: Array) -> tuple[Array, tuple[Environment, _NodeTerms]]:
            Y = z.reshape(-1, 4)
            env = self.environment(Y, t_new)
            R, terms = residual_and_terms(Y, old, env, props, dt, theta, velocity)
            return R, (env, terms)

        def jacobian(z: Array, context: tuple[Environment, _NodeTerms]) -> Array:
            env, terms = context
            return banded_jacobian(z.reshape(-1, 4), old, env, props, dt, theta, velocity, terms)

        try:
            z, iterations = newton_solve(
                evaluate,
                jacobian,
                self._predict(dt).ravel(),
                residual_scale(props, dt),
                self._scale_update,
                BANDS,
                NewtonSettings(self.sim.newton_tolerance, self.sim.newton_max_iterations),
            )
        except NewtonConvergenceError as failure:
            node = min(failure.index // 4, props.nodes - 1)
            raise CableSolverError("box-scheme Newton iteration did not converge", t_new, node) from None
        self.stats.newton_iterations += iterations
        return z.reshape(-1, 4)
