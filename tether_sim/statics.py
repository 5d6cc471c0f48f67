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

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import root

from .cable import (
    EPS,
    PHI,
    CableProperties,
    Environment,
    OldLevel,
    WindFunction,
    _k_mean_times,
    _node_terms,
    box_jacobian,
    constitutive,
    node_positions,
    sample_environment,
    strain_for_tension,
    tension,
)

Array = NDArray[np.float64]


MAX_STATIC_STRAIN = 0.05
"""A static shape needing more strain than this is refused: linear elasticity far past the breaking
strain of any tether fibre (1-4 %) describes no real tether, so the ends are out of reach."""


class StaticsError(RuntimeError):
    """No static shape satisfies the conditions (e.g. the ends are farther apart than the tether reaches)."""


@dataclass(frozen=True)
class StaticShape:
    """A static tether: state ``Y`` (N x 4, u = v = 0) and node positions relative to the anchor (m)."""

    Y: Array
    x: Array
    z: Array
    tension: Array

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


def _static_box_residual(pair: Array, env: Environment, props: CableProperties) -> Array:
    """Rows 1-2 of the box equations at rest for one box (``pair`` = nodes a, b)."""
    terms = _node_terms(pair, env, props)
    a, b = slice(0, 1), slice(1, 2)
    space = _k_mean_times(pair[a], pair[b], terms, terms, a, b)[0] / props.ds
    return np.array([space[0] + 0.5 * (terms.F1[0] + terms.F1[1]), space[1] + 0.5 * (terms.F2[0] + terms.F2[1])])


def _march(
    props: CableProperties,
    tension_top: float,
    angle_top: float,
    top_height: float,
    wind: WindFunction | None,
    time: float,
) -> tuple[Array, Array, Array]:
    """March the static box equations from the top down; positions relative to the top node."""
    n = props.nodes
    Y = np.zeros((n, 4))
    Y[-1, PHI] = angle_top
    Y[-1, EPS] = strain_for_tension(tension_top, props)
    x_rel = np.zeros(n)
    z_rel = np.zeros(n)
    half = 0.5 * props.ds
    for a in range(n - 2, -1, -1):
        b = a + 1
        pair = np.zeros((2, 4))
        pair[1] = Y[b]
        # first guess: one explicit step of the static ODEs
        law_b = constitutive(np.array([Y[b, EPS]]), props)
        env_b = sample_environment(
            np.array([x_rel[b]]), np.array([top_height + z_rel[b]]), time, wind, props.atmosphere
        )
        terms_b = _node_terms(pair[1:], env_b, props)
        pair[0, PHI] = Y[b, PHI] - props.ds * terms_b.F2[0] / law_b.T[0]
        pair[0, EPS] = Y[b, EPS] - props.ds * terms_b.F1[0] / law_b.dN[0]
        for _ in range(50):
            stretch = 1.0 + pair[:, EPS]
            xa = x_rel[b] - half * (stretch[0] * math.cos(pair[0, PHI]) + stretch[1] * math.cos(pair[1, PHI]))
            za = z_rel[b] - half * (stretch[0] * math.sin(pair[0, PHI]) + stretch[1] * math.sin(pair[1, PHI]))
            env = sample_environment(
                np.array([xa, x_rel[b]]), np.array([top_height + za, top_height + z_rel[b]]), time, wind,
                props.atmosphere,
            )
            r = _static_box_residual(pair, env, props)
            # the static Jacobian is the box Jacobian without time terms (dt -> infinity, theta = 1)
            J = box_jacobian(pair, OldLevel(pair, np.zeros((1, 4))), env, _one_box(props), math.inf, 1.0)[0]
            jac = J[np.ix_([0, 1], [PHI, EPS])]
            step = np.linalg.solve(jac, -r)
            pair[0, PHI] += step[0]
            pair[0, EPS] += step[1]
            if abs(step[0]) < 1e-13 and abs(step[1]) < 1e-16:
                break
        else:
            raise StaticsError(f"static march did not converge at node {a}")
        Y[a] = pair[0]
        stretch = 1.0 + pair[:, EPS]
        x_rel[a] = x_rel[b] - half * (stretch[0] * math.cos(pair[0, PHI]) + stretch[1] * math.cos(pair[1, PHI]))
        z_rel[a] = z_rel[b] - half * (stretch[0] * math.sin(pair[0, PHI]) + stretch[1] * math.sin(pair[1, PHI]))
    return Y, x_rel, z_rel


def _one_box(props: CableProperties) -> CableProperties:
    """The same tether properties seen as a single box (for the per-box Jacobian)."""
    from dataclasses import replace

    return replace(props, nodes=2)


def _shape(Y: Array, props: CableProperties) -> StaticShape:
    x, z = node_positions(Y, props)
    return StaticShape(Y=Y, x=x, z=z, tension=tension(Y[:, EPS], props))


def static_from_top(
    props: CableProperties,
    tension_top: float,
    angle_top: float,
    wind: WindFunction | None = None,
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
    for _ in range(50):
        Y, _, z_rel = _march(props, tension_top, angle_top, height, wind, time)
        new_height = -z_rel[0]
        if props.atmosphere.model == "fixed" or abs(new_height - height) < 1e-9 * max(1.0, abs(height)):
            break
        height = new_height
    shape = _shape(Y, props)
    _check_strain(shape)
    return shape


def static_between(
    props: CableProperties,
    top: tuple[float, float],
    wind: WindFunction | None = None,
    time: float = 0.0,
) -> StaticShape:
    """The static tether from the anchor (0, 0) to the top at ``top`` = (X, Z) metres.

    Shooting: Newton (MINPACK hybrid) on the top tension and angle until the marched anchor
    lands on the origin to 1e-9 m.
    """
    X, Z = map(float, top)
    chord = math.hypot(X, Z)
    if chord <= 0.0:
        raise StaticsError("top and anchor coincide")
    if Z < 0.0:
        raise StaticsError(f"top height Z = {Z} m: the top must not be below the anchor")
    guess = elastic_catenary(props, X, Z)
    start = np.array([math.log(guess.tension_top), guess.angle_top])

    def miss(p: Array) -> Array:
        _, x_rel, z_rel = _march(props, math.exp(p[0]), p[1], Z, wind, time)
        return np.array([X + x_rel[0], Z + z_rel[0]]) / props.length

    solution = root(miss, start, method="hybr", options={"xtol": 1e-13})
    if not solution.success or np.max(np.abs(miss(solution.x))) * props.length > 1e-6:
        raise StaticsError(f"no static shape reaches the top at ({X:g}, {Z:g}) m: {solution.message}")
    Y, _, _ = _march(props, math.exp(solution.x[0]), solution.x[1], Z, wind, time)
    shape = _shape(Y, props)
    _check_strain(shape)
    return shape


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


@dataclass(frozen=True)
class Catenary:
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

    @property
    def tension_top(self) -> float:
        return float(self.tension(self.length))

    @property
    def angle_top(self) -> float:
        return float(self.angle(self.length))


def elastic_catenary(props: CableProperties, X: float, Z: float) -> Catenary:
    """Irvine's elastic catenary through the anchor (0, 0) and the top (X, Z), X > 0 (m).

    Solved for H and V0 by MINPACK on log H (a vertical tether, X = 0, is the limit H -> 0;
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
        solution = root(miss, np.array([math.log(H0 * scale), V0 * scale]), method="hybr", options={"xtol": 1e-14})
        if solution.success and np.max(np.abs(miss(solution.x))) < 1e-12:
            best = solution.x
            break
    if best is None:
        raise StaticsError(f"no elastic catenary reaches ({X:g}, {Z:g}) m")
    return make(best)


def anchor_clearance(shape: StaticShape) -> float:
    """Lowest node height above the anchor (m); negative means the tether runs below the ground."""
    return float(np.min(shape.z))


__all__ = [
    "Catenary",
    "StaticShape",
    "StaticsError",
    "anchor_clearance",
    "elastic_catenary",
    "static_between",
    "static_from_top",
]
