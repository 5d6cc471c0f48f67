"""aerostat_node through its topics: an exception anywhere in stepping is a reported failure, and ~/reset resumes.

The node runs with faults that a marker /wind sample arms (test/fault_injection.py, a test-only wrapper
started by the harness in place of the entry point; nothing of it ships): one in the input path, one in
the step, one in publishing. For each, in real time and in fast mode: an ERROR on /diagnostics naming
the exception and what the node was doing; no pose while the failure is held (the node still up);
``~/reset`` succeeds; and poses move again, stamped from the reset's time 0 on.
"""

from __future__ import annotations

import itertools
import sys
import time

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from diagnostic_msgs.msg import DiagnosticArray
from fault_injection import CARRIER_WIND, RAISE_IN_INPUT, RAISE_IN_PUBLISH, RAISE_IN_STEP
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from ros_harness import ROOT, listening, ros_graph, wait_until
from std_srvs.srv import Trigger

from tether_sim_ros.qos import OUTPUT_QOS

FAULTS = [
    (RAISE_IN_INPUT, "RuntimeError while taking", "injected fault in the input path"),
    (RAISE_IN_STEP, "simulator error (ZeroDivisionError)", "injected fault in the step"),
    (RAISE_IN_PUBLISH, "OSError while publishing", "injected fault in publishing"),
]


def _errors(listener, start: int) -> list[str]:
    with listener.lock:
        return [s.message for r in listener.messages["/diagnostics"][start:] for s in r.msg.status
                if s.level == b"\x02"]


def _stamp(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture(scope="module", params=["realtime", "fast"])
def faulty(request):
    mode = request.param
    with ros_graph() as graph, listening(graph, {"/aerostat/pose": PoseStamped,
                                                 "/diagnostics": DiagnosticArray}) as listener:
        node = graph.start_command("aerostat_node", [sys.executable, str(ROOT / "test" / "fault_injection.py"),
                                                     "--ros-args", "-p", f"mode:={mode}"])
        wind = listener.node.create_publisher(Vector3Stamped, "/wind", OUTPUT_QOS)
        assert wait_until(lambda: wind.get_subscription_count() >= 1, 40.0), node.text()
        yield mode, listener, node, wind


def _send(wind, mode: str, x: float, t_fast: float) -> None:
    """A /wind sample of ``x`` m/s: stamped now in real time, at ``t_fast`` s of simulated time in fast mode."""
    msg = Vector3Stamped()
    msg.header.frame_id = "map"
    ns = time.time_ns() if mode == "realtime" else round(t_fast * 1e9)
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.vector.x = x
    wind.publish(msg)


@pytest.mark.parametrize(("marker", "kind", "reason"), FAULTS)
def test_a_fault_is_an_error_the_state_held_and_reset_resumes_stepping(faulty, marker, kind, reason):
    mode, listener, node, wind = faulty
    assert listener.call(Trigger, "/aerostat_node/reset", Trigger.Request()).success  # fast mode: from t = 0
    start = listener.count("/aerostat/pose")
    _send(wind, mode, CARRIER_WIND, 2.0)  # fast mode: the wind up to 2 s, so the node steps to there
    assert listener.wait_count("/aerostat/pose", start + 5, timeout=40.0), node.text()
    if mode == "fast":  # all of them: the poses up to 2 s come in a burst
        assert listener.wait_for(lambda: _stamp(listener.messages["/aerostat/pose"][-1].msg) >= 2.0 - 1e-6, 20.0)
    diagnostics = listener.count("/diagnostics")
    _send(wind, mode, marker, 3.0)
    assert listener.wait_for(lambda: any(kind in m and reason in m for m in _errors(listener, diagnostics)),
                             20.0), (_errors(listener, diagnostics), node.text()[-3000:])
    assert "holding the last good state" in _errors(listener, diagnostics)[-1]
    if marker != RAISE_IN_STEP:  # the node's own code: the log has where it happened (the core's reason names it)
        assert node.wait_for_log(f"{reason}\n", 5.0) and "Traceback (most recent call last)" in node.text()
    held = listener.count("/aerostat/pose")
    _send(wind, mode, CARRIER_WIND, 4.0)  # fast mode: wind that would let it step on, were it not held
    assert not listener.wait_count("/aerostat/pose", held + 5, timeout=2.0)  # held (a few may be in flight)
    assert node.popen.poll() is None
    answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request())
    assert answer.success and "back to trim" in answer.message, answer.message
    after = listener.count("/aerostat/pose")
    _send(wind, mode, CARRIER_WIND, 2.0)  # fast mode: the clock restarts at 0 with the reset
    assert listener.wait_count("/aerostat/pose", after + 20, timeout=40.0), node.text()[-3000:]
    with listener.lock:
        stamps = [_stamp(r.msg) for r in listener.messages["/aerostat/pose"][after:]]
    assert all(b > a for a, b in itertools.pairwise(stamps))  # stepping again, time moving on
    if mode == "fast":
        assert stamps[0] == 0.0  # from the reset's trim at t = 0
