"""The simulator node's ROS pieces, each on its own: taking messages without the executor
(tether_sim_ros.inputs), the /wind and winch-command inputs (tether_sim_ros.simulator_inputs) on a
real core, /diagnostics (tether_sim_ros.diagnostics) and the fast clock (tether_sim_ros.fast_clock).

Messages are serialized by rclpy (``rclpy.serialization``), independently of the project's own CDR
decoder; the logger is a recorder, so each refusal's text is checked.
"""

from __future__ import annotations

import math

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

import rclpy
from geometry_msgs.msg import Vector3Stamped
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.serialization import serialize_message
from ros_harness import ros_graph, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from tether_sim.messages import ERROR, OK, WARN, DiagnosticStatus
from tether_sim.node_policy import ClockReminder
from tether_sim.params import load_params
from tether_sim.simulation import StreamedSimulation
from tether_sim_ros.diagnostics import diagnostic_array
from tether_sim_ros.fast_clock import ClockAnnouncer
from tether_sim_ros.inputs import TakenByTheStepThread, available, float64_value
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.simulator_inputs import WinchCommandInput, WindInput

NS = 1_000_000_000
MAX_WIND = 100.0  # m/s, the node's default max_wind_speed


class Recorder:
    """An rclpy logger's warning(), recorded."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def warning(self, text: str, throttle_duration_sec: float = 0.0) -> None:
        assert throttle_duration_sec > 0.0  # every input warning is throttled: a flood cannot fill the log
        self.lines.append(text)


def wind(stamp_ns: int, x: float, z: float = 0.0, frame: str = "map", y: float = 0.0) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, NS)
    msg.header.frame_id = frame
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


@pytest.fixture()
def core() -> StreamedSimulation:
    return StreamedSimulation(load_params())


def test_wind_samples_are_received_or_refused_with_the_reason(core: StreamedSimulation) -> None:
    log = Recorder()
    taken = WindInput(log)
    taken.take(core, serialize_message(wind(5 * NS // 2, 21.0, -0.5)), origin_ns=NS, max_speed=MAX_WIND)
    assert (core.received, core.refused, core.wind.latest_time) == (1, 0, 1.5)  # 2.5 s after an origin at 1 s
    assert (core.wind.wind_x[0], core.wind.wind_z[0]) == (21.0, -0.5)
    taken.take(core, wind(3 * NS, 19.0), origin_ns=NS, max_speed=MAX_WIND)  # a message (fast mode): the same path
    assert (core.received, core.wind.latest_time) == (2, 2.0)
    refusals = [
        (serialize_message(wind(3 * NS, 20.0)), "not after the last sample"),
        (serialize_message(wind(4 * NS, 20.0, frame="base_link")), "'base_link'"),
        (serialize_message(wind(5 * NS, 150.0)), "exceeds max_wind_speed 100"),
        (serialize_message(wind(6 * NS, math.nan)), "non-finite"),
    ]
    for count, (data, reason) in enumerate(refusals, start=1):
        taken.take(core, data, origin_ns=NS, max_speed=MAX_WIND)
        assert core.refused == count and reason in core.last_refusal, (reason, core.last_refusal)
        assert log.lines[-1].startswith("/wind refused, keeping the last good wind: ")
    assert core.wind.latest_time == 2.0 and len(core.wind) == 2  # the record kept only the good samples
    # refused up to 5 s (the NaN one was stamped 6 s - 1 s): the simulator may step there on the last good wind
    assert core.wind_ready(5.0) and not core.wind_ready(5.1)


def test_winch_commands_are_applied_clipped_or_refused(core: StreamedSimulation) -> None:
    log = Recorder()
    commands = WinchCommandInput(log, "/winch/joint_commands")
    winch = core.simulation.winch
    max_speed = winch.params.max_speed
    commands.take_float64(core, serialize_message(Float64(data=0.25)))
    assert winch.commanded_mps == 0.25 and winch.source_in_force(core.time) == "/winch/command" and not log.lines
    commands.take_float64(core, serialize_message(Float64(data=10.0 * max_speed)))
    assert winch.commanded_mps == max_speed
    assert f"clipped to +{max_speed:g} m/s (allowed [-{max_speed:g}, {max_speed:g}] m/s" in log.lines[-1]
    commands.take_float64(core, serialize_message(Float64(data=math.inf)))
    assert winch.commanded_mps == max_speed and log.lines[-1].startswith("/winch/command refused: ")
    # the joint topic while /winch/command holds the winch: refused, naming the source in force
    joint = JointState(name=["winch"], velocity=[-0.1])
    commands.take_joint_state(core, joint)
    assert winch.commanded_mps == max_speed and "/winch/command" in log.lines[-1]
    lines = len(log.lines)
    commands.take_joint_state(core, JointState(name=["elevator"], velocity=[3.0]))  # not ours: ignored, silently
    assert len(log.lines) == lines and winch.commanded_mps == max_speed
    commands.take_joint_state(core, JointState(name=["winch"], velocity=[0.1, 0.2]))
    assert log.lines[-1].startswith("/winch/joint_commands: ")


def test_the_joint_topic_commands_a_winch_nobody_else_holds(core: StreamedSimulation) -> None:
    log = Recorder()
    WinchCommandInput(log, "/winch/joint_commands").take_joint_state(core, JointState(name=["winch"], velocity=[-0.3]))
    winch = core.simulation.winch
    assert winch.commanded_mps == -0.3 and winch.source_in_force(core.time) == "/winch/joint_commands"
    assert not log.lines


def test_diagnostic_array_carries_every_status_field() -> None:
    statuses = [DiagnosticStatus(ERROR, "aerostat_node: tether load", "over", values={"tension_max_N": "61000.0"}),
                DiagnosticStatus(WARN, "aerostat_node: wind input", "2 refused"), DiagnosticStatus(OK, "x", "ok")]
    msg = diagnostic_array(3 * NS + 7, statuses)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 7)
    assert [(s.level, s.name, s.message, s.hardware_id) for s in msg.status] == [
        (bytes([level]), name, text, "tether_sim") for level, name, text in
        ((ERROR, "aerostat_node: tether load", "over"), (WARN, "aerostat_node: wind input", "2 refused"),
         (OK, "x", "ok"))]
    assert [(v.key, v.value) for v in msg.status[0].values] == [("tension_max_N", "61000.0")]


class _Published:
    def __init__(self) -> None:
        self.messages: list = []

    def publish(self, msg) -> None:
        self.messages.append(msg)


def test_the_fast_clock_announces_and_repeats_the_same_stamp() -> None:
    publisher, log = _Published(), Recorder()
    clock = ClockAnnouncer(publisher, log, ClockReminder(after_s=3.0))
    clock.announce(1.5, origin_ns=0)
    assert (publisher.messages[0].clock.sec, publisher.messages[0].clock.nanosec) == (1, 500_000_000)
    assert not clock.remind(origin_ns=0) and len(publisher.messages) == 1  # announced just now: not yet
    clock.reminder.after_s = -1.0  # any wait is long enough now
    assert clock.remind(origin_ns=0)
    assert publisher.messages[1].clock == publisher.messages[0].clock
    assert "waiting for /wind stamped 1.500 s" in log.lines[-1]


def test_available_takes_what_arrived_without_the_executor() -> None:
    with ros_graph() as graph:
        context = Context()
        rclpy.init(context=context, domain_id=graph.domain_id)
        try:
            node = Node("inputs_test", context=context)
            ran: list = []
            subscription = node.create_subscription(Float64, "winch/command", ran.append, OUTPUT_QOS,
                                                    callback_group=TakenByTheStepThread(), raw=True)
            publisher = node.create_publisher(Float64, "winch/command", OUTPUT_QOS)
            assert wait_until(lambda: publisher.get_subscription_count() == 1, timeout=10.0)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            sent = [0.5, -1.25, 0.0]
            for value in sent:
                publisher.publish(Float64(data=value))
            taken: list[float] = []
            for _ in range(3):
                executor.spin_once(timeout_sec=0.05)  # the executor never runs the group's callback
            assert wait_until(lambda: taken.extend(float64_value(m) for m in available(subscription)) or
                              len(taken) >= len(sent), timeout=10.0)
            assert taken == sent and not ran
            assert list(available(subscription)) == []  # nothing left: returns at once, without blocking
            node.destroy_subscription(subscription)
            assert list(available(subscription)) == []  # destroyed (a node shutting down): quietly nothing
            executor.shutdown()
            node.destroy_node()
        finally:
            rclpy.try_shutdown(context=context)
