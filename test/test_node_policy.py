"""The simulator node's decisions (tether_sim.node_policy), without ROS: output decimation, the
/diagnostics rule around an overload, the duration stop, the failure report, the fast clock's
reminder and the reset plan."""

from __future__ import annotations

import pytest

from tether_sim.messages import ERROR
from tether_sim.node_policy import (
    ClockReminder,
    FailureReport,
    OutputSchedule,
    duration_reached,
    every_steps,
    plan_reset,
)
from tether_sim.params import load_params
from tether_sim.simulation import Simulation

MAIN = ["aerostat/pose", "winch/state"]
SHAPE = "tether/shape"
HEARD = {"aerostat/pose": True, "winch/state": True, SHAPE: True, "joint_state": False}


@pytest.mark.parametrize(("rate_hz", "dt", "expected"), [
    (5.0, 0.02, 10),    # 1 / (5 * 0.02) = 10 exactly
    (3.0, 0.02, 17),    # 16.67 steps: the nearest whole number
    (0.0, 0.02, 1),     # 0: every step
    (1000.0, 0.02, 1),  # faster than the steps: every step, never 0 (a modulo by 0)
    (7.0, 0.01, 14),    # 14.29 -> 14
])
def test_every_steps_is_the_nearest_whole_decimation(rate_hz: float, dt: float, expected: int) -> None:
    assert every_steps(rate_hz, dt) == expected


def test_schedule_publishes_each_topic_at_its_rate_and_only_when_heard() -> None:
    schedule = OutputSchedule(MAIN, SHAPE, also_on={"winch/state": "joint_state"})
    schedule.set_rates(0.02, 10.0, 5.0, 1.0)  # every 5, 10 and 50 steps
    due = [schedule.topics(steps, HEARD) for steps in range(100)]
    # 100 steps of 0.02 s are 2 s: 10 Hz gives 20 messages, 5 Hz 10, the first at step 0
    assert sum("aerostat/pose" in topics for topics in due) == 20
    assert sum(SHAPE in topics for topics in due) == 10
    assert due[0] == [*MAIN, SHAPE] and due[5] == MAIN and due[1] == []
    # nobody on /winch/state: still sent while the joint-state topic is heard, dropped when neither is
    assert schedule.topics(0, {**HEARD, "winch/state": False, "joint_state": True}) == [*MAIN, SHAPE]
    assert schedule.topics(0, {**HEARD, "winch/state": False}) == ["aerostat/pose", SHAPE]
    assert schedule.topics(0, dict.fromkeys(HEARD, False)) == []


@pytest.fixture(scope="module")
def telemetry():
    return Simulation(load_params()).telemetry()


def test_diagnostics_go_out_at_their_rate_at_once_on_an_overload_and_once_after(telemetry) -> None:
    schedule = OutputSchedule(MAIN, SHAPE)
    schedule.set_rates(0.02, 0.0, 5.0, 1.0)  # /diagnostics every 50 steps
    peak = float(max(telemetry.node_tensions_N))
    safe, broken = 1.01 * peak, 0.99 * peak  # breaking loads 1 % either side of the trim's largest tension
    assert schedule.diagnostics(0, telemetry, safe) == (None, True)
    assert schedule.diagnostics(1, telemetry, safe) == (None, False)
    for steps in (2, 3):  # overloaded: an ERROR at every step, whatever the rate
        load, due = schedule.diagnostics(steps, telemetry, broken)
        assert due and load is not None and load.level == ERROR
        assert f"{peak:.0f} N exceeds the breaking load {broken:.0f} N" in load.message
    assert schedule.diagnostics(4, telemetry, safe) == (None, True)  # the one report back to OK
    assert schedule.diagnostics(5, telemetry, safe) == (None, False)
    assert schedule.diagnostics(50, telemetry, safe) == (None, True)


def test_duration_stops_at_the_step_that_reaches_it_despite_rounding() -> None:
    dt, duration = 0.02, 10.0
    accumulated = 0.0
    for _ in range(500):
        accumulated += dt
    assert accumulated < duration  # 9.99999999999998: a plain >= would take step 501
    assert duration_reached(accumulated, duration) and duration_reached(500 * dt, duration)
    assert not duration_reached(499 * dt, duration)
    assert not duration_reached(1.0e7, 0.0)  # 0: run until stopped


def test_a_failure_is_reported_once_and_again_after_a_reset() -> None:
    report = FailureReport()
    assert not report.is_new("")
    assert report.is_new("Newton did not converge")
    assert not report.is_new("Newton did not converge")
    assert report.is_new("simulator error (OSError while publishing)")
    report.clear()
    assert report.is_new("simulator error (OSError while publishing)")


def test_the_clock_is_announced_again_only_after_the_wait() -> None:
    reminder = ClockReminder(after_s=3.0)
    assert not reminder.due(1.0e9)  # nothing announced yet: nothing to repeat
    reminder.announced(0.42, wall_s=100.0)
    assert not reminder.due(102.9) and reminder.due(103.1)
    assert reminder.time_s == 0.42  # the same stamp goes out again


def test_the_reset_rebuilds_only_for_waiting_changes_and_says_which() -> None:
    plain = plan_reset({}, fast=False)
    assert not plain.rebuild and not plain.restart_wind
    assert plain.message(21234.4) == "back to trim at t = 0 (top tension 21234 N)"
    fast = plan_reset({"tether.length": 900.0, "sim.dt": 0.01}, fast=True)
    assert fast.rebuild and fast.restart_wind
    assert fast.message(19999.6) == ("back to trim at t = 0 with tether.length = 900.0, sim.dt = 0.01 "
                                     "(top tension 20000 N)")
