"""aerostat_node through its topics: a solver failure is reported on /diagnostics and the last good state held.

The failure is provoked honestly: one Newton iteration and no step subdivision
(``sim.newton_max_iterations:=1``, ``sim.max_subdivisions:=0``) cannot follow a gust, so the first
step after an up-gust sample fails. The core's side of it (state held, nothing non-finite) is
test_simulation.py's; here: the node reports it, publishes nothing more, and ~/reset recovers: with the
solver set back to its defaults (applied at the reset), poses flow again.
"""

from __future__ import annotations

import itertools
import time

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from ros_harness import listening, ros_graph, wait_until
from std_srvs.srv import Trigger

from tether_sim.params import load_params
from tether_sim_ros.qos import OUTPUT_QOS


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _errors(listener) -> list[str]:
    with listener.lock:
        return [s.message for r in listener.messages["/diagnostics"] for s in r.msg.status if s.level == b"\x02"]


@pytest.fixture(scope="module")
def failing():
    with ros_graph() as graph, listening(graph, {"/aerostat/pose": PoseStamped,
                                                 "/diagnostics": DiagnosticArray}) as listener:
        node = graph.start("aerostat_node", "-p", "mode:=realtime", "-p", "sim.newton_max_iterations:=1",
                           "-p", "sim.max_subdivisions:=0")
        yield graph, listener, node


def test_solver_failure_is_reported_and_the_state_held(failing):
    _, listener, node = failing
    # at trim in the steady wind nothing moves: steps converge at once and poses flow
    assert listener.wait_count("/aerostat/pose", 5, timeout=40.0), node.text()
    publisher = listener.node.create_publisher(Vector3Stamped, "/wind", OUTPUT_QOS)
    try:
        assert wait_until(lambda: publisher.get_subscription_count() >= 1, 10.0)
        msg = Vector3Stamped()
        msg.header.frame_id = "map"
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 1_000_000_000)
        msg.vector.x, msg.vector.z = 20.0, 6.0  # a 6 m/s up-gust at the anchor: the lower tether moves at once
        publisher.publish(msg)
        assert listener.wait_for(lambda: any("solver failure" in m for m in _errors(listener)), 20.0), node.text()
        assert node.wait_for_log("solver failure, holding the last good state", 5.0)
        held = listener.count("/aerostat/pose")
        # no further pose: the simulator holds (a few in flight may still arrive)
        assert not listener.wait_count("/aerostat/pose", held + 5, timeout=2.0)
        # the solver back to its defaults, at the reset (the table's rule): the rebuilt simulator steps again
        defaults = load_params().sim
        request = SetParameters.Request(parameters=[
            Parameter("sim.newton_max_iterations", value=defaults.newton_max_iterations).to_parameter_msg(),
            Parameter("sim.max_subdivisions", value=defaults.max_subdivisions).to_parameter_msg()])
        assert all(r.successful for r in listener.call(SetParameters, "/aerostat_node/set_parameters", request).results)
        called = time.time()
        answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request())
        assert answer.success and "back to trim" in answer.message
        assert f"sim.newton_max_iterations = {defaults.newton_max_iterations}" in answer.message
        assert node.popen.poll() is None  # still running

        def resumed() -> list[float]:  # poses of the new run: stamped (wall clock) after the reset was asked for
            return [_stamp(r.msg) for r in listener.messages["/aerostat/pose"] if _stamp(r.msg) > called]

        assert listener.wait_for(lambda: len(resumed()) >= 20, 40.0), node.text()
        stamps = resumed()
        assert all(b > a for a, b in itertools.pairwise(stamps))  # stepping again: time moves on
    finally:
        listener.node.destroy_publisher(publisher)
