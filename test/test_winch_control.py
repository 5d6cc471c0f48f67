"""The constant-tension PI controller (tether_sim.winch_control), offline against the Simulation (no ROS).

The closed loop here is the one winch_controller closes through DDS (test_ros_winch.py): the drum
tension of each step's telemetry -> :class:`TensionController` -> ``Simulation.command_winch`` at the
next step boundary. A set-point step of +-800 N from the trim tension (6891 N at the drum) must settle
within 5 % of the set point inside 60 s of simulated time with the winch inside its limits; the same
with three steps (0.3 s at sim.dt 0.1) of extra delay, more than the node's round trip (a command is
applied at the first step boundary after it arrives: at most one step late in real time).
"""

from __future__ import annotations

import math

import pytest

from tether_sim.params import load_params
from tether_sim.simulation import Simulation
from tether_sim.winch_control import DEFAULT_KI, DEFAULT_KP, TensionController

SETTLE_WITHIN_S = 60.0
BAND = 0.05  # of the set point


@pytest.fixture(scope="module")
def simulation() -> Simulation:
    return Simulation(load_params())


def closed_loop(simulation: Simulation, step_N: float, delay_steps: int, duration: float = 60.0,
                ki: float = DEFAULT_KI) -> tuple[float, list[tuple[float, float, float, float]]]:
    """From trim, the set point at trim + ``step_N``; commands applied ``delay_steps`` steps late.
    Returns the set point and (t, drum tension, length, reel speed) after every step."""
    simulation.reset()
    winch = simulation.params.winch
    setpoint = simulation.telemetry().tension_ground_N + step_N
    controller = TensionController(setpoint, DEFAULT_KP, ki, winch.max_speed)
    telemetry = simulation.telemetry()
    pending = [0.0] * delay_steps
    history = []
    while simulation.time < duration - 1e-9:
        pending.append(controller.update(telemetry.tension_ground_N, telemetry.time_s))
        simulation.command_winch(pending.pop(0))
        telemetry = simulation.advance()
        assert telemetry is not None, simulation.failure
        state = simulation.winch.state
        history.append((telemetry.time_s, telemetry.tension_ground_N, state.length_m, state.speed_mps))
    return setpoint, history


def settling_time(setpoint: float, history: list[tuple[float, float, float, float]]) -> float:
    """The time after which the tension stays within BAND of the set point (inf if it ends outside)."""
    outside = [t for t, tension, _, _ in history if abs(tension - setpoint) > BAND * setpoint]
    if not outside:
        return 0.0
    return math.inf if outside[-1] >= history[-1][0] else outside[-1]


@pytest.mark.parametrize("step_N", [800.0, -800.0])
@pytest.mark.parametrize("delay_steps", [0, 3])
def test_a_set_point_step_settles_within_5_percent_inside_60_s(simulation, step_N, delay_steps):
    setpoint, history = closed_loop(simulation, step_N, delay_steps)
    settled = settling_time(setpoint, history)
    winch = simulation.params.winch
    lengths = [h[2] for h in history]
    speeds = [h[3] for h in history]
    tail = [abs(h[1] - setpoint) for h in history if h[0] > settled]
    last = max(abs(h[1] - setpoint) for h in history[-100:])
    print(f"\nstep {step_N:+.0f} N, delay {delay_steps}: settled at {settled:.1f} s, last 10 s within "
          f"{last:.1f} N; length {min(lengths):.1f}..{max(lengths):.1f} m, "
          f"speed {min(speeds):+.2f}..{max(speeds):+.2f} m/s")
    assert settled < SETTLE_WITHIN_S
    assert max(tail) <= BAND * setpoint
    assert winch.min_length <= min(lengths) and max(lengths) <= winch.max_length
    assert max(abs(v) for v in speeds) <= winch.max_speed + 1e-12
    # haul in to raise the tension, pay out to relieve it
    assert (lengths[-1] < lengths[0]) == (step_N > 0.0)


def test_sign_clamp_and_bad_input():
    controller = TensionController(5000.0, kp=1e-3, ki=0.0, max_speed=1.5)
    assert controller.update(5500.0, 0.0) == pytest.approx(0.5)  # above the set point: pay out
    assert controller.update(4500.0, 0.1) == pytest.approx(-0.5)  # below: haul in
    assert controller.update(50000.0, 0.2) == 1.5  # clamped to max_speed
    with pytest.raises(ValueError, match="nan"):
        controller.update(math.nan, 0.3)
    assert controller.last_time_s == 0.2  # unchanged by the refused update
    with pytest.raises(ValueError, match="tension_setpoint"):
        TensionController(math.inf)


def test_anti_windup_the_integral_does_not_grow_while_saturated():
    controller = TensionController(5000.0, kp=1e-4, ki=1e-3, max_speed=1.5)
    # 100 s at 10 Hz, 10 kN above the set point: kp e = 1.0 m/s, the integral adds 1 m/s per second,
    # so the output saturates at +1.5 m/s after about 0.5 s and stays there
    outputs = [controller.update(15000.0, 0.1 * k) for k in range(1000)]
    assert outputs[0] == pytest.approx(1.0) and all(u == 1.5 for u in outputs[10:])
    wound = controller.integral_mps
    assert wound == pytest.approx(1.5 - 1e-4 * 10000.0)  # stopped where kp e + I reached the limit
    # back at the set point the output is that integral at once (nothing wound up to unwind)
    assert controller.update(5000.0, 100.0) == pytest.approx(wound)
    # time going back (a reset of the simulation) adds no integral
    before = controller.integral_mps
    controller.update(6000.0, 0.0)
    assert controller.integral_mps == before
