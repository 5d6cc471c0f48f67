"""Lazy publishing: aerostat_node writes an output only while someone is matched to it (MatchedEndpoints).

What must hold for a user: a subscriber that joins a running simulator starts hearing its topic within
the refresh cycle (one endpoint asked per step) and from then on hears every step, with no gaps; and the
round-robin bookkeeping itself asks each endpoint in turn and survives a destroyed handle.
"""

from __future__ import annotations

import itertools

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.exceptions import InvalidHandle
from ros_harness import listening, ros_graph

from tether_sim_ros.matching import MatchedEndpoints


class _Publisher:
    def __init__(self, count: int) -> None:
        self.count, self.asked = count, 0

    def get_subscription_count(self) -> int:
        self.asked += 1
        return self.count


class _Subscription:
    def __init__(self, count: int) -> None:
        self.count, self.asked = count, 0

    def get_publisher_count(self) -> int:
        self.asked += 1
        if self.count < 0:
            raise InvalidHandle("destroyed")
        return self.count


def test_each_endpoint_is_asked_in_turn():
    a, b, c = _Publisher(0), _Publisher(2), _Subscription(1)
    matched = MatchedEndpoints({"a": a, "b": b, "c": c})
    assert matched.matched == {"a": False, "b": True, "c": True}  # refresh_all at construction
    a.count, c.count = 1, -1  # a subscriber arrives on a; c's handle is destroyed (shutting down)
    matched.refresh()  # asks a
    assert matched.matched == {"a": True, "b": True, "c": True}
    matched.refresh()  # asks b
    assert (a.asked, b.asked, c.asked) == (2, 2, 1)
    matched.refresh()  # asks c: a destroyed handle counts as nobody
    assert matched.matched["c"] is False
    matched.refresh()  # and round again to a
    assert (a.asked, b.asked, c.asked) == (3, 2, 2)


# endpoints the node asks in turn (tether_sim_ros.matching in aerostat_node): its 8 outputs, the joint
# state and two command subscriptions
_ENDPOINTS = 11


@pytest.fixture(scope="module")
def running():
    with ros_graph() as graph, listening(graph, {"/aerostat/pose": PoseStamped}) as listener:
        yield listener, graph.start("aerostat_node", "-p", "mode:=realtime")


def test_a_late_subscriber_hears_every_step_once_matched(running):
    listener, node = running
    assert listener.wait_count("/aerostat/pose", 20, timeout=40.0), node.text()
    dt_ns = 100_000_000  # sim.dt 0.1 s, the default
    listener.subscribe("/aerostat/odom", Odometry)
    listener.subscribe("/tether/load", WrenchStamped)
    # discovery takes a moment, then at most one refresh cycle (_ENDPOINTS steps, 1.1 s at 10 Hz) passes
    # before the node sees the match; 30 s is far beyond both
    assert listener.wait_count("/aerostat/odom", 2 * _ENDPOINTS, timeout=30.0), node.text()
    assert listener.wait_count("/tether/load", 2 * _ENDPOINTS, timeout=10.0), node.text()
    with listener.lock:
        for topic in ("/aerostat/odom", "/tether/load"):
            stamps = [r.msg.header.stamp.sec * 1_000_000_000 + r.msg.header.stamp.nanosec
                      for r in listener.messages[topic]]
            gaps = {round((b - a) / dt_ns) for a, b in itertools.pairwise(stamps)}
            assert gaps == {1}, f"{topic}: steps between consecutive messages {sorted(gaps)} (every step: {{1}})"
