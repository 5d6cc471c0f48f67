"""The winch: its model (limits, drive, brake, timeout, bad commands) and the tether's moving boundary.

Oracles for the moving boundary (docs/model.md §1.5):

* the analytic Jacobian of the reeled box scheme against central differences;
* an exact solution of the reeled cable equations: a string flowing along its own path at the speed
  ``c`` it is paid out with, under the tension ``T = m (1 + eps) c^2`` (the classical moving-threadline
  result: the momentum flux balances the tension, so any shape is steady in space). The discrete
  residual of that solution vanishes at second order; without the grid's convective term it does not;
* the mass in the air against the mass that crossed the drum;
* a slow reel-out against the static solver at the new lengths (a quasi-static lag proportional to the
  speed);
* a haul-in at the speed limit to the minimum length, against the winch's limits and a tension bound.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from tether_checks import StepAssembly, central_difference_jacobian, random_levels, tether_solver

from tether_sim.cable import (
    CableProperties,
    CableSolverError,
    strain_for_tension,
    uniform_wind,
)
from tether_sim.params import load_params
from tether_sim.simulation import Simulation
from tether_sim.statics import static_between
from tether_sim.tether import Tether
from tether_sim.winch import LIMIT_REACHED_M, CommandSourceError, Winch, WinchProfile, joint_command_speed

# --------------------------------------------------------------------------------------------
# The winch model
# --------------------------------------------------------------------------------------------


def _winch(**overrides: object) -> Winch:
    params = load_params(overrides=overrides)
    return Winch(params.winch, params.tether.length)


def _drive(winch: Winch, speed: float | None, duration: float, dt: float = 0.1) -> list:
    """Step the winch for ``duration`` s at ``dt``, commanding ``speed`` at every step start (None: silence)."""
    states = []
    for _ in range(round(duration / dt)):
        if speed is not None:
            winch.command(speed, winch.state.time_s)
        state = winch.motion(winch.state.time_s + dt)
        states.append((winch.state, state))
        winch.accept(state)
    return states


def test_the_length_is_the_exact_integral_of_the_speed_and_limits_hold() -> None:
    """Each step: ``L_new - L_old = dt (v_old + v_new)/2`` to round-off, ``|dv| <= a dt``, ``|v| <= v_max``."""
    winch = _winch(**{"winch.drive": "ideal"})
    p = winch.params
    steps = _drive(winch, 1.2, 30.0) + _drive(winch, -1.5, 40.0) + _drive(winch, 0.0, 10.0)
    for old, new in steps:
        dt = new.time_s - old.time_s
        assert new.length_m - old.length_m == pytest.approx(0.5 * dt * (old.speed_mps + new.speed_mps), abs=1e-12)
        assert abs(new.speed_mps - old.speed_mps) <= p.max_acceleration * dt * (1 + 1e-12)
        assert abs(new.speed_mps) <= p.max_speed
    assert winch.state.brake and winch.state.speed_mps == 0.0


def test_an_ideal_drive_ramps_at_the_acceleration_limit() -> None:
    winch = _winch(**{"winch.drive": "ideal"})
    states = _drive(winch, 1.0, 3.0)
    speeds = [new.speed_mps for _, new in states]
    # 0.5 m/s^2 from rest: 0.05 m/s per 0.1 s step until 1.0 m/s after 2 s, then held
    assert speeds[:20] == pytest.approx(0.05 * np.arange(1, 21), abs=1e-12)
    assert speeds[20:] == pytest.approx([1.0] * 10, abs=1e-12)
    assert not states[0][1].brake  # released by the command


def test_a_first_order_drive_lags_the_command() -> None:
    """Below the acceleration limit the speed is ``v (1 - exp(-t/tau))``, the lag integrated exactly."""
    winch = _winch(**{"winch.drive": "first_order", "winch.time_constant": 0.5})
    states = _drive(winch, 0.2, 2.0)  # initial slope 0.2/0.5 = 0.4 m/s^2 < 0.5: the limit never binds
    t = np.array([new.time_s for _, new in states])
    assert [new.speed_mps for _, new in states] == pytest.approx(0.2 * (1 - np.exp(-t / 0.5)), abs=1e-12)


def test_commands_beyond_the_speed_limit_are_clipped_and_bad_ones_refused() -> None:
    winch = _winch()
    result = winch.command(5.0, 0.0)
    assert result.clipped and result.speed_mps == winch.params.max_speed
    assert winch.command(-7.0, 0.1).speed_mps == -winch.params.max_speed
    assert winch.clipped_commands == 2
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match=r"winch command .* m/s: expected a finite reel speed within \[-1.5, 1.5"):
            winch.command(bad, 0.2)
    assert winch.commanded_mps == -winch.params.max_speed  # the last valid command is kept
    assert winch.command_time_s == 0.1  # ... and its timeout keeps running
    assert winch.refused_commands == 3


def test_a_lost_controller_decelerates_to_rest_and_brakes() -> None:
    """Commands stop: after ``command_timeout`` the winch decelerates at ``max_acceleration`` and brakes.

    Paying out at 1.5 m/s (ideal drive), last command at t = 10 s, timeout 1 s: from 11 s the speed falls by
    0.05 m/s per step, 30 steps, so it is at rest and braked at 14.0 s; the tether paid out during the stop
    is v^2/(2a) = 2.25 m (the trapezoid of the linear ramp, exactly).
    """
    winch = _winch(**{"winch.drive": "ideal", "winch.command_timeout": 1.0})
    _drive(winch, 1.5, 10.0)
    assert winch.state.speed_mps == 1.5
    length_at_silence = None
    for old, new in _drive(winch, None, 6.0):
        if old.time_s == pytest.approx(11.0):
            length_at_silence = old.length_m
            assert new.timed_out and new.speed_mps == pytest.approx(1.45)
        if new.time_s < 11.0 - 1e-9:
            assert new.speed_mps == 1.5 and not new.brake
        if new.time_s > 14.0 + 1e-9:
            assert new.brake and new.speed_mps == 0.0
    assert winch.state.timed_out and winch.state.brake
    assert winch.state.length_m - length_at_silence == pytest.approx(1.5**2 / (2 * 0.5), abs=1e-9)


def test_one_command_source_holds_the_winch_until_it_falls_silent_for_the_timeout() -> None:
    """Two sources at once (+0.3 on A, -0.3 on B, as the node's two topics): the first holds the winch, the other is
    refused (named, counted, nothing changed) until A has given no valid command for ``command_timeout``; then B
    takes over. A NaN from A does not extend its hold (silence means no valid command)."""
    winch = _winch(**{"winch.drive": "ideal", "winch.command_timeout": 1.0})
    assert winch.source_in_force(0.0) == ""
    winch.command(0.3, 0.0, "A")
    for t in (0.0, 0.5, 1.0):  # within the timeout of A's command at t = 0: B is refused
        with pytest.raises(CommandSourceError, match=r"from B refused: the winch follows A .*command_timeout"):
            winch.command(-0.3, t, "B")
        assert winch.commanded_mps == 0.3 and winch.source_in_force(t) == "A"
    assert winch.foreign_commands == 3
    winch.command(0.2, 1.0, "A")  # A keeps commanding: its hold runs from its latest valid command
    with pytest.raises(ValueError):
        winch.command(math.nan, 1.9, "A")  # refused, and not a command: the hold still runs from t = 1.0
    with pytest.raises(CommandSourceError):
        winch.command(-0.3, 2.0, "B")  # 1.0 s after A's last valid command: not more than the timeout
    assert winch.source_in_force(2.0 + 1e-9) == ""  # A silent for longer than the timeout: nobody holds
    assert winch.command(-0.3, 2.1, "B").speed_mps == -0.3
    assert winch.source_in_force(2.1) == "B" and winch.commanded_mps == -0.3
    with pytest.raises(CommandSourceError, match="follows B"):
        winch.command(0.3, 2.2, "A")
    winch.reset(winch.params.min_length + 10.0, 3.0)  # a reset forgets the source with the command
    assert winch.source_in_force(3.0) == "" and winch.command(0.3, 3.0, "A").speed_mps == 0.3


def test_a_joint_state_command_gives_the_winch_velocity_or_says_why_not() -> None:
    assert joint_command_speed(["arm", "winch"], [], [0.1, -0.4], []) == -0.4  # the velocity of 'winch', by index
    assert joint_command_speed(["arm"], [], [0.1], []) is None  # not a command for the winch
    with pytest.raises(ValueError, match=r"1 position, 0 velocity, 0 effort values for 1 names: the winch is "
                                         r"speed-controlled"):
        joint_command_speed(["winch"], [900.0], [], [])


def test_bad_commands_alone_end_in_the_brake() -> None:
    """A stream of NaN after one good command: the good one's timeout runs out and the winch brakes."""
    winch = _winch(**{"winch.drive": "ideal"})
    winch.command(1.0, 0.0)
    for _ in range(80):
        with pytest.raises(ValueError):
            winch.command(math.nan, winch.state.time_s)
        winch.accept(winch.motion(winch.state.time_s + 0.1))
    assert winch.state.brake and winch.state.timed_out and winch.state.speed_mps == 0.0


@pytest.mark.parametrize(("command", "limit"), [(1.5, "max"), (-1.5, "min")])
def test_the_winch_stops_at_its_length_limits_within_the_acceleration_limit(command: float, limit: str) -> None:
    """Driven into a limit at full speed: it decelerates at most at ``max_acceleration``, never passes the
    limit and stops within :data:`LIMIT_REACHED_M` of it, braked, reporting the limit."""
    winch = _winch(**{"winch.drive": "ideal"})
    p = winch.params
    steps = _drive(winch, command, 800.0)
    for old, new in steps:
        assert abs(new.speed_mps - old.speed_mps) <= p.max_acceleration * 0.1 * (1 + 1e-12)
        assert p.min_length <= new.length_m <= p.max_length
    end = p.max_length if limit == "max" else p.min_length
    assert abs(winch.state.length_m - end) <= LIMIT_REACHED_M
    assert winch.state.brake and winch.state.limit == limit and winch.state.speed_mps == 0.0
    # and it leaves the limit again when told to go the other way
    _drive(winch, -command, 2.0)
    assert not winch.state.brake and winch.state.limit == ""


def test_a_profile_is_read_from_csv_and_bad_rows_are_named(tmp_path) -> None:
    good = tmp_path / "profile.csv"
    good.write_text("t_s,speed_mps\n0,0\n10,1.0\n20,1.0\n30,0\n")
    profile = WinchProfile.from_csv(good)
    assert profile.speed_at(5.0) == pytest.approx(0.5) and profile.speed_at(99.0) == 0.0
    for text, fragment in [
        ("t_s,speed_mps\n0,0\n0,1\n", "row 2: time 0.0 s after 0.0 s: expected strictly increasing"),
        ("t_s,speed_mps\n0,0\n1,nan\n", "row 2: time 1.0 s, speed nan m/s: expected finite"),
        ("t_s,speed_mps\n0,x\n", "row 1: t_s = '0', speed_mps = 'x': expected numbers"),
        ("time,speed\n0,0\n", "expected a CSV with the columns t_s and speed_mps"),
    ]:
        bad = tmp_path / "bad.csv"
        bad.write_text(text)
        with pytest.raises(ValueError, match=fragment.replace("(", r"\(")):
            WinchProfile.from_csv(bad)


# --------------------------------------------------------------------------------------------
# The moving boundary of the box scheme
# --------------------------------------------------------------------------------------------


def test_reeled_jacobian_matches_finite_differences() -> None:
    """The convective term's and the exit rows' derivatives in the step's own Jacobian (step._jacobian) equal
    central differences of its own residual: old and new levels of different lengths and reel speeds (paying
    out at 0.7 m/s, hauling in at 1.1 m/s at the new level), in a uniform wind and a fixed density (what the
    Jacobian leaves out does not vary)."""
    nodes = 7
    params = load_params(overrides={"tether.nodes": nodes, "atmosphere.model": "fixed"})
    props = CableProperties.from_params(params, length=900.0)
    Y_old, Y_new = random_levels(nodes, seed=11)
    dt, theta, velocity = 0.05, 0.55, np.array([1.3, -0.7])
    solver = tether_solver(props, theta, length_old=900.0, reel_old=0.7, length_new=900.04, reel_new=-1.1)
    assembly = StepAssembly(solver, Y_old, 0.0, dt, velocity, uniform_wind(10.0, -2.0))
    J = assembly.jacobian(Y_new)
    J_fd = central_difference_jacobian(assembly, Y_new, relative_step=1e-6)
    # central differences: O(h^2) truncation and O(eps_machine |R| / h) round-off, ~1e-6 of each column's scale
    column_scale = np.max(np.abs(J_fd), axis=0)
    assert np.max(np.abs(J - J_fd) / column_scale) < 1e-5


FLOWING = {
    "environment.gravity": 0.0, "tether.drag_normal": 0.0, "tether.drag_tangential": 0.0, "sim.theta": 0.5,
    "sim.below_anchor": "warn",
}
FLOW_SPEED = 40.0  # m/s: T = m (1+eps) c^2 = 480 N, far above the 10 N tension floor (its law is then EA eps)


def _path_angle(s: np.ndarray, scale: float) -> np.ndarray:
    """The fixed path the flowing string follows: tangent angle (rad) against unstretched arc length s (m)."""
    return 0.3 + 0.6 * s / scale + 0.2 * np.sin(3.0 * s / scale)


def _flowing_level(props: CableProperties, length: float, scale: float) -> np.ndarray:
    """The flowing string's state at the nodes of a tether of ``length``: u = (1+eps) c, v = 0, phi on the path."""
    m, c = props.mass_per_length, FLOW_SPEED
    eps = 0.0
    for _ in range(20):  # T(eps) = m (1 + eps) c^2, a fixed point that contracts by m c^2/EA ~ 4e-5
        eps = float(strain_for_tension(m * (1.0 + eps) * c * c, props))
    s = np.linspace(0.0, length, props.nodes)
    return np.column_stack([np.full(props.nodes, (1.0 + eps) * c), np.zeros(props.nodes), _path_angle(s, scale),
                            np.full(props.nodes, eps)])


def _flowing_residual(nodes: int, convective: bool) -> float:
    """Largest scaled residual of the exact flowing string over one step of the reeled box scheme."""
    params = load_params(overrides={**FLOWING, "tether.nodes": nodes})
    length = 500.0
    ds = length / (nodes - 1)
    dt = 0.5 * ds / FLOW_SPEED  # refined with ds: the error is O(ds^2 + dt^2)
    props_old = CableProperties.from_params(params, length=length)
    props_new = CableProperties.from_params(params, length=length + FLOW_SPEED * dt)
    Y_old = _flowing_level(props_old, props_old.length, length)
    Y_new = _flowing_level(props_new, props_new.length, length)
    reel = FLOW_SPEED if convective else 0.0
    phi_top = Y_new[-1, 2]
    top_velocity = Y_new[-1, 0] * np.array([math.cos(phi_top), math.sin(phi_top)])
    solver = tether_solver(props_old, 0.5, length_old=props_old.length, reel_old=reel, length_new=props_new.length,
                           reel_new=reel)
    R = StepAssembly(solver, Y_old, 0.0, dt, top_velocity).residual(Y_new)
    # the equations themselves (momentum rows in N/m, compatibility rows in 1/s), each row type on the scale of
    # its largest term: m c^2 phi_s (the tension times the curvature) and c phi_s
    boxes = R[2:-2].reshape(-1, 4)
    curvature = 1.6 / length  # the path's largest phi_s (0.6 + 0.2 * 3) / L
    m = props_new.mass_per_length
    scale = np.array([m * FLOW_SPEED**2 * curvature] * 2 + [FLOW_SPEED * curvature] * 2)
    return float(max(np.max(np.abs(boxes / scale)), np.max(np.abs(R[[0, 1, -2, -1]]))))


def test_a_string_flowing_along_its_path_is_a_discrete_solution_at_second_order() -> None:
    """The exact reeled solution (module docstring) leaves a residual that falls as ds^2 (ratio 4 per halving),
    in every row; without the moving grid's convective term the residual stays O(1) (the material's motion
    along the grid is missed: the compatibility rows keep (1+eps) c phi_s (1 - xi))."""
    worst = [_flowing_residual(nodes, True) for nodes in (21, 41, 81)]
    ratios = np.array(worst[:-1]) / np.array(worst[1:])
    assert np.all((ratios > 3.6) & (ratios < 4.4)), (worst, ratios)
    assert _flowing_residual(81, False) > 1e3 * worst[-1]


class FlowingCatenary:
    """A chain paid out along its own catenary: the exact steady flow of the reeled equations under gravity.

    In steady flow along a fixed path at unstretched flux ``c`` the material's acceleration is
    ``c d/ds[(1+eps) c t]``, so the momentum balance is the static one with the *effective tension*
    ``P = T - m (1+eps) c^2`` (the moving-chain result): ``P cos(phi) = H``, ``P sin(phi) = V_0 + w s``, and
    ``T = EA eps`` gives ``eps = (P + m c^2)/(EA - m c^2)``. Subcritical (``P > 0``: waves travel upstream),
    so the flow is well posed. ``s`` (m): unstretched arc length from the drum, which pays out at ``c``.
    """

    H, V0, SPEED = 600.0, 400.0, 30.0  # N, N, m/s: m c^2 = 270 N against P >= 721 N

    def __init__(self, props: CableProperties) -> None:
        self.m, self.w, self.EA = props.mass_per_length, props.weight_per_length, props.axial_stiffness

    def level(self, s: np.ndarray) -> np.ndarray:
        """The state ``[u, v, phi, eps]`` of the material at arc lengths ``s``."""
        V = self.V0 + self.w * s
        P = np.hypot(self.H, V)
        mc2 = self.m * self.SPEED**2
        eps = (P + mc2) / (self.EA - mc2)
        return np.column_stack([(1.0 + eps) * self.SPEED, np.zeros_like(s), np.arctan2(V, self.H), eps])

    def position(self, s: float) -> np.ndarray:
        """The path's point (m, anchor frame) at arc length ``s`` (fine quadrature of (1+eps) t)."""
        grid = np.linspace(0.0, s, 8001)
        Y = self.level(grid)
        stretch = 1.0 + Y[:, 3]
        return np.array([np.trapezoid(stretch * np.cos(Y[:, 2]), grid), np.trapezoid(stretch * np.sin(Y[:, 2]), grid)])

    def top_velocity(self, s: float) -> np.ndarray:
        u, _, phi, _ = self.level(np.array([s]))[0]
        return u * np.array([math.cos(phi), math.sin(phi)])


def test_the_compiled_step_carries_a_chain_paid_out_along_its_catenary() -> None:
    """The whole compiled step (moving exit rows, convective term, changing spacing, weight, integrated positions)
    against the exact flow of :class:`FlowingCatenary`: 5 s of pay-out at 30 m/s, 150 m (30 % of the tether)
    crossing the drum. The nodes stay on the path within a second-order discretisation error: it falls about 4
    times per halving of ds (and dt with it), and is below 2 cm at 81 nodes over a 650 m tether (measured
    4.2 and 1.06 cm, most of it the trapezoidal positions' own error at the top)."""
    errors = []
    for nodes in (41, 81):
        length = 500.0
        params = load_params(overrides={**FLOWING, "environment.gravity": 9.80665, "tether.nodes": nodes,
                                        "sim.dt": 0.2 * 40 / (nodes - 1)})
        props = CableProperties.from_params(params, length=length)
        flow = FlowingCatenary(props)
        c = flow.SPEED
        tether = Tether(flow.level(props.arc_length), params, props=props)
        tether.solver.set_length(length, c)  # already paying out: the first step's old level is reeled too
        dt = params.sim.dt
        for k in range(round(5.0 / dt)):
            t_new = (k + 1) * dt
            # no drift correction: the integrated top starts off the exact path by the trapezoid rule's own
            # O(ds^2) error, and pulling it onto the path would shake the chain
            tether.step(dt, lambda t, L=length, f=flow, c=c: f.top_velocity(L + c * t), reel=(length + c * t_new, c))
        assert tether.length == pytest.approx(length + c * 5.0, rel=1e-12)
        x, z = tether.positions()
        exact = np.array([flow.position(s) for s in np.linspace(0.0, tether.length, nodes)])
        errors.append(float(np.max(np.hypot(x - exact[:, 0], z - exact[:, 1]))))
    assert 3.0 < errors[0] / errors[1] < 5.0, errors
    assert errors[1] < 0.02, errors


# --------------------------------------------------------------------------------------------
# The winch in the coupled model
# --------------------------------------------------------------------------------------------


def test_the_mass_in_the_air_changes_by_the_mass_that_crossed_the_drum() -> None:
    """A 100 m reel-out of the aerostat at 20 m/s (1 m/s after the drive's ramp): the tether's mass in the air,
    ``m L``, against the mass that crossed the drum, ``m`` times the trapezoid of the exit's material flux
    ``u_0/(1+eps_0)`` of the solved levels (what left the drum, measured at the tether's own boundary node).
    They agree to 1e-6 relative (the exit rows are linear, solved exactly by every Newton step: the measured
    error is round-off). A flux taken as ``u_0`` instead (forgetting the stretch) would be off by eps_0,
    2e-3, and fail."""
    params = load_params()
    sim = Simulation(params)
    m = params.tether.mass_per_length
    crossed = 0.0
    previous = float(sim.system.Y[0, 0] / (1.0 + sim.system.Y[0, 3]))
    length_0 = sim.system.length
    while sim.system.length - length_0 < 100.0 - 1e-9:
        remaining = 100.0 - (sim.system.length - length_0)
        sim.command_winch(1.0 if remaining > 0.75 else 0.0)  # stop at ~100 m (first-order drive, 0.5 s lag)
        sim.step()
        flux = float(sim.system.Y[0, 0] / (1.0 + sim.system.Y[0, 3]))
        crossed += 0.5 * sim.dt * (previous + flux)
        previous = flux
        if sim.winch.state.brake:
            break
    paid_out = sim.system.length - length_0
    assert 99.0 < paid_out < 101.0
    assert abs(m * paid_out - m * crossed) <= 1e-6 * m * paid_out


def test_a_slow_reel_out_passes_through_the_static_equilibria() -> None:
    """The tether alone, its top held at (430, 860) m in a 10 m/s wind, paid out from 980 m: at 1000, 1020 and
    1040 m its shape against the static solver's at that length. The dynamic shape lags the static one by an
    amount proportional to the reel speed (the drag of its own motion and its inertia): halving the speed
    halves the deviation (ratio 2 within 20 %), and the deviation extrapolated to zero speed (2 d_slow - d_fast)
    is below a tenth of the slow run's, i.e. the reeled tether converges to the static equilibria."""
    params = load_params(overrides={"winch.drive": "ideal"})
    wind = uniform_wind(10.0)
    top = (430.0, 860.0)
    checkpoints = (1000.0, 1020.0, 1040.0)

    def deviations(speed: float) -> np.ndarray:
        props = CableProperties.from_params(params)
        tether = Tether(static_between(props, top, wind).Y, params, wind=wind, props=props)
        winch = Winch(params.winch, props.length)
        out = []
        for L in checkpoints:
            while tether.length < L:
                winch.command(speed, winch.state.time_s)
                state = winch.motion(winch.state.time_s + params.sim.dt)
                tether.step(params.sim.dt, lambda t: np.zeros(2), lambda t: np.array(top),
                            reel=(state.length_m, state.speed_mps))
                winch.accept(state)
            # the static shape of the length reached (within one step's pay-out of the checkpoint)
            static = static_between(CableProperties.from_params(params, length=tether.length), top, wind)
            x, z = tether.positions()
            out.append(float(np.max(np.hypot(x - static.x, z - static.z))))
        return np.array(out)

    fast, slow = deviations(0.2), deviations(0.1)
    assert np.all((fast / slow > 1.6) & (fast / slow < 2.4)), (fast, slow)
    assert np.all(np.abs(2 * slow - fast) < 0.1 * slow), (fast, slow)


def test_a_fast_haul_in_stops_at_the_minimum_length_without_a_spurious_tension_spike() -> None:
    """Hauling in from 980 m at the speed limit (1.5 m/s) to the minimum, 300 m, at 20 m/s wind.

    The winch stops within 0.1 mm of 300 m, braked, never below it. The stop is physical: the hull, moving
    towards the drum at ~1.5 m/s, must be decelerated, which takes pull *off* the tether (stopping a haul-in
    relieves it; the hull overshoots towards the drum), so the tension may only fall when the stop begins and
    a rise above its value then would be spurious. How far it can fall is bounded by the largest tension
    change a speed change dv can cause in a spring (k = EA/L_min) holding a mass M (the hull's 1640 kg with
    added mass, plus a third of the tether's 90 kg): that of a sudden stop, dv sqrt(k M) = 6.3 kN (the winch's
    3 s ramp gives less; measured 1.95 kN)."""
    params = load_params()
    sim = Simulation(params)
    out = sim.run(560.0, winch_profile=WinchProfile(np.array([0.0]), np.array([-1.5])))
    length, tension = out["tether_length_m"], out["tension_top_N"]
    assert length.min() >= params.winch.min_length
    assert abs(length[-1] - params.winch.min_length) <= LIMIT_REACHED_M
    assert sim.winch.state.brake and sim.winch.state.limit == "min"
    start = np.flatnonzero(out["reel_speed_mps"] <= -1.5 + 1e-12)[-1]  # the last level at full speed: the stop begins
    EA = params.tether.elastic_modulus * math.pi * params.tether.diameter**2 / 4
    mass = params.hull.mass + params.tether.mass_per_length * params.winch.min_length / 3
    bound = 1.5 * math.sqrt(EA / params.winch.min_length * mass)
    assert tension[start:].max() <= tension[start] * (1 + 1e-9)
    assert tension[start] - tension[start:].min() < bound


def test_the_shipped_example_profile_is_valid_and_within_the_limits() -> None:
    """docs/examples/winch_profile.csv (docs/cli.md's example): readable, and never beyond winch.max_speed."""
    from pathlib import Path

    profile = WinchProfile.from_csv(Path(__file__).resolve().parent.parent / "docs" / "examples" / "winch_profile.csv")
    assert np.max(np.abs(profile.speeds_mps)) <= load_params().winch.max_speed
    assert profile.speed_at(50.0) == -1.5 and profile.speed_at(200.0) == 1.0


def test_a_reeled_step_that_fails_part_way_leaves_the_winch_as_it_was() -> None:
    """A subdivided step whose first half converges (the tether paid out by half the step's length) and whose
    second half cannot (a top velocity that is not a number) fails as a whole: the state, the time and the
    winch's constants (deployed length, spacing, reel speeds) are those from before the step, not the first
    half's."""
    params = load_params(overrides={"tether.nodes": 11, "sim.max_subdivisions": 2, "sim.below_anchor": "warn"})
    props = CableProperties.from_params(params)
    Y = np.zeros((props.nodes, 4))
    Y[:, 2], Y[:, 3] = 0.8, 1e-3
    tether = Tether(Y, params, props=props)
    before = tether.solver.reel_snapshot(), tether.Y.copy()

    def top_velocity(t: float) -> np.ndarray:  # calm up to the step's middle, then no velocity at all
        return np.zeros(2) if t <= 0.05 + 1e-12 else np.array([np.nan, 0.0])

    with pytest.raises(CableSolverError, match="did not converge"):
        tether.step(0.1, top_velocity, reel=(props.length + 0.05, 0.5))
    assert tether.stats.subdivisions == 2  # the whole step, then its failing second half, halved
    assert tether.solver.reel_snapshot() == before[0] and tether.length == props.length
    assert np.array_equal(tether.Y, before[1]) and tether.time == 0.0
