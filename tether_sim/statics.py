"""Static tether shapes: the box scheme's own discrete equilibrium, and the elastic catenary.

At rest (u = v = 0, nothing changes in time) the box equations of :mod:`tether_sim.cable` reduce,
box by box, to

    -(T'(eps_a) + T'(eps_b))/2 (eps_b - eps_a)/ds + (F1_a + F1_b)/2 = 0
    -(T(eps_a)  + T(eps_b))/2  (phi_b - phi_a)/ds + (F2_a + F2_b)/2 = 0

(the compatibility rows vanish identically). Given the top node (tension and angle), each box is a
2 x 2 nonlinear equation for the node below it: :func:`static_from_top` marches them from the top
to the anchor. It evaluates them with the very functions the dynamic residual uses, so a dynamic
run started from a static shape under the same wind has zero residual: no start-up transient.
:func:`static_between` solves the boundary-value problem (both end positions given) by shooting
on the top tension and angle. :func:`elastic_catenary` is Irvine's analytic elastic catenary (no
wind, linear elasticity), the oracle of the tests and the first guess of the shooting.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .atmosphere import density_at
from .cable import (
    C_DS,
    C_MASS,
    EPS,
    NODE_TERMS,
    PHI,
    STRAIN_SCALE,
    T_DG1Z,
    T_DG2Z,
    T_DN,
    T_F1,
    T_F2,
    T_G1,
    T_G2,
    T_T,
    CableProperties,
    box_block,
    box_rows_into,
    constitutive,
    environment_into,
    ground_terms_into,
    grounded_length,
    node_positions,
    node_terms_into,
    strain_for_tension,
    tension,
)
from .jit import compiled
from .wind import SteadyWind, WindKernel, WindModel, winds_into

Array = NDArray[np.float64]


MAX_STATIC_STRAIN = 0.05
"""A static shape needing more strain than this is refused: linear elasticity far past the breaking
strain of any tether fibre (1-4 %) describes no real tether, so the ends are out of reach."""


class StaticsError(RuntimeError):
    """No static shape satisfies the conditions (e.g. the ends are farther apart than the tether reaches)."""


def _root_2(miss: Callable[[Array], Array], start: Array, xtol: float, max_iterations: int = 100) -> tuple[
        Array, bool]:
    """A root of ``miss`` (2 equations in 2 unknowns) by Newton from ``start``: ``(x, converged)``.

    The Jacobian is forward differences (steps of sqrt(machine epsilon) relative), the update is
    halved until ``|miss|`` decreases (a ``StaticsError`` from ``miss`` at a trial counts as no
    decrease), and it stops when the Newton update is below ``xtol`` relative to ``|x|`` (MINPACK's
    test; that update is taken) or ``miss`` is exactly zero. For the two shootings of this module,
    smooth and well-scaled 2 x 2 problems; importing MINPACK (``scipy.optimize.root``) would cost
    a tether-only run more than its whole static solve.
    """
    x = np.array(start, dtype=float)
    f = miss(x)
    norm = float(np.hypot(f[0], f[1]))
    step = math.sqrt(np.finfo(float).eps)
    for _ in range(max_iterations):
        if norm == 0.0:
            return x, True
        jacobian = np.empty((2, 2))
        for k in range(2):
            h = step * max(abs(x[k]), 1.0)
            shifted = x.copy()
            shifted[k] += h
            jacobian[:, k] = (miss(shifted) - f) / (shifted[k] - x[k])
        det = jacobian[0, 0] * jacobian[1, 1] - jacobian[0, 1] * jacobian[1, 0]
        if not (math.isfinite(det) and det != 0.0):
            return x, False
        update = -np.array([jacobian[1, 1] * f[0] - jacobian[0, 1] * f[1],
                            -jacobian[1, 0] * f[0] + jacobian[0, 0] * f[1]]) / det
        if float(np.hypot(update[0], update[1])) <= xtol * float(np.hypot(x[0], x[1])):
            return x + update, True  # at the root to round-off, where |miss| may no longer decrease
        fraction = 1.0
        for _ in range(30):
            trial = x + fraction * update
            try:
                f_trial = miss(trial)
            except StaticsError:
                f_trial = np.full(2, np.inf)
            norm_trial = float(np.hypot(f_trial[0], f_trial[1]))
            if norm_trial < norm or (fraction == 1.0 and norm_trial == norm):
                break
            fraction *= 0.5
        else:
            return x, False
        x, f, norm = trial, f_trial, norm_trial
    return x, False


@dataclass(frozen=True)
class StaticShape:
    """A static tether: state ``Y`` (N x 4, u = v = 0) and node positions relative to the anchor (m)."""

    Y: Array
    x: Array
    z: Array
    tension: Array
    grounded_length: float = 0.0  # m, unstretched length lying on the ground (cable.grounded_length)

    @property
    def tension_top(self) -> float:
        return float(self.tension[-1])

    @property
    def tension_ground(self) -> float:
        return float(self.tension[0])

    @property
    def angle_top(self) -> float:
        """Tangent angle above the horizontal at the top (rad)."""
        return float(self.Y[-1, PHI])

    @property
    def angle_ground(self) -> float:
        """Tangent angle above the horizontal at the anchor (rad)."""
        return float(self.Y[0, PHI])


@compiled
def march_into(c: Array, atmosphere: Array, wind: WindKernel, time: float, angle_top: float, strain_top: float,
               top_height: float, Y: Array, x_rel: Array, z_rel: Array, pair: Array, terms: Array, env: Array,
               block: Array, zero_rows: Array, rows: Array, points: Array) -> int:
    """March the static box equations from the top node down; positions relative to the top node (m).

    Each box is a 2 x 2 Newton problem for the node below a known one (its residual is the box
    scheme's own, :func:`tether_sim.cable.box_rows_into` with no time terms; its Jacobian the box
    block's angle and strain columns). Returns -1, or the node at which Newton did not converge.
    The rest are work arrays: ``pair`` (2, 4), ``terms`` (2, NODE_TERMS), ``env`` (3, 2),
    ``block`` (4, 8), ``zero_rows`` (1, 4) zeros, ``rows`` (4,), ``points`` (2, 2).
    """
    n = Y.shape[0]
    ds = c[C_DS]
    Y[:, :] = 0.0
    Y[n - 1, PHI] = angle_top
    Y[n - 1, EPS] = strain_top
    x_rel[n - 1] = 0.0
    z_rel[n - 1] = 0.0
    half = 0.5 * ds
    for a in range(n - 2, -1, -1):
        b = a + 1
        pair[:, :] = 0.0
        pair[1, :] = Y[b, :]
        # first guess: one explicit step of the static ODEs from node b
        points[0, 1], points[1, 1] = x_rel[b], top_height + z_rel[b]
        env[0, 1] = density_at(atmosphere, points[1, 1])
        winds_into(wind, points[0, 1:], points[1, 1:], time, b, env[1, 1:], env[2, 1:])
        node_terms_into(pair[1:], env[0, 1:], env[1, 1:], env[2, 1:], c, terms[1:])
        ground_terms_into(pair[1:], points[1, 1:], 0.0, c, False, terms[1:])
        pair[0, PHI] = Y[b, PHI] - ds * (terms[1, T_F2] + terms[1, T_G2]) / terms[1, T_T]
        pair[0, EPS] = Y[b, EPS] - ds * (terms[1, T_F1] + terms[1, T_G1]) / terms[1, T_DN]
        converged = False
        for _ in range(50):
            xa = x_rel[b] - half * ((1.0 + pair[0, EPS]) * math.cos(pair[0, PHI])
                                    + (1.0 + pair[1, EPS]) * math.cos(pair[1, PHI]))
            za = z_rel[b] - half * ((1.0 + pair[0, EPS]) * math.sin(pair[0, PHI])
                                    + (1.0 + pair[1, EPS]) * math.sin(pair[1, PHI]))
            points[0, 0], points[1, 0] = xa, top_height + za
            env[0, 0] = density_at(atmosphere, points[1, 0])
            winds_into(wind, points[0, :1], points[1, :1], time, a, env[1, :1], env[2, :1])
            node_terms_into(pair, env[0], env[1], env[2], c, terms)
            ground_terms_into(pair, points[1], 0.0, c, a == 0, terms)  # the ground at the nodes' heights
            # at rest the box equations are the statics: no time terms (dt = inf), all weight on one level
            box_rows_into(pair, pair, terms, zero_rows, c[C_MASS], ds, math.inf, 1.0, 0.0, rows, 0)
            box_block(0, pair, pair, terms, c[C_MASS], ds, math.inf, 1.0, 0.0, block)
            j00, j01, j10, j11 = block[0, PHI], block[0, EPS], block[1, PHI], block[1, EPS]
            if a > 0:  # the ground's force at node a also moves with its height z_a(phi_a, eps_a): (G_a + G_b)/2
                # (the anchor's is node 1's, fixed here)
                dz_dphi = -half * (1.0 + pair[0, EPS]) * math.cos(pair[0, PHI])
                dz_deps = -half * math.sin(pair[0, PHI])
                j00 += 0.5 * terms[0, T_DG1Z] * dz_dphi
                j01 += 0.5 * terms[0, T_DG1Z] * dz_deps
                j10 += 0.5 * terms[0, T_DG2Z] * dz_dphi
                j11 += 0.5 * terms[0, T_DG2Z] * dz_deps
            det = j00 * j11 - j01 * j10
            step_phi = -(j11 * rows[0] - j01 * rows[1]) / det
            step_eps = -(-j10 * rows[0] + j00 * rows[1]) / det
            if not (math.isfinite(step_phi) and math.isfinite(step_eps)):
                break
            pair[0, PHI] += step_phi
            pair[0, EPS] += step_eps
            if abs(step_phi) < 1e-13 and abs(step_eps) < 1e-16:
                converged = True
                break
        if not converged:
            return a
        Y[a, :] = pair[0, :]
        x_rel[a] = x_rel[b] - half * ((1.0 + pair[0, EPS]) * math.cos(pair[0, PHI])
                                      + (1.0 + pair[1, EPS]) * math.cos(pair[1, PHI]))
        z_rel[a] = z_rel[b] - half * ((1.0 + pair[0, EPS]) * math.sin(pair[0, PHI])
                                      + (1.0 + pair[1, EPS]) * math.sin(pair[1, PHI]))
    return -1


def _march(
    props: CableProperties,
    tension_top: float,
    angle_top: float,
    top_height: float,
    wind: WindModel | None,
    time: float,
) -> tuple[Array, Array, Array]:
    """March the static box equations from the top down (:func:`march_into`); positions relative to the top node."""
    n = props.nodes
    Y, x_rel, z_rel = np.zeros((n, 4)), np.zeros(n), np.zeros(n)
    kernel = (wind if wind is not None else SteadyWind(0.0, 0.0)).kernel()
    failed = march_into(
        props.constants(), props.atmosphere_constants(), kernel, float(time), float(angle_top),
        float(strain_for_tension(tension_top, props)), float(top_height), Y, x_rel, z_rel, np.zeros((2, 4)),
        np.zeros((2, NODE_TERMS)), np.zeros((3, 2)), np.zeros((4, 8)), np.zeros((1, 4)), np.zeros(4),
        np.zeros((2, 2)),
    )
    if failed >= 0:
        raise StaticsError(f"static march did not converge at node {failed}")
    return Y, x_rel, z_rel


def _shape(Y: Array, props: CableProperties) -> StaticShape:
    x, z = node_positions(Y, props)
    return StaticShape(Y=Y, x=x, z=z, tension=tension(Y[:, EPS], props),
                       grounded_length=grounded_length(props.constants(), z))


def static_from_top(
    props: CableProperties,
    tension_top: float,
    angle_top: float,
    wind: WindModel | None = None,
    top_height_guess: float | None = None,
    time: float = 0.0,
) -> StaticShape:
    """The static tether below a top node pulled with ``tension_top`` (N) at ``angle_top`` (rad).

    The anchor lands where the march ends; the shape is returned relative to it. With the ISA, the
    density depends on the height above the anchor, which is iterated to a fixed point (m).
    """
    if not (tension_top > 0.0 and math.isfinite(tension_top)):
        raise StaticsError(f"top tension {tension_top!r} N: must be a positive finite number")
    height = props.length if top_height_guess is None else float(top_height_guess)
    free = _free(props)
    for _ in range(50):
        Y, _, z_rel = _march(free, tension_top, angle_top, height, wind, time)
        new_height = -z_rel[0]
        if props.atmosphere.model == "fixed" or abs(new_height - height) < 1e-9 * max(1.0, abs(height)):
            break
        height = new_height
    shape = _shape(Y, props)
    if _touches_down(props, shape.angle_ground):
        # blown down onto the ground: the touchdown shape under the same top force
        H = tension_top * math.cos(angle_top)
        suspended = min(tension_top * math.sin(angle_top) / props.weight_per_length, props.length)
        guess = Touchdown(H, props.length - suspended, props.weight_per_length, props.axial_stiffness, props.length)
        return _relax_grounded(props, _guess_state(props, guess), wind, time, ("force", tension_top, angle_top))
    if _on_ground(props, shape):
        return _relax_grounded(props, Y, wind, time, ("force", tension_top, angle_top))
    _check_strain(shape)
    return shape


def static_between(
    props: CableProperties,
    top: tuple[float, float],
    wind: WindModel | None = None,
    time: float = 0.0,
) -> StaticShape:
    """The static tether from the anchor (0, 0) to the top at ``top`` = (X, Z) metres.

    Shooting: Newton on the top tension and angle until the marched anchor lands on the origin
    (to round-off; refused beyond 1e-6 m).
    """
    X, Z = map(float, top)
    chord = math.hypot(X, Z)
    if chord <= 0.0:
        raise StaticsError("top and anchor coincide")
    if Z < 0.0:
        raise StaticsError(f"top height Z = {Z} m: the top must not be below the anchor")
    guess = elastic_catenary(props, X, Z)
    if _touches_down(props, float(guess.angle(0.0))) and X > 0.0:
        # the free catenary dips below the ground: part of the tether lies on it. Shooting from the top
        # through a stiff unilateral foundation is ill-conditioned (a marched node that sinks is thrown
        # back up), so all nodes are solved at once from the classical touchdown solution
        guess_state = _guess_state(props, touchdown_catenary(props, X, Z))
        return _relax_grounded(props, guess_state, wind, time, ("position", X, Z))
    start = np.array([math.log(guess.tension_top), guess.angle_top])
    free = _free(props)

    def miss(p: Array) -> Array:
        _, x_rel, z_rel = _march(free, math.exp(p[0]), p[1], Z, wind, time)
        return np.array([X + x_rel[0], Z + z_rel[0]]) / props.length

    solution, converged = _root_2(miss, start, xtol=1e-13)
    if not converged or np.max(np.abs(miss(solution))) * props.length > 1e-6:
        raise StaticsError(f"no static shape reaches the top at ({X:g}, {Z:g}) m: the shooting did not converge")
    Y, _, _ = _march(free, math.exp(solution[0]), solution[1], Z, wind, time)
    shape = _shape(Y, props)
    if _on_ground(props, shape):  # the free shape runs (partly) through the ground: let it rest on it
        return _relax_grounded(props, Y, wind, time, ("position", X, Z))
    _check_strain(shape)
    return shape


# --------------------------------------------------------------------------------------------
# A grounded tether: the discrete equilibrium of all nodes at once
# --------------------------------------------------------------------------------------------


def _grounded_rows(props: CableProperties, Y: Array, kernel: WindKernel, time: float,
                   top: tuple[str, float, float]) -> tuple[Array, Array]:
    """The static box rows of every box and the two top conditions at ``Y``, and their dense Jacobian.

    Unknowns ``[phi_0, eps_0/S, phi_1, ...]`` (S = strain scale 1e-3); rows: the two momentum rows of
    each box over ``w`` (the compatibility rows vanish at rest), then ``top``: ``("position", X, Z)``
    (the integrated top node at (X, Z), over L) or ``("force", T, phi)`` (tension over T, angle). The
    node heights are the integral of every node below, so the ground makes this Jacobian dense: the
    chain ``dR/dz dz/dY`` is added to the box blocks. The wind's dependence on position is left out.
    """
    n, ds, c = props.nodes, props.ds, props.constants()
    Y = np.ascontiguousarray(Y)
    x, z = node_positions(Y, props)
    density, wind_x, wind_z = np.empty(n), np.empty(n), np.empty(n)
    environment_into(x, z, float(time), kernel, props.atmosphere_constants(), density, wind_x, wind_z)
    terms = np.empty((n, NODE_TERMS))
    node_terms_into(Y, density, wind_x, wind_z, c, terms)
    ground_terms_into(Y, z, 0.0, c, True, terms)
    rows4 = np.empty(4 * (n - 1))
    box_rows_into(Y, Y, terms, np.zeros((n - 1, 4)), props.mass_per_length, ds, math.inf, 1.0, 0.0, rows4, 0)
    w = max(props.weight_per_length, 1e-9)
    R = np.empty(2 * n)
    R[: 2 * (n - 1)] = rows4.reshape(n - 1, 4)[:, :2].ravel() / w
    J = np.zeros((2 * n, 2 * n))
    # node heights and abscissae: dz_k/d(phi_i, eps_i), trapezoidal weights from the anchor
    weights = np.tril(np.full((n, n), ds), -1)
    weights[:, 0] *= 0.5
    weights[np.arange(1, n), np.arange(1, n)] = 0.5 * ds
    weights[0, 0] = 0.0
    stretch, cs, sn = 1.0 + Y[:, EPS], np.cos(Y[:, PHI]), np.sin(Y[:, PHI])
    dz = np.zeros((n, 2 * n))
    dx = np.zeros((n, 2 * n))
    dz[:, 0::2], dz[:, 1::2] = weights * stretch * cs, weights * sn * STRAIN_SCALE
    dx[:, 0::2], dx[:, 1::2] = -weights * stretch * sn, weights * cs * STRAIN_SCALE
    block = np.empty((4, 8))
    for j in range(n - 1):
        box_block(j, Y, Y, terms, props.mass_per_length, ds, math.inf, 1.0, 0.0, block)
        r = slice(2 * j, 2 * j + 2)
        J[r, 2 * j] += block[:2, PHI]
        J[r, 2 * j + 1] += block[:2, EPS] * STRAIN_SCALE
        J[r, 2 * j + 2] += block[:2, 4 + PHI]
        J[r, 2 * j + 3] += block[:2, 4 + EPS] * STRAIN_SCALE
        # the ground through the heights: node a (the anchor's force follows node 1), node b
        height_a = 1 if j == 0 else j
        J[r] += 0.5 * np.outer(terms[j, [T_DG1Z, T_DG2Z]], dz[height_a])
        J[r] += 0.5 * np.outer(terms[j + 1, [T_DG1Z, T_DG2Z]], dz[j + 1])
    J[: 2 * (n - 1)] /= w
    kind, a, b = top
    if kind == "position":
        R[-2:] = (x[-1] - a) / props.length, (z[-1] - b) / props.length
        J[-2], J[-1] = dx[-1] / props.length, dz[-1] / props.length
    else:
        T, dT = constitutive(Y[-1:, EPS], props).T[0], constitutive(Y[-1:, EPS], props).dT[0]
        R[-2:] = T / a - 1.0, Y[-1, PHI] - b
        J[-2, -1] = dT * STRAIN_SCALE / a
        J[-1, -2] = 1.0
    return R, J


def _guess_state(props: CableProperties, guess: Touchdown) -> Array:
    """The nodes' state of the touchdown solution ``guess`` (angles and strains at the node arc lengths)."""
    s = props.arc_length
    Y = np.zeros((props.nodes, 4))
    Y[:, PHI] = guess.angle(s)
    Y[:, EPS] = strain_for_tension(np.maximum(guess.tension(s), 2.0 * props.tension_floor), props)
    return Y


def _relax_grounded(props: CableProperties, Y: Array, wind: WindModel | None, time: float,
                    top: tuple[str, float, float]) -> StaticShape:
    """Newton (dense, with a backtracking line search) on :func:`_grounded_rows` from the state ``Y``.

    Converged when the rows are below 1e-12 (of the weight per length, and of the tether length or top
    tension; refused above 1e-10): the box scheme's own discrete equilibrium, so a dynamic
    run started from it is at rest.
    """
    kernel = (wind if wind is not None else SteadyWind(0.0, 0.0)).kernel()
    Y = np.array(Y, dtype=float)
    R, J = _grounded_rows(props, Y, kernel, time, top)
    for _ in range(200):
        if float(np.max(np.abs(R))) < 1e-12:
            break
        norm = float(np.sum(R * R))
        step = np.linalg.solve(J, -R)
        size = float(np.max(np.abs(step)))
        fraction = 1.0
        for _ in range(40):
            trial = Y.copy()
            trial[:, PHI] += fraction * step[0::2]
            trial[:, EPS] += fraction * step[1::2] * STRAIN_SCALE
            R_trial, J_trial = _grounded_rows(props, trial, kernel, time, top)
            if np.all(np.isfinite(R_trial)) and float(np.sum(R_trial * R_trial)) < (1.0 - 1e-4 * fraction) * norm:
                break
            fraction *= 0.5
        else:
            break
        Y, R, J = trial, R_trial, J_trial
        if fraction == 1.0 and size < 1e-12:
            break
    if float(np.max(np.abs(R))) < 1e-10:
        shape = _shape(Y, props)
        _check_strain(shape)
        return shape
    raise StaticsError(
        f"no static grounded shape found (residual {float(np.max(np.abs(R))):.3g} after Newton on all nodes)"
    )


def _touches_down(props: CableProperties, angle_ground: float) -> bool:
    """True when a shape leaving the anchor at ``angle_ground`` (rad) would run into the ground (a flat
    ground at the anchor's level: the shape dips below it)."""
    return props.ground is not None and props.ground.height == 0.0 and angle_ground < 0.0


def _free(props: CableProperties) -> CableProperties:
    """``props`` without the ground: the shooting marches the free tether (a trial shape through a stiff
    unilateral foundation throws the march off), then the ground is checked (:func:`_on_ground`)."""
    return props if props.ground is None else dataclasses.replace(props, ground=None)


def _on_ground(props: CableProperties, shape: StaticShape) -> bool:
    """True when a node of a free shape lies below the contact surface (the ground would act on it)."""
    if props.ground is None:
        return False
    return bool(np.min(shape.z[1:]) < props.ground.surface(props.weight_per_length))


def _check_strain(shape: StaticShape) -> None:
    strain = float(np.max(shape.Y[:, EPS]))
    if strain > MAX_STATIC_STRAIN:
        raise StaticsError(
            f"the tether would need a strain of {strain:.3g} (tension {shape.tension.max():.4g} N) to hold "
            f"this shape; more than {MAX_STATIC_STRAIN:g} is out of reach of any real tether"
        )


# --------------------------------------------------------------------------------------------
# Irvine's elastic catenary (no wind, T = EA eps)
# --------------------------------------------------------------------------------------------


class _AnalyticShape(ABC):
    """What an analytic static shape reports at its top (``length``, unstretched m), from its
    ``tension(s)`` (N) and ``angle(s)`` (rad above the horizontal) along the unstretched arc length."""

    length: float

    @abstractmethod
    def tension(self, s: Array) -> Array:
        """Tension (N) at unstretched arc length ``s`` (m) from the anchor."""

    @abstractmethod
    def angle(self, s: Array) -> Array:
        """Angle (rad) above the horizontal at ``s`` (m)."""

    @property
    def tension_top(self) -> float:
        return float(self.tension(self.length))

    @property
    def angle_top(self) -> float:
        return float(self.angle(self.length))


@dataclass(frozen=True)
class Catenary(_AnalyticShape):
    """Analytic elastic catenary: horizontal tension H (N) and anchor vertical force V0 (N)."""

    horizontal: float
    vertical_anchor: float
    weight_per_length: float
    axial_stiffness: float
    length: float

    def vertical(self, s: Array) -> Array:
        return self.vertical_anchor + self.weight_per_length * np.asarray(s, float)

    def position(self, s: Array) -> tuple[Array, Array]:
        """Position (m) of the point at unstretched arc length s from the anchor."""
        H, V0, w, EA = self.horizontal, self.vertical_anchor, self.weight_per_length, self.axial_stiffness
        s = np.asarray(s, float)
        V = self.vertical(s)
        x = H * s / EA + (H / w) * (np.arcsinh(V / H) - np.arcsinh(V0 / H))
        z = (V0 * s + 0.5 * w * s**2) / EA + (H / w) * (np.sqrt(1 + (V / H) ** 2) - np.sqrt(1 + (V0 / H) ** 2))
        return x, z

    def tension(self, s: Array) -> Array:
        return np.hypot(self.horizontal, self.vertical(s))

    def angle(self, s: Array) -> Array:
        return np.arctan2(self.vertical(s), self.horizontal)



def elastic_catenary(props: CableProperties, X: float, Z: float) -> Catenary:
    """Irvine's elastic catenary through the anchor (0, 0) and the top (X, Z), X > 0 (m).

    Solved for H and V0 by Newton on log H (a vertical tether, X = 0, is the limit H -> 0;
    there a tiny X is used).
    """
    w, EA, L = props.weight_per_length, props.axial_stiffness, props.length
    X = max(float(X), 1e-6 * L)
    if w <= 0.0:
        raise StaticsError("the elastic catenary needs a positive weight")

    def make(p: Array) -> Catenary:
        return Catenary(math.exp(p[0]), p[1], w, EA, L)

    def miss(p: Array) -> Array:
        with np.errstate(over="ignore", invalid="ignore"):
            x, z = make(p).position(L)
        out = np.array([x - X, z - Z]) / L
        return np.where(np.isfinite(out), out, 1.0e6)

    chord = math.hypot(X, Z)
    # first guess: a straight line at the chord angle carrying half the weight at each end
    if chord < L:
        sag_guess = w * L * X / max(chord, 1e-9)
        H0 = max(sag_guess * 0.5, 1e-3 * w * L)
    else:
        strain = (chord - L) / L
        H0 = max(EA * strain * X / chord, 1e-3 * w * L)
    slope = Z / X
    V0 = H0 * slope - 0.5 * w * L
    best = None
    for scale in (1.0, 0.3, 3.0, 0.1, 10.0, 0.03, 30.0):
        solution, _ = _root_2(miss, np.array([math.log(H0 * scale), V0 * scale]), xtol=1e-14)
        # the miss decides: at a root to round-off the line search may stop before the update test is met
        if np.max(np.abs(miss(solution))) < 1e-12:
            best = solution
            break
    if best is None:
        raise StaticsError(f"no elastic catenary reaches ({X:g}, {Z:g}) m")
    return make(best)


@dataclass(frozen=True)
class Touchdown(_AnalyticShape):
    """The classical touchdown solution of mooring analysis on a flat, frictionless ground at the anchor's level.

    The tether lies straight on the ground from the anchor to the touchdown point, unstretched arc
    length ``grounded`` (m), at the constant tension ``horizontal`` (N) (nothing acts along it); from
    there to the top it hangs as Irvine's elastic catenary with no vertical force at the touchdown
    point (its tangent is horizontal there). No wind, linear elasticity ``T = EA eps``.
    """

    horizontal: float
    grounded: float
    weight_per_length: float
    axial_stiffness: float
    length: float

    @property
    def suspended(self) -> float:
        """Unstretched length (m) from the touchdown point to the top."""
        return self.length - self.grounded

    def _hanging(self) -> Catenary:
        return Catenary(self.horizontal, 0.0, self.weight_per_length, self.axial_stiffness, self.suspended)

    def position(self, s: Array) -> tuple[Array, Array]:
        """Position (m, anchor at the origin) of the point at unstretched arc length ``s`` from the anchor."""
        s = np.asarray(s, float)
        on_ground = np.minimum(s, self.grounded)
        x_ground = on_ground * (1.0 + self.horizontal / self.axial_stiffness)
        x_hang, z_hang = self._hanging().position(np.maximum(s - self.grounded, 0.0))
        return x_ground + x_hang, z_hang

    def tension(self, s: Array) -> Array:
        return self._hanging().tension(np.maximum(np.asarray(s, float) - self.grounded, 0.0))

    def angle(self, s: Array) -> Array:
        return self._hanging().angle(np.maximum(np.asarray(s, float) - self.grounded, 0.0))



def touchdown_catenary(props: CableProperties, X: float, Z: float) -> Touchdown:
    """The touchdown solution (:class:`Touchdown`) through the anchor (0, 0) and the top (X, Z) metres.

    Solved for the horizontal tension and the suspended length by Newton from the inextensible
    estimate. Raises :class:`StaticsError` if the free catenary through the ends does not dip below
    the anchor (then nothing lies on the ground) or no touchdown shape reaches the top.
    """
    w, EA, L = props.weight_per_length, props.axial_stiffness, props.length
    if not (X > 0.0 and Z > 0.0):
        raise StaticsError(f"top ({X:g}, {Z:g}) m: a touchdown shape needs the top above and downwind of the anchor")

    def make(p: Array) -> Touchdown:
        suspended = L / (1.0 + math.exp(-p[1]))  # in (0, L)
        return Touchdown(math.exp(p[0]), L - suspended, w, EA, L)

    def miss(p: Array) -> Array:
        with np.errstate(over="ignore", invalid="ignore"):
            x, z = make(p).position(L)
        out = np.array([x - X, z - Z]) / L
        return np.where(np.isfinite(out), out, 1.0e6)

    # inextensible estimate: a catenary with a horizontal tangent at its lowest point rises Z over the
    # suspended length l = sqrt(Z^2 + 2 Z H/w); take the grounded part as most of the slack
    for fraction in (0.5, 0.2, 0.8, 0.05, 0.95):
        suspended = max(Z, min(L - 1e-3 * L, Z + fraction * (L - Z)))
        H = max(w * (suspended**2 - Z**2) / (2.0 * Z), 1e-3 * w * L)
        start = np.array([math.log(H), math.log(suspended / (L - suspended))])
        solution, converged = _root_2(miss, start, xtol=1e-14)
        if converged and np.max(np.abs(miss(solution))) < 1e-12:
            return make(solution)
    raise StaticsError(f"no touchdown shape reaches ({X:g}, {Z:g}) m")


def anchor_clearance(shape: StaticShape) -> float:
    """Lowest node height above the anchor (m); negative means the tether runs below the ground."""
    return float(np.min(shape.z))


__all__ = [
    "Catenary",
    "StaticShape",
    "StaticsError",
    "Touchdown",
    "anchor_clearance",
    "elastic_catenary",
    "static_between",
    "static_from_top",
    "touchdown_catenary",
]
