"""Ground contact of the tether (``sim.below_anchor: contact``) against the oracles of mooring analysis.

The ground is a unilateral penalty foundation (docs/model.md, ground contact): normal force per metre
``k_g r(p) + c_g p_dot s(p) >= 0`` at penetration ``p`` below the contact surface, regularised Coulomb
friction ``-mu N tanh(x_dot / v_f)`` along it. A tether resting on it sits at the ground level
(``ground.height``, the anchor's), the static deflection ``w/k_g + onset/2`` below the contact surface.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from tether_checks import LOW_FLYING_HULL, StepAssembly, central_difference_jacobian, tether_solver

from tether_sim.cable import (
    T_G1,
    CableProperties,
    node_positions,
    strain_for_tension,
    tension,
)
from tether_sim.params import ParameterError, load_params
from tether_sim.simulation import Simulation
from tether_sim.statics import static_between, touchdown_catenary
from tether_sim.tether import Tether

CALM = {"tether.drag_normal": 0.0, "tether.drag_tangential": 0.0, "atmosphere.model": "fixed"}
TOP = (920.0, 185.0)  # a low top: 584 m of the 980 m tether lie on the ground, H = 977 N (>> T_f = 10 N)


def _props(**overrides: object) -> CableProperties:
    return CableProperties.from_params(load_params(overrides={**CALM, **overrides}))


def _surface(props: CableProperties) -> float:
    """Height of the contact surface above the anchor (m): the ground level plus the static deflection."""
    assert props.ground is not None
    return props.ground.height + props.ground.static_deflection(props.weight_per_length)


def test_policy_and_parameters() -> None:
    """contact is the default and switches the ground on; fail/warn keep the note's model (no ground terms);
    a bad ground parameter is refused with its value and range."""
    assert load_params().sim.below_anchor == "contact"
    assert CableProperties.from_params(load_params()).ground is not None
    for policy in ("fail", "warn"):
        props = CableProperties.from_params(load_params(overrides={"sim.below_anchor": policy}))
        assert props.ground is None
        Y = np.zeros((props.nodes, 4))
        Y[:, 3] = 1e-4  # a tether lying along the anchor's level: no ground force without a ground
        terms = StepAssembly(tether_solver(props, 0.5), Y, 0.0, 0.1, np.zeros(2)).node_terms(Y)
        assert np.all(terms[:, T_G1:] == 0.0)
    with pytest.raises(ParameterError, match=r"ground\.normal_stiffness.*-5.*\(0, 1e\+09\]"):
        load_params(overrides={"ground.normal_stiffness": -5.0})
    with pytest.raises(ParameterError, match=r"ground\.height.*3.*\[-10000, 0\]"):
        load_params(overrides={"ground.height": 3.0})
    with pytest.raises(ParameterError, match="'contact', 'fail', 'warn'"):
        load_params(overrides={"sim.below_anchor": "bounce"})
    # the documented static deflection: w/k_g + onset/2 = 2.942/150 + 0.005 m
    props = CableProperties.from_params(load_params())
    assert props.ground is not None
    assert props.ground.static_deflection(props.weight_per_length) == pytest.approx(2.942 / 150.0 + 0.005, rel=1e-3)


def test_contact_jacobian_matches_finite_differences() -> None:
    """The step's own Jacobian (step._jacobian) with nodes on, in and leaving the ground equals central
    differences of its own residual (normal stiffness, onset, damping, friction, the anchor resting on node 1's
    force)."""
    nodes = 9
    props = _props(**{"tether.nodes": nodes, "tether.length": 40.0})
    rng = np.random.default_rng(4)
    # nearly flat, rising slowly (3 mrad): the first nodes on and in the ground, the last ones above it
    Y_old = np.column_stack([rng.normal(0, 0.05, nodes), rng.normal(0, 0.05, nodes), rng.normal(0.003, 0.004, nodes),
                             rng.uniform(2e-4, 1e-3, nodes)])
    Y_new = Y_old + np.column_stack([rng.normal(0, 0.05, nodes), rng.normal(0, 0.05, nodes),
                                     rng.normal(0, 0.002, nodes), rng.normal(0, 1e-4, nodes)])
    dt, theta, velocity = 0.05, 0.55, np.array([0.03, -0.02])
    assembly = StepAssembly(tether_solver(props, theta), Y_old, 0.0, dt, velocity)
    _, z = node_positions(Y_new, props)
    penetration = _surface(props) - z[1:]
    # the state exercises every branch: above the ground, inside the onset band and beyond it
    assert penetration.min() < 0.0 < penetration.max() and penetration.max() > props.ground.onset  # type: ignore[union-attr]
    J = assembly.jacobian(Y_new)
    J_fd = central_difference_jacobian(assembly, Y_new, relative_step=1e-7)
    # central differences: O(h^2) truncation and O(eps |R|/h) round-off, ~1e-7 of each column's largest entry
    assert np.max(np.abs(J - J_fd) / np.max(np.abs(J_fd), axis=0)) < 1e-5


def _touchdown_errors(nodes: int) -> dict[str, float]:
    props = _props(**{"tether.nodes": nodes, "ground.friction_coefficient": 0.0})
    shape = static_between(props, TOP)
    exact = touchdown_catenary(props, *TOP)
    s = props.arc_length
    x, z = exact.position(s)
    flat = s < exact.grounded - props.ds  # nodes on the ground, short of the touchdown box
    return {
        "position": float(np.max(np.hypot(shape.x - x, shape.z - z))),
        "tension_top": abs(shape.tension_top / exact.tension_top - 1.0),
        "tension_grounded": float(np.max(np.abs(shape.tension[flat] / exact.horizontal - 1.0))),
        "spread": float(np.ptp(shape.tension[flat]) / exact.horizontal),
        "angle_top": abs(shape.angle_top - exact.angle_top),
        "grounded": abs(shape.grounded_length - exact.grounded),
        "ds": props.ds,
        "slope_bound": props.weight_per_length * (2.0 * _surface(props) / props.ds) * exact.grounded
        / exact.horizontal,
        "sink": -float(np.min(shape.z)),
        "deflection": _surface(props),
    }


def test_static_touchdown_is_the_classical_solution() -> None:
    """Frictionless ground: constant tension along the grounded part, the elastic catenary from the
    touchdown point above it (the classical touchdown solution of mooring analysis).

    Measured (k_g = 150 N/m^2, static deflection 24.6 mm): 51 nodes: shape 0.100 m, top tension 5.0e-4,
    grounded tension 5.7e-4, spread 2.9e-5, top angle 3.4e-4 rad; 101 nodes: 0.031 m, 7.8e-5, 1.4e-4,
    1e-7, 3.0e-5 rad.
    Tolerances: the box scheme is second order in ds, so at 51 nodes the bound of the free catenary's
    test holds (0.1 % of the length, 0.1 % in tension), and halving ds must cut the shape error by at
    least 3 (4 for a clean ds^2 term; the touchdown kink of the curvature, which falls anywhere inside
    a box, and the penalty's own O(deflection) offset make the ratio ~3.2). A frictionless ground pushes
    only vertically, so along the grounded stretch the tension changes only through the tangential
    share (w - N) sin(phi) of a node-to-node slope below 2 x deflection / ds: spread < w (2 p_s/ds) L_g/H.
    The grounded length is resolved to one node spacing (plus the anchor's half share)."""
    coarse, fine = _touchdown_errors(51), _touchdown_errors(101)
    for e in (coarse, fine):
        assert e["position"] < 1e-3 * 980.0
        assert e["tension_top"] < 1e-3 and e["tension_grounded"] < 1e-3
        assert e["angle_top"] < 1e-3
        assert e["spread"] < e["slope_bound"]
        assert e["grounded"] <= 1.5 * e["ds"]
        assert e["sink"] <= e["deflection"]  # never below the contact surface by more than the rest deflection
    assert fine["position"] < coarse["position"] / 3.0


def test_a_grounded_static_shape_is_at_rest() -> None:
    """A dynamic run from the touchdown shape stays put: the static solver solves the very box equations
    with the very ground force of the dynamic step (drift at round-off: < 1e-9 rad and 1e-9 m/s)."""
    params = load_params(overrides=CALM)
    props = CableProperties.from_params(params)
    shape = static_between(props, TOP)
    assert shape.grounded_length > 500.0
    tether = Tether(shape.Y, params, props=props)
    for _ in range(30):
        tether.step(params.sim.dt, lambda t: np.zeros(2), lambda t: np.array(TOP))
    assert np.max(np.abs(tether.Y[:, :3] - shape.Y[:, :3])) < 1e-9
    assert tether.stats.subdivisions == 0


def _dragged(mu: float, nodes: int = 21) -> tuple[float, float, float, float]:
    """A straight 100 m tether lying on the ground, its top dragged along the ground at 0.5 m/s.

    A soft tether (EA = 10 kN) stretches, so every node slides at u(s), from 0 at the anchor to 0.5 m/s
    at the top. Returns (tension rise anchor -> top, the regularised Coulomb force mu w integral of
    tanh(u/v_f) ds over the sliding nodes, the Coulomb force mu w L, the axial inertia bound), at the
    theta level the box rows balance, averaged over the last 2 s (of 12).
    """
    length, stiffness, speed, ramp, dt = 100.0, 1.0e4, 0.5, 4.0, 0.05
    params = load_params(overrides={
        **CALM, "ground.friction_coefficient": mu, "tether.length": length, "tether.nodes": nodes,
        "tether.elastic_modulus": stiffness / (math.pi * 0.0158**2 / 4.0),
    })
    props = CableProperties.from_params(params)
    theta, w, v_f = params.sim.theta, props.weight_per_length, params.ground.friction_velocity
    Y = np.zeros((nodes, 4))
    Y[:, 3] = strain_for_tension(200.0, props)
    x0 = length * (1.0 + Y[0, 3])

    def velocity(t: float) -> np.ndarray:
        return np.array([0.5 * speed * (1.0 - math.cos(math.pi * min(t, ramp) / ramp)), 0.0])

    def target(t: float) -> np.ndarray:
        r = min(t, ramp)
        return np.array([x0 + 0.5 * speed * (r - ramp / math.pi * math.sin(math.pi * r / ramp))
                         + speed * max(t - ramp, 0.0), 0.0])

    tether = Tether(Y, params, props=props)
    share = np.full(nodes, props.ds)
    share[[0, -1]] *= 0.5
    previous = tether.Y.copy()
    rows = []
    while tether.time < 12.0 - 1e-9:
        tether.step(dt, velocity, target)
        new = tether.Y.copy()
        if tether.time > 10.0 - 1e-9:
            T = theta * tension(new[:, 3], props) + (1.0 - theta) * tension(previous[:, 3], props)
            slip = theta * new[:, 0] + (1.0 - theta) * previous[:, 0]
            inertia = props.mass_per_length * np.sum(share * np.abs(new[:, 0] - previous[:, 0])) / dt
            rows.append((T[-1] - T[0], mu * w * np.sum(share * np.tanh(slip / v_f)), mu * w * length, inertia))
        previous = new
    assert float(np.min(node_positions(tether.Y, props)[1])) > -_surface(props)  # it slid along the ground
    return tuple(np.mean(np.array(rows), axis=0))  # type: ignore[return-value]


def test_friction_changes_the_grounded_tension_by_at_most_the_friction_force() -> None:
    """Coulomb friction along a sliding grounded tether: the tension rises from the anchor to the top by
    the regularised friction force mu w integral of tanh(u/v_f) ds, which is at most mu w L.

    Measured: rise 136.598 N against 136.592 N (4e-5) and mu w L = 147.1 N; frictionless: 0.05 N.
    Tolerance: the box rows balance the tension rise against the nodal loads by the trapezoidal rule,
    exact for the piecewise-linear slip profile up to O(ds^2 u'' ) terms; with u nearly linear in s the
    mismatch is set by the tanh's curvature over the first metres, below 1e-3 of the force. The axial
    inertia m integral |du/dt| ds (the ramp is over after 4 s) bounds what else changes the tension;
    without friction the rise stays within it."""
    rise, regularised, coulomb, inertia = _dragged(0.5)
    assert rise == pytest.approx(regularised, rel=1e-3, abs=inertia)
    assert rise <= coulomb + inertia
    assert regularised > 0.9 * coulomb  # sliding at 10 v_f: friction nearly fully mobilised
    rise_free, _, _, inertia_free = _dragged(0.0)
    assert abs(rise_free) <= max(inertia_free, 1e-3 * coulomb)


def _contact_bound(props: CableProperties, speed: float) -> float:
    """The deepest a node can sink into the contact surface (m) when it arrives at ``speed`` (m/s, down).

    Energy of a unit length: the contact potential k_g integral of r(p) dp at the deepest point equals at
    most the work of its weight w p plus its kinetic energy m V^2/2 at the surface (the tension's pull on
    a node pressed below its neighbours is upward, damping and friction only take energy out). V = 0 gives
    the sudden-load factor ~2 times the static deflection."""
    ground = props.ground
    assert ground is not None
    p = np.linspace(0.0, 2.0, 400001)
    budget = props.weight_per_length * p + 0.5 * props.mass_per_length * speed**2
    return float(p[np.argmax(ground.potential(p) > budget)])


def test_dynamic_run_keeps_every_node_within_the_contact_deflection() -> None:
    """A low-flying hull (tether_checks.LOW_FLYING_HULL) under a strong, long down-gust (test_simulation's DIP:
    15 m below the anchor without a ground): with the ground the lower tether lands on it and no node sinks
    deeper than the energy bound of :func:`_contact_bound` for the fastest arrival measured (nodes within 1 m of the
    surface). Measured: 43 mm deep at 2.4 m/s (bound 135 mm, static deflection 24.6 mm); 167 m grounded,
    28 s in contact, reported by the run."""
    params = load_params(None, overrides={
        **LOW_FLYING_HULL, "gust.speed": -15.0, "gust.length": 400.0, "wind.speed": 12.5, "gust.start": 2.0})
    simulation = Simulation(params, kind="gust")
    props = simulation.system.props
    surface = _surface(props)
    deepest, fastest = 0.0, 0.0
    while simulation.time < 60.0 - 1e-9:
        simulation.step()
        Y = simulation.system.Y
        _, z = node_positions(Y, props)
        z_dot = Y[:, 0] * np.sin(Y[:, 2]) + Y[:, 1] * np.cos(Y[:, 2])
        near = z[1:] < surface + 1.0
        if near.any():
            fastest = max(fastest, float(-np.min(z_dot[1:][near])))
        deepest = max(deepest, float(np.max(surface - z[1:])))
    report = simulation.ground.as_dict()
    assert report["ground_contact_s"] > 5.0 and report["grounded_length_max_m"] > 3 * props.ds
    assert deepest > 0.0  # it did land
    assert deepest <= _contact_bound(props, fastest)
    assert simulation.diagnostics()["ground_policy"] == "contact"
    # the studies' path (compiled recorded run) books the same ground report, and warns of nothing
    recorded = Simulation(params, kind="gust")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        recorded.run(60.0)
    again = recorded.ground.as_dict()
    assert again["ground_contact_s"] == pytest.approx(report["ground_contact_s"], abs=1e-9)
    assert again["grounded_length_max_m"] == report["grounded_length_max_m"]
    assert again["below_anchor_deepest_m"] == pytest.approx(report["below_anchor_deepest_m"], abs=1e-12)


def _lowered_onto_the_ground(nodes: int) -> dict[str, float]:
    """Lower the top of a taut tether from (920, 330) m to (920, 185) m in 100 s and hold it: the lower
    tether is laid on the ground and settles. Energy from the moment the top stops (a closed system:
    the anchor and the top are fixed), kinetic + elastic + gravitational + contact potential, each by the
    nodes' trapezoidal shares."""
    params = load_params(overrides={**CALM, "tether.nodes": nodes})
    props = CableProperties.from_params(params)
    ground = props.ground
    assert ground is not None
    X, Z0, Z1, ramp, end = 920.0, 330.0, 185.0, 100.0, 400.0
    start = static_between(props, (X, Z0))

    def target(t: float) -> np.ndarray:
        return np.array([X, Z0 + (Z1 - Z0) * 0.5 * (1.0 - math.cos(math.pi * min(t, ramp) / ramp))])

    def velocity(t: float) -> np.ndarray:
        rate = (Z1 - Z0) * 0.5 * math.pi / ramp * math.sin(math.pi * t / ramp) if t < ramp else 0.0
        return np.array([0.0, rate])

    surface = _surface(props)
    share = np.full(nodes, props.ds)
    share[[0, -1]] *= 0.5
    strain = np.linspace(-2e-4, 0.01, 100001)
    elastic = cumulative_trapezoid(tension(strain, props), strain, initial=0.0)

    def energies(Y: np.ndarray) -> tuple[float, float]:
        _, z = node_positions(Y, props)
        kinetic = np.sum(share * 0.5 * props.mass_per_length * (Y[:, 0] ** 2 + Y[:, 1] ** 2))
        penetration = surface - z
        penetration[0] = 0.0  # the anchor does not move: its ground force does no work
        potential = np.sum(share * (np.interp(Y[:, 3], strain, elastic) + props.weight_per_length * z
                                    + ground.potential(penetration)))
        return float(kinetic), float(kinetic + potential)

    tether = Tether(start.Y, params, props=props)
    kinetic, total = [], []
    while tether.time < end - 1e-9:
        tether.step(params.sim.dt, velocity, target)
        if tether.time >= ramp + 5.0 - 1e-9:
            k, e = energies(tether.Y)
            kinetic.append(k)
            total.append(e)
    total_a, kinetic_a = np.array(total), np.array(kinetic)
    rest = static_between(props, (X, Z1))
    window = round(50.0 / params.sim.dt)
    return {
        "rise": float(np.max(total_a - np.minimum.accumulate(total_a))),
        "net": float(total_a[-1] - total_a[0]),
        "kinetic_first": float(np.mean(kinetic_a[:window])),
        "kinetic_last": float(np.mean(kinetic_a[-window:])),
        "angle_gap": float(np.max(np.abs(tether.Y[:, 2] - rest.Y[:, 2]))),
        "grounded": rest.grounded_length,
    }


def test_a_tether_laid_on_the_ground_comes_to_rest_without_gaining_energy() -> None:
    """Laid on the ground, the tether comes to rest on the touchdown solution, and its energy does not grow.

    The energy is measured by the nodes' trapezoidal shares, which differ from the energy of the
    discrete motion by an O(ds^2) quadrature and discretisation error: what it may show as a rise is
    that error, so the rise must fall at second order with ds (measured 1.38 J at 51 nodes, 0.23 J at
    101: ratio 6; a ground that pumped energy in would not converge away), and over the settling the
    energy must have fallen (net change < 0). The motion decays: the mean kinetic energy over the last
    50 s is below a tenth of that over the first 50 s after the top stopped (measured: 1/12.5 and
    1/14), and the shape is the static touchdown one within 1e-3 rad."""
    coarse, fine = _lowered_onto_the_ground(51), _lowered_onto_the_ground(101)
    for e in (coarse, fine):
        assert e["grounded"] > 500.0
        assert e["net"] < 0.0
        assert e["kinetic_last"] < 0.1 * e["kinetic_first"]
        assert e["angle_gap"] < 1e-3
    assert fine["rise"] < coarse["rise"] / 3.0
