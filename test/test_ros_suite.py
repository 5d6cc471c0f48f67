"""The node suite in real time, across real processes: gust_node + aerostat_node + recorder_node.

One suite per module (own domain id, localhost discovery); an in-process listener hears every
topic. Checks: every topic with its documented type and rate, latency, the quaternion against the
model's pitch, bad /wind refused while publishing goes on,
parameters refused at run time with a reason, the breaking-load ERROR, the services, and the
recorder's file after SIGTERM read back by rosbags with every message deserialized, each logged at
its receive time (after its stamp and its publication). (The README's ground station runs in
test_ros_cli.py, with the nodes of its own quick start.)
"""

from __future__ import annotations

import math
import signal
import statistics
import time
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.srv import DescribeParameters, SetParameters
from rclpy.parameter import Parameter
from ros_harness import ROOT, listening, ros_graph, wait_until
from std_srvs.srv import Trigger

from tether_sim.bag import bag_summary, decode, read_bag
from tether_sim.frames import pitch_from_quaternion, pitch_to_quaternion
from tether_sim.interfaces import definition
from tether_sim.messages import TOPICS
from tether_sim.params import load_params
from tether_sim.system import solve_trim
from tether_sim_ros.conversions import message_class
from tether_sim_ros.qos import OUTPUT_QOS

LIVE_TOPICS = [info for info in TOPICS if info.name != "clock"]


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture(scope="module")
def suite():
    live = {info.topic: message_class(info.type) for info in LIVE_TOPICS}
    with ros_graph() as graph, listening(graph, live) as listener:
        bag = graph.workdir / "live.mcap"
        recorder = graph.start("recorder_node", "-p", f"output:={bag}")
        gust = graph.start("gust_node", "-p", "gust.start:=1.0", "-p", "wait_for_subscribers:=3")
        aerostat = graph.start(
            "aerostat_node",
            "--params-file",
            str(ROOT / "config" / "kari_32m.yaml"),
            "-p",
            "wait_for_subscribers:=2",
        )
        assert listener.wait_count("/aerostat/pose", 1, timeout=40.0), aerostat.text()
        yield SimpleNamespace(graph=graph, listener=listener, recorder=recorder, gust=gust, aerostat=aerostat,
                              bag=bag)


def test_every_topic_with_its_type_and_rate(suite):
    listener = suite.listener
    start = {info.topic: listener.count(info.topic) for info in LIVE_TOPICS}
    assert listener.wait_count("/aerostat/pose", start["/aerostat/pose"] + 50, timeout=15.0)
    assert listener.wait_count("/diagnostics", start["/diagnostics"] + 4, timeout=10.0)
    graph_types = dict(listener.node.get_topic_names_and_types())
    for info in LIVE_TOPICS:
        assert graph_types.get(info.topic) == [info.type], info.topic
    expected = {"/wind": 10.0, "/aerostat/pose": 10.0, "/aerostat/twist": 10.0, "/aerostat/odom": 10.0,
                "/tether/load": 10.0, "/winch/load": 10.0, "/tether/tension": 10.0, "/tether/shape": 5.0,
                "/diagnostics": 1.0}
    report = {}
    with listener.lock:
        for topic, rate in expected.items():
            window = listener.messages[topic][start[topic]:]
            assert len(window) >= 3, topic
            measured = (len(window) - 1) / (window[-1].mono - window[0].mono)
            report[topic] = round(measured, 2)
            tolerance = 0.5 if topic == "/diagnostics" else 0.1
            assert measured == pytest.approx(rate, rel=tolerance), (topic, measured)
        latency = [r.wall - stamp_s(r.msg) for r in listener.messages["/tether/load"][start["/tether/load"]:]]
        wind_latency = [r.wall - stamp_s(r.msg) for r in listener.messages["/wind"][start["/wind"]:]]
    print(f"\nrates (Hz): {report}")
    print(f"latency /tether/load (stamp to receipt): median {1e3 * statistics.median(latency):.2f} ms, "
          f"max {1e3 * max(latency):.2f} ms; /wind median {1e3 * statistics.median(wind_latency):.2f} ms")
    assert statistics.median(latency) < 0.05
    assert listener.node.count_publishers("/clock") == 0  # real-time mode publishes no clock


def test_pose_carries_the_model_pitch_in_ros_conventions(suite):
    trim = solve_trim(load_params())
    with suite.listener.lock:
        first = suite.listener.messages["/aerostat/pose"][0].msg
        poses = [r.msg for r in suite.listener.messages["/aerostat/pose"]]
        odoms = [r.msg for r in suite.listener.messages["/aerostat/odom"]]
        twists = [r.msg for r in suite.listener.messages["/aerostat/twist"]]
    q = first.pose.orientation
    assert (q.x, q.y, q.z, q.w) == pytest.approx(pitch_to_quaternion(trim.pitch), abs=1e-12)
    assert trim.pitch > 0.0 and q.x > 0.0  # nose up at trim: a negative rotation about base_link y
    assert (first.pose.position.x, first.pose.position.z) == pytest.approx(tuple(trim.hull_state[:2]), abs=1e-9)
    for pose in poses:
        q = pose.pose.orientation
        assert pose.header.frame_id == "map" and q.y == 0.0 and q.w == 0.0 and pose.pose.position.y == 0.0
        assert math.isclose(q.x * q.x + q.z * q.z, 1.0, rel_tol=1e-12)
        assert abs(pitch_from_quaternion((q.x, q.y, q.z, q.w))) < 0.5
    by_stamp = {stamp_s(p): p for p in poses}
    for odom in odoms[:20]:
        assert odom.child_frame_id == "base_link"
        assert odom.pose.pose == by_stamp[stamp_s(odom)].pose
        assert odom.twist.twist.angular.y == pytest.approx(-twists[odoms.index(odom)].twist.angular.y)


def test_bad_wind_is_refused_and_publishing_goes_on(suite):
    listener = suite.listener
    publisher = listener.node.create_publisher(Vector3Stamped, "/wind", OUTPUT_QOS)
    try:
        assert wait_until(lambda: publisher.get_subscription_count() >= 2, 10.0)  # aerostat_node, recorder
        before = listener.count("/aerostat/pose")
        for frame, value in (("map", math.nan), ("base_link", 20.0), ("map", 1e4), ("map", math.inf)):
            msg = Vector3Stamped()
            msg.header.frame_id = frame
            now = time.time_ns()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 1_000_000_000)
            msg.vector.x, msg.vector.z = value, 0.0
            publisher.publish(msg)
        assert suite.aerostat.wait_for_log("/wind refused, keeping the last good wind", 10.0), suite.aerostat.text()
        assert listener.wait_count("/aerostat/pose", before + 20, timeout=10.0)

        def refused_reported() -> bool:
            for r in listener.messages["/diagnostics"][-3:]:
                for status in r.msg.status:
                    values = {kv.key: kv.value for kv in status.values}
                    if status.name.endswith("wind input") and int(values.get("refused", "0")) >= 3:
                        return True
            return False

        assert listener.wait_for(refused_reported, timeout=10.0)
        with listener.lock:
            for r in listener.messages["/aerostat/pose"][before:]:
                p = r.msg.pose.position
                assert all(math.isfinite(v) for v in (p.x, p.z, r.msg.pose.orientation.x))
            for r in listener.messages["/tether/tension"][-10:]:
                assert all(math.isfinite(v) for v in r.msg.data)
    finally:
        listener.node.destroy_publisher(publisher)


def _set(listener, node: str, name: str, value):
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    return listener.call(SetParameters, f"/{node}/set_parameters", request).results[0]


def test_parameters_are_described_and_refused_with_a_reason(suite):
    listener = suite.listener
    described = listener.call(DescribeParameters, "/aerostat_node/describe_parameters",
                              DescribeParameters.Request(names=["tether.length", "gust.speed"])).descriptors
    assert "unstretched deployed length" in described[0].description and "[m]" in described[0].description
    assert described[0].floating_point_range[0].to_value == 1.0e5
    assert described[1].additional_constraints == "a number in [-50, 50]"
    refused = _set(listener, "aerostat_node", "tether.length", -5.0)  # outside the declared range (rclpy)
    assert not refused.successful and "tether.length" in refused.reason and "out of range" in refused.reason
    refused = _set(listener, "aerostat_node", "tether.length", 0.0)  # the open end: the core's validation
    assert not refused.successful and "tether.length" in refused.reason and "(0, 100000]" in refused.reason
    refused = _set(listener, "aerostat_node", "atmosphere.model", "martian")
    assert not refused.successful and "'isa'" in refused.reason
    refused = _set(listener, "aerostat_node", "shape_rate", 0.0)
    assert not refused.successful and "shape_rate" in refused.reason
    refused = _set(listener, "gust_node", "model", "hurricane")
    assert not refused.successful and "steady" in refused.reason
    assert _set(listener, "gust_node", "gust.speed", 3.0).successful


def test_breaking_load_raises_an_error_on_diagnostics(suite):
    listener = suite.listener
    start = listener.count("/diagnostics")
    assert _set(listener, "aerostat_node", "tether.breaking_load", 1000.0).successful

    def error_seen() -> bool:
        for r in listener.messages["/diagnostics"][start:]:
            status = r.msg.status[0]
            if status.name.endswith("tether load") and status.level == b"\x02" and "exceeds" in status.message:
                return True
        return False

    try:
        assert listener.wait_for(error_seen, timeout=10.0)
        assert suite.aerostat.wait_for_log("exceeds the breaking load", 5.0)
    finally:
        assert _set(listener, "aerostat_node", "tether.breaking_load", 60000.0).successful


def test_services_trigger_gust_and_reset(suite):
    listener = suite.listener
    answer = listener.call(Trigger, "/gust_node/trigger_gust", Trigger.Request())
    assert answer.success and "front at the anchor" in answer.message
    trim = solve_trim(load_params())
    start = listener.count("/aerostat/pose")
    answer = listener.call(Trigger, "/aerostat_node/reset", Trigger.Request())
    assert answer.success and "back to trim" in answer.message

    def trim_pose_again() -> bool:
        for r in listener.messages["/aerostat/pose"][start:]:
            p = r.msg.pose.position
            if abs(p.x - trim.hull_state[0]) < 1e-9 and abs(p.z - trim.hull_state[1]) < 1e-9:
                return True
        return False

    assert listener.wait_for(trim_pose_again, timeout=10.0)
    assert listener.wait_count("/aerostat/pose", listener.count("/aerostat/pose") + 5, timeout=5.0)


def test_recorder_finalizes_on_sigterm_and_rosbags_reads_everything(suite):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    assert suite.recorder.stop(signal.SIGTERM) == 0, suite.recorder.text()
    assert "wrote" in suite.recorder.text()
    summary = bag_summary(suite.bag)
    assert summary.complete and not summary.truncated
    for info in LIVE_TOPICS:
        assert summary.topics.get(info.topic) == info.type, info.topic
        assert summary.counts[info.topic] > 0
        meta = summary.channel_metadata[info.topic]
        assert meta["topic_type_hash"] == definition(info.type).type_hash
        assert "reliability: reliable" in meta["offered_qos_profiles"]
    count = 0
    with AnyReader([Path(suite.bag)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert {c.topic for c in reader.connections} == set(summary.topics)
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
    assert count == summary.message_count
    # real time: the log time is the receive time (recorder_node's rule), so on one host every pose was
    # stamped (its step's wall-clock time), then published (DDS source time), then heard, in that order
    poses = [(m.log_time_ns, m.publish_time_ns, decode(m.type, m.data).header.stamp)
             for m in read_bag(suite.bag, ["/aerostat/pose"])]
    assert len(poses) > 50
    for log_ns, publish_ns, stamp in poses:
        assert stamp.sec * 1_000_000_000 + stamp.nanosec < publish_ns < log_ns
    print(f"\nlive bag: {summary.message_count} messages, {summary.bytes} bytes, {summary.duration_s:.1f} s "
          f"({summary.bytes * 60 / summary.duration_s / 1e6:.2f} MB per minute in real time)")
