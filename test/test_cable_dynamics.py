"""Dynamics of the box-method tether against analytic oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve
from tether_checks import StepAssembly, central_difference_jacobian, random_levels, tether_solver

from tether_sim.cable import (
    BANDS,
    CableProperties,
    dense_from_banded,
    uniform_wind,
)
from tether_sim.params import load_params
from tether_sim.scenarios import PrescribedMotion, run_prescribed_motion
from tether_sim.statics import static_between
from tether_sim.tether import Tether

# a straight taut tether with neither weight nor drag: the textbook string (horizontal through the anchor,
# so in space: no ground)
STRING = {
    "sim.below_anchor": "warn",
    "environment.gravity": 0.0,
    "tether.drag_normal": 0.0,
    "tether.drag_tangential": 0.0,
    "atmosphere.model": "fixed",
    "sim.theta": 0.5,
}


def _straight_taut(nodes: int, tension: float, **overrides: object) -> tuple[Tether, CableProperties]:
    params = load_params(overrides={**STRING, "tether.nodes": nodes, **overrides})
    props = CableProperties.from_params(params)
    Y = np.zeros((nodes, 4))
    Y[:, 3] = tension / props.axial_stiffness  # horizontal (phi = 0), uniform strain
    return Tether(Y, params, props=props), props


# a fixed density: the step's Jacobian leaves out how the density changes with the nodes' heights
FIXED_AIR = {"atmosphere.model": "fixed", "atmosphere.density": 1.1}


@pytest.mark.parametrize("floor", [10.0, 3000.0])
def test_jacobian_matches_finite_differences(floor: float) -> None:
    """The step's own Jacobian (step._jacobian, what Newton factors) equals central differences of the step's
    own residual (step._evaluate) in a uniform wind (floor 3 kN: the slack knee)."""
    nodes = 7
    props = CableProperties.from_params(load_params(overrides={"tether.nodes": nodes, "tether.tension_floor": floor,
                                                               **FIXED_AIR}))
    Y_old, Y_new = random_levels(nodes, seed=3)
    dt, theta, velocity = 0.05, 0.55, np.array([1.3, -0.7])
    assembly = StepAssembly(tether_solver(props, theta), Y_old, 0.0, dt, velocity, uniform_wind(10.0, -2.0))
    J = assembly.jacobian(Y_new)
    J_fd = central_difference_jacobian(assembly, Y_new, relative_step=1e-6)
    # central differences carry O(h^2) truncation and O(eps_machine |R| / h) round-off: about 1e-6
    # relative to the largest entry of each column
    column_scale = np.max(np.abs(J_fd), axis=0)
    assert np.max(np.abs(J - J_fd) / column_scale) < 1e-5


def test_banded_solve_equals_dense_solve() -> None:
    """The banded storage holds the whole Jacobian: banded LU and dense LU give the same update."""
    nodes = 9
    props = CableProperties.from_params(load_params(overrides={"tether.nodes": nodes}))
    Y_old, Y_new = random_levels(nodes, seed=5)
    assembly = StepAssembly(tether_solver(props, 0.52), Y_old, 0.0, 0.05, np.array([0.4, 0.2]), uniform_wind(10.0))
    R = assembly.residual(Y_new)
    ab = assembly.banded_jacobian(Y_new)
    from scipy.linalg import solve_banded

    banded = solve_banded(BANDS, ab, R)
    dense = solve(dense_from_banded(ab), R)
    assert np.allclose(banded, dense, rtol=1e-10, atol=1e-12 * np.max(np.abs(dense)))


def test_rigid_translation_satisfies_compatibility_at_second_order() -> None:
    """A curved cable translating rigidly: compatibility residuals vanish as ds^2.

    With the note's printed sign (-u phi_s in Eq. 4) the fourth row would keep a residual of
    2 u phi_s, which does not shrink with ds; that is checked to be many times larger.
    """
    worst = []
    for nodes in (21, 41, 81):
        props = CableProperties.from_params(load_params(overrides={"tether.nodes": nodes}))
        s = props.arc_length
        phi = 0.3 + 1.1 * s / props.length + 0.2 * np.sin(3.0 * s / props.length)
        eps = 5e-4 + 1e-4 * s / props.length
        velocity = np.array([2.0, -1.5])
        Y = np.column_stack(
            [
                velocity[0] * np.cos(phi) + velocity[1] * np.sin(phi),
                -velocity[0] * np.sin(phi) + velocity[1] * np.cos(phi),
                phi,
                eps,
            ]
        )
        R = StepAssembly(tether_solver(props, 0.5), Y, 0.0, 0.05, velocity).residual(Y)  # in calm air
        boxes = R[2:-2].reshape(-1, 4)
        worst.append(np.max(np.abs(boxes[:, 2:])))
        misprint_term = np.max(np.abs(2 * 0.5 * (Y[1:, 0] + Y[:-1, 0]) * np.diff(phi) / props.ds))
        assert misprint_term > 1e3 * worst[-1]
    ratios = np.array(worst[:-1]) / np.array(worst[1:])
    assert np.all((ratios > 3.6) & (ratios < 4.4)), ratios


def test_axial_wave_reaches_the_anchor_after_L_over_c() -> None:
    """A velocity step along the tether at the top arrives at the anchor after L / sqrt(EA/m).

    Arrival: the anchor tension first exceeds the incident jump sqrt(EA m) du, i.e. half of the
    doubled jump a fixed end reflects. Tolerance as the issue states: 2 dt + 2 ds / c.
    """
    nodes, dt, du = 101, 0.002, 0.1
    tether, props = _straight_taut(nodes, 1500.0, **{"sim.dt": dt})
    c = props.axial_wave_speed
    assert props.length / c == pytest.approx(0.300, abs=0.001)  # the note's tether: 0.30 s
    step = lambda t: np.array([du, 0.0])  # noqa: E731 - the top moves along the (horizontal) tether
    tether.set_top_velocity(step(0.0))
    jump = math.sqrt(props.axial_stiffness * props.mass_per_length) * du
    times, rise = [0.0], [0.0]
    while tether.time < 0.6:
        tether.step(dt, step)
        times.append(tether.time)
        rise.append(tether.tensions()[0] - 1500.0)
    rise = np.array(rise)
    i = int(np.flatnonzero(rise > jump)[0])
    arrival = times[i - 1] + (jump - rise[i - 1]) * (times[i] - times[i - 1]) / (rise[i] - rise[i - 1])
    assert arrival == pytest.approx(props.length / c, abs=2 * dt + 2 * props.ds / c)
    # the fixed end doubles the incident jump (within 10 %: the front is smeared over a few boxes)
    assert np.max(rise) == pytest.approx(2 * jump, rel=0.1)


def test_transverse_string_frequency() -> None:
    """The first transverse mode of a taut string, f = sqrt(T/m) / (2L), within 1 %.

    Measured error at the default 51 nodes and 0.05 s: 1e-4 (dispersion of the box scheme
    (k ds)^2/12 with k ds = pi/50, and (omega dt)^2/12): 1 % is the issue's bound.
    """
    nodes, tension = 51, 1500.0
    tether, props = _straight_taut(nodes, tension, **{"sim.dt": 0.05})
    s = props.arc_length
    tether.Y[:, 1] = 0.01 * np.sin(np.pi * s / props.length)  # 1 cm/s: linear regime
    mid, times, v_mid = nodes // 2, [], []
    while tether.time < 60.0:
        tether.step(0.05, lambda t: np.zeros(2))
        times.append(tether.time)
        v_mid.append(tether.Y[mid, 1])
    times, v_mid = np.array(times), np.array(v_mid)
    i = np.flatnonzero(np.sign(v_mid[:-1]) != np.sign(v_mid[1:]))
    crossings = times[i] - v_mid[i] * (times[i + 1] - times[i]) / (v_mid[i + 1] - v_mid[i])
    frequency = 1.0 / (2.0 * np.mean(np.diff(crossings)))
    exact = math.sqrt(tension / props.mass_per_length) / (2.0 * props.length)
    assert frequency == pytest.approx(exact, rel=0.01)


def _smooth_heave_run(nodes: int, dt: float) -> np.ndarray:
    """Tensions and a velocity, once a second, for a smooth (C2) heave start in a 15 m/s wind."""
    params = load_params(
        overrides={"tether.nodes": nodes, "sim.dt": dt, "sim.theta": 0.5, "sim.newton_tolerance": 1e-11}
    )
    props = CableProperties.from_params(params)
    wind = uniform_wind(15.0)
    shape = static_between(props, (300.0, 900.0), wind)
    tether = Tether(shape.Y, params, wind=wind, props=props)
    omega, amplitude = 2 * math.pi / 20.0, 2.0

    def position(t: float) -> np.ndarray:
        return np.array([300.0, 900.0 + amplitude * (1 - math.cos(omega * t)) ** 2 / 4])

    def velocity(t: float) -> np.ndarray:
        return np.array([0.0, amplitude * (1 - math.cos(omega * t)) * omega * math.sin(omega * t) / 2])

    samples, every = [], round(1.0 / dt)
    for k in range(1, round(20.0 / dt) + 1):
        tether.step(k * dt - tether.time, velocity, position)
        if k % every == 0:
            T = tether.tensions()
            samples.append((T[-1], T[0], tether.Y[nodes // 2, 1]))
    return np.array(samples)


def test_order_of_accuracy_is_two() -> None:
    """Refining ds and dt together (theta = 0.5): the differences between levels fall by 4.

    Measured orders 1.99-2.02 (docs/verification.md); the bound [1.8, 2.2] allows for the next term.
    """
    levels = [_smooth_heave_run(n, dt) for n, dt in ((21, 0.2), (41, 0.1), (81, 0.05))]
    coarse = np.max(np.abs(levels[0] - levels[1]), axis=0)
    fine = np.max(np.abs(levels[1] - levels[2]), axis=0)
    order = np.log2(coarse / fine)
    assert np.all((order > 1.8) & (order < 2.2)), order


def test_slack_and_snap_run_through() -> None:
    """Heave 2 m, 5 s, no wind, tether hanging straight up: the bottom unloads, then snaps.

    It must run to the end, the tension never goes below the floor (so never negative), the
    bottom really unloads to the floor, and the snap peak is finite and converges under step
    refinement: successive halvings change it by less than 5 %, by less each time.
    """
    peaks = []
    for dt in (0.05, 0.025, 0.0125):
        params = load_params(overrides={"sim.dt": dt})
        result = run_prescribed_motion(params, (0.0, 980.6), 0.0, PrescribedMotion(1, 2.0, 5.0), 30.0)
        floor = params.tether.tension_floor
        both = np.concatenate((result.tension_top_N, result.tension_ground_N))
        assert np.all(np.isfinite(both))
        assert np.min(both) >= floor * (1 - 1e-9) > 0.0
        assert np.min(result.tension_ground_N) < 1.01 * floor  # the bottom end went slack
        peaks.append(float(np.max(both)))
    changes = np.abs(np.diff(peaks)) / np.array(peaks[1:])
    assert np.all(changes < 0.05), (peaks, changes)
    assert changes[1] < changes[0], (peaks, changes)
    # a snap is real: well above the static top tension (3.4 kN)
    assert peaks[-1] > 2 * 3.4e3


def test_top_follows_the_prescribed_point_for_600_s() -> None:
    """The integrated top node stays within 0.05 m of the prescribed moving point over 600 s."""
    params = load_params()
    result = run_prescribed_motion(params, (300.0, 900.0), 20.0, PrescribedMotion(1, 2.0, 10.0), 600.0)
    assert result.top_position_error_max_m < 0.05
