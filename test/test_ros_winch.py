"""The winch in the loop across real processes: gust_node + aerostat_node (real time) + commands + winch_controller.

One aerostat_node per module (own domain id, localhost discovery), in real time, fed by a gust_node
publishing the steady mean wind at the anchor (the simulator's wind comes through DDS, as in the
product; a gust or turbulence would move the tension by more than the closed loop's 5 % band), and an
in-process listener that also publishes the commands. In order:

a. /winch/command 1.0 m/s: /winch/state shows the speed at 1 m/s after the drive's ramp and the length
   growing at that speed; the JointState fields (name 'winch', empty frame, length m, speed m/s, drum
   tension N equal to |/winch/load|); 5 m/s is clipped to 1.5 m/s with a warning; NaN is refused and
   publishing goes on; the ros2_control topic-based JointState command (velocity of 'winch') is
   followed, a position-only command refused;
b. commands stop: the winch decelerates within its acceleration limit to 0, and the winch status on
   /diagnostics says timed out, brake engaged (WARN); two sources at once: the first holds the winch, the
   other is refused with a warning naming it, until the first falls silent;
d. closed loop with winch_controller: a +800 N step of the set point from the trim tension settles
   within 5 % inside 60 s of simulated time, the winch inside its limits;
c. the controller killed (SIGKILL): the aerostat node keeps publishing and its winch brakes after
   the command timeout;
and the README's minimal controller, run as written, commands the winch.

Tolerances: the reel speed follows a first-order lag (time constant 0.5 s) of the command, so 5 s
after a step it is within exp(-10) (5e-5) of it; "at the speed" below means within 1e-3 m/s, and the
length, the trapezoidal integral of the speed (tether_sim.winch), then grows at that speed to 1e-3 m/s.
"""

from __future__ import annotations

import itertools
import math
import re
import signal
import sys
import threading
import time
from types import SimpleNamespace

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from readme_snippets import snippet
from ros_harness import BIN, Listener, listening, ros_graph, wait_until
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from tether_sim.params import load_params
from tether_sim_ros.qos import OUTPUT_QOS

WINCH = load_params().winch
SPEED_TOL = 1e-3  # m/s (module docstring)


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class Commander:
    """Publishes a reel-speed command at 10 Hz (wall clock, the node's real time) from the listener's node."""

    def __init__(self, listener: Listener) -> None:
        self.node = listener.node
        self.publisher = self.node.create_publisher(Float64, "/winch/command", OUTPUT_QOS)
        self.joint_publisher = self.node.create_publisher(JointState, "/winch/joint_commands", OUTPUT_QOS)
        self.value: float | None = None
        self.joint = False
        self._lock = threading.Lock()
        self.timer = self.node.create_timer(0.1, self._tick)

    def send(self, value: float | None, joint: bool = False) -> None:
        """Stream ``value`` (m/s) from now on (None: stop); ``joint``: as a JointState velocity command."""
        with self._lock:
            self.value, self.joint = value, joint

    def _tick(self) -> None:
        with self._lock:
            value, joint = self.value, self.joint
        if value is None:
            return
        if joint:
            self.joint_publisher.publish(JointState(name=["winch"], velocity=[value]))
        else:
            self.publisher.publish(Float64(data=value))


@pytest.fixture(scope="module")
def loop():
    heard = {"/winch/state": JointState, "/winch/joint_states": JointState, "/winch/load": WrenchStamped,
             "/diagnostics": DiagnosticArray, "/aerostat/pose": PoseStamped}
    with ros_graph() as graph, listening(graph, heard) as listener:
        gust = graph.start("gust_node", "-p", "model:=steady", "-p", "wait_for_subscribers:=1")
        aerostat = graph.start("aerostat_node", "-p", "mode:=realtime")
        assert listener.wait_count("/winch/state", 1, timeout=40.0), aerostat.text() + gust.text()
        commander = Commander(listener)
        assert wait_until(lambda: commander.publisher.get_subscription_count() >= 1
                          and commander.joint_publisher.get_subscription_count() >= 1, 10.0)
        yield SimpleNamespace(graph=graph, listener=listener, aerostat=aerostat, commander=commander)


def states(listener: Listener, start: int = 0) -> list[JointState]:
    with listener.lock:
        return [r.msg for r in listener.messages["/winch/state"][start:]]


def wait_at_speed(listener: Listener, speed: float, timeout: float, run: int = 10) -> list[JointState]:
    """Wait for ``run`` consecutive new states at ``speed`` (m/s, within SPEED_TOL); returns them."""
    start = listener.count("/winch/state")

    def settled() -> bool:
        tail = [r.msg for r in listener.messages["/winch/state"][start:]][-run:]
        return len(tail) == run and all(abs(m.velocity[0] - speed) <= SPEED_TOL for m in tail)

    assert listener.wait_for(settled, timeout), [m.velocity[0] for m in states(listener, start)][-20:]
    return states(listener, start)[-run:]


def winch_status(listener: Listener, start: int = 0) -> list:
    with listener.lock:
        return [s for r in listener.messages["/diagnostics"][start:] for s in r.msg.status
                if s.name == "aerostat_node: winch"]


def test_a_commands_move_the_winch_and_bad_ones_are_handled(loop):
    listener, commander, aerostat = loop.listener, loop.commander, loop.aerostat
    first = states(listener)[0]
    assert list(first.name) == ["winch"] and first.header.frame_id == ""
    assert first.position[0] == pytest.approx(load_params().tether.length) and first.velocity[0] == 0.0

    commander.send(1.0)
    steady = wait_at_speed(listener, 1.0, timeout=20.0)
    rate = (steady[-1].position[0] - steady[0].position[0]) / (stamp_s(steady[-1]) - stamp_s(steady[0]))
    assert rate == pytest.approx(1.0, abs=SPEED_TOL)
    # fields and units: one joint; effort is the drum tension, the magnitude of /winch/load at the same step
    with listener.lock:
        loads = {stamp_s(r.msg): r.msg.wrench.force for r in listener.messages["/winch/load"]}
        joint_states = {stamp_s(r.msg): r.msg for r in listener.messages["/winch/joint_states"]}
    for msg in steady:
        assert len(msg.position) == len(msg.velocity) == len(msg.effort) == 1
        force = loads[stamp_s(msg)]
        assert msg.effort[0] == pytest.approx(math.hypot(force.x, force.z), rel=1e-12)
        assert joint_states[stamp_s(msg)] == msg  # the ros2_control state topic carries the same message

    start = listener.count("/winch/state")
    began = time.monotonic()
    commander.send(5.0)
    wait_at_speed(listener, WINCH.max_speed, timeout=20.0)
    assert max(m.velocity[0] for m in states(listener, start)) <= WINCH.max_speed
    assert aerostat.wait_for_log("/winch/command 5 m/s clipped to +1.5 m/s", 5.0), aerostat.text()
    # throttled: 10 clipped commands a second, at most one line per WARN_EVERY_S (3 s), each with the count
    lines = [line for line in aerostat.text().splitlines() if "clipped to" in line]
    assert 1 <= len(lines) <= 1 + (time.monotonic() - began) / 3.0, lines
    assert "commands clipped so far" in lines[-1]

    before = listener.count("/winch/state")
    commander.publisher.publish(Float64(data=math.nan))
    assert aerostat.wait_for_log("/winch/command refused: winch command nan m/s", 10.0), aerostat.text()
    assert listener.wait_count("/winch/state", before + 20, timeout=10.0)
    assert aerostat.popen.poll() is None
    diagnostics = listener.count("/diagnostics")
    assert listener.wait_for(lambda: any(int({kv.key: kv.value for kv in s.values}["winch_commands_refused"]) >= 1
                                         for s in winch_status(listener, diagnostics)), 5.0)

    commander.send(-0.5, joint=True)  # ros2_control topic-based: JointState velocity of 'winch'
    wait_at_speed(listener, -0.5, timeout=20.0)
    commander.joint_publisher.publish(JointState(name=["winch"], position=[900.0]))
    assert aerostat.wait_for_log("the winch is speed-controlled", 10.0), aerostat.text()


def test_b_without_commands_the_winch_decelerates_and_brakes(loop):
    listener, commander = loop.listener, loop.commander
    start = listener.count("/winch/state")
    diagnostics = listener.count("/diagnostics")
    commander.send(None)
    stopped = wait_at_speed(listener, 0.0, timeout=20.0)
    assert all(m.velocity[0] == 0.0 for m in stopped)
    speeds = [m.velocity[0] for m in states(listener, start)]
    dt = load_params().sim.dt
    assert all(abs(b - a) <= WINCH.max_acceleration * dt + 1e-12 for a, b in itertools.pairwise(speeds))

    def braked() -> bool:
        for status in winch_status(listener, diagnostics):
            values = {kv.key: kv.value for kv in status.values}
            if (status.level == b"\x01" and "timed out" in status.message and values["winch_brake"] == "engaged"
                    and values["winch_command_timeout"] == "timed out"):
                return True
        return False

    assert listener.wait_for(braked, 10.0), [s.message for s in winch_status(listener, diagnostics)]


def test_b_two_command_sources_the_first_holds_until_silent(loop):
    """+0.3 on /winch/command, then -0.3 on the joint command topic at once: the winch keeps following the first
    source (0.3 m/s), refuses the other with a warning that names the source in force, and /diagnostics says
    which source that is; once /winch/command falls silent for winch.command_timeout, the joint command takes
    over (-0.3 m/s). The rule: tether_sim.winch, "Command sources"."""
    listener, commander, aerostat = loop.listener, loop.commander, loop.aerostat
    commander.send(0.3)
    wait_at_speed(listener, 0.3, timeout=20.0)
    diagnostics = listener.count("/diagnostics")
    start = listener.count("/winch/state")

    def refused() -> bool:  # both at once: the joint command as fast as this loop polls
        commander.joint_publisher.publish(JointState(name=["winch"], velocity=[-0.3]))
        return "winch command from /winch/joint_commands refused: the winch follows /winch/command" in aerostat.text()

    assert wait_until(refused, 10.0, interval=0.05), aerostat.text()[-2000:]
    assert listener.wait_count("/winch/state", start + 20, timeout=10.0)
    assert all(abs(m.velocity[0] - 0.3) <= SPEED_TOL for m in states(listener, start))  # never followed -0.3

    def in_force(source: str) -> bool:
        for status in winch_status(listener, diagnostics):
            values = {kv.key: kv.value for kv in status.values}
            if values["winch_command_source"] == source and int(values["winch_commands_other_source"]) >= 1:
                return True
        return False

    assert listener.wait_for(lambda: in_force("/winch/command"), 10.0)
    commander.send(-0.3, joint=True)  # /winch/command falls silent; the joint commands go on
    wait_at_speed(listener, -0.3, timeout=20.0)
    assert listener.wait_for(lambda: in_force("/winch/joint_commands"), 10.0)
    commander.send(None)


def _controller_command() -> list[str]:
    installed = BIN / "winch_controller"
    # the console entry point once the package is (re)installed; until then the module itself
    return [str(installed)] if installed.exists() else [sys.executable, "-m", "winch_controller.node"]


def test_d_closed_loop_a_set_point_step_settles_within_5_percent(loop):
    listener, graph = loop.listener, loop.graph
    answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request())
    assert answer.success, answer.message
    start = listener.count("/winch/state")
    length = load_params().tether.length  # the winch, braked elsewhere by test b, is back at tether.length

    def at_trim() -> list:
        return [m for m in listener.messages["/winch/state"][start:] if m.msg.position[0] == length]

    assert listener.wait_for(lambda: bool(at_trim()), 10.0)
    trim = at_trim()[0].msg
    assert trim.velocity[0] == 0.0
    setpoint = trim.effort[0] + 800.0

    controller = graph.start_command("winch_controller", [*_controller_command(), "--ros-args", "-p", "rate:=10.0"])
    assert controller.wait_for_log("holding the first tension received", 30.0), controller.text()
    request = SetParameters.Request(parameters=[Parameter("tension_setpoint", value=setpoint).to_parameter_msg()])
    assert listener.call(SetParameters, "/winch_controller/set_parameters", request).results[0].successful
    changed = listener.count("/winch/state")
    assert listener.wait_count("/winch/state", changed + 1, timeout=5.0)
    t_change = stamp_s(states(listener, changed)[0])
    hold = 10.0  # s of simulated time within the band: settled, not passing through (offline: within 3 N)

    def settled_at() -> float | None:
        after = [m for m in states(listener, changed)]
        outside = [stamp_s(m) for m in after if abs(m.effort[0] - setpoint) > 0.05 * setpoint]
        t_last = stamp_s(after[-1]) if after else -math.inf
        t_in = outside[-1] if outside else t_change
        return t_in if t_last - t_in >= hold else None

    assert listener.wait_for(lambda: settled_at() is not None, 60.0 + hold + 10.0), controller.text()
    settled = settled_at() - t_change
    loop_states = states(listener, changed)
    lengths = [m.position[0] for m in loop_states]
    speeds = [m.velocity[0] for m in loop_states]
    print(f"\nclosed loop: set point {setpoint:.0f} N (trim + 800), settled within 5 % {settled:.1f} s after the "
          f"change; length {min(lengths):.1f}..{max(lengths):.1f} m, speed {min(speeds):+.2f}..{max(speeds):+.2f} m/s")
    assert settled <= 60.0
    assert WINCH.min_length <= min(lengths) and max(lengths) <= WINCH.max_length
    assert max(abs(v) for v in speeds) <= WINCH.max_speed
    assert lengths[-1] < lengths[0]  # hauled in to raise the tension
    # the loop ran on the wind the gust node published: the simulator's wind input counts its samples
    with listener.lock:
        simulator = [s for r in listener.messages["/diagnostics"][-5:] for s in r.msg.status
                     if s.name == "aerostat_node: wind input"]
    assert simulator and int({kv.key: kv.value for kv in simulator[-1].values}["received"]) > 100
    loop.controller = controller


def test_c_the_node_survives_the_controller_killed_and_brakes(loop):
    listener, graph = loop.listener, loop.graph
    controller = loop.controller
    diagnostics = listener.count("/diagnostics")
    graph.killed = True  # Fast DDS shared-memory files to clean at the end
    controller.popen.send_signal(signal.SIGKILL)
    controller.popen.wait(timeout=10.0)
    stopped = wait_at_speed(listener, 0.0, timeout=20.0)
    assert all(m.velocity[0] == 0.0 for m in stopped)
    assert listener.wait_for(lambda: any("timed out" in s.message and "brake engaged" in s.message
                                         for s in winch_status(listener, diagnostics)), 10.0)
    before = listener.count("/winch/state")
    assert listener.wait_count("/winch/state", before + 20, timeout=10.0)
    assert loop.aerostat.popen.poll() is None
    # and the aerostat stays up: braked at the length the controller left, the hull flies at its trim height
    # less the ~9 m hauled in (808 m at trim; the tether's angle turns 9 m of length into at most 9 m of height)
    with listener.lock:
        heights = [r.msg.pose.position.z for r in listener.messages["/aerostat/pose"][-50:]]
    assert heights and min(heights) > 790.0, heights[-5:]


def test_readme_minimal_controller_example(loop):
    """The README's minimal controller, run as written but for its set point, hauls the (braked) winch in.

    The set point is put 1500 N above the drum tension now, so that the direction is unambiguous: the script
    commands a haul-in of kp x 1500 = 0.3 m/s, which raises the tension by a few hundred newtons in the
    first second (the plant: about 900 N in 2 s at 1 m/s), so the first states after the winch moves are
    all hauling in. (With the README's own 7000 N the set point may lie within a few newtons of the tension
    the earlier tests left, and the lagged drive may then still pay out while the tension has crossed it.)
    """
    block = snippet("minimal-controller")
    listener = loop.listener
    with listener.lock:
        tension = listener.messages["/winch/state"][-1].msg.effort[0]
    setpoint = tension + 1500.0
    block, replaced = re.subn(r"SETPOINT, KP, MAX_SPEED = ([\d.]+),", f"SETPOINT, KP, MAX_SPEED = {setpoint:.1f},",
                              block)
    assert replaced == 1
    script = loop.graph.workdir / "minimal_winch_controller.py"
    script.write_text(block)
    start = listener.count("/winch/state")
    station = loop.graph.start_command("minimal_winch_controller", [sys.executable, str(script)])
    try:
        assert wait_until(lambda: station.text().count("-> winch") >= 5, 30.0), station.text()

        def moving() -> list[JointState]:
            return [r.msg for r in listener.messages["/winch/state"][start:] if r.msg.velocity[0] != 0.0]

        assert listener.wait_for(lambda: len(moving()) >= 5, 10.0)
    finally:
        status = station.stop(signal.SIGINT)
    assert status == 0 and "Traceback" not in station.text(), station.text()  # Ctrl-C ends it quietly
    for msg in moving()[:5]:
        assert msg.velocity[0] < 0.0 and msg.effort[0] < setpoint, (msg.velocity[0], msg.effort[0], setpoint)
