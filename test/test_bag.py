"""Bags without ROS: shipped definitions, message fields, offline writing, truncation and repair."""

from __future__ import annotations

import hashlib
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ros_missing
from mcap.reader import make_reader

from tether_sim import interfaces
from tether_sim.bag import (
    BagError,
    BagWriter,
    SimTimeLogTimes,
    bag_summary,
    decode,
    header_stamp_ns,
    read_bag,
    repair_bag,
    serialize,
    write_offline_bag,
)
from tether_sim.frames import pitch_from_quaternion
from tether_sim.messages import (
    TOPICS,
    BadWindError,
    DiagnosticStatus,
    NonFiniteError,
    check_wind,
    clock_message,
    diagnostics_message,
    telemetry_messages,
    wind_message,
)
from tether_sim.params import load_params
from tether_sim.system import CoupledSystem
from tether_sim.telemetry import Telemetry

ROOT = Path(__file__).resolve().parent.parent
WHEEL_SHARE = Path(sys.prefix) / "share" / "geometry_msgs" / "msg"


@pytest.fixture(scope="module")
def run():
    """A short reference-gust run (gust onset at the hull at 1 s): telemetry of every step."""
    params = load_params(overrides={"gust.start": 1.0})
    system = CoupledSystem.at_trim(params, kind="gust")
    telemetry = [system.telemetry()]
    for _ in range(40):
        system.step()
        telemetry.append(system.telemetry())
    return params, telemetry


@pytest.fixture(scope="module")
def offline_bag(run, tmp_path_factory):
    params, telemetry = run
    path = tmp_path_factory.mktemp("bags") / "offline.mcap"
    summary = write_offline_bag(path, telemetry, breaking_load=params.tether.breaking_load, dt=params.sim.dt)
    return path, summary


def test_shipped_definitions_match_the_wheels():
    """tether_sim/data/ros_interfaces.json is what tools/gen_ros_interfaces.py makes from the installed wheels."""
    if not WHEEL_SHARE.is_dir():
        ros_missing(f"no ROS message packages in {WHEEL_SHARE.parent} (requirements-ros.txt)")
    shipped = json.loads((ROOT / "tether_sim" / "data" / "ros_interfaces.json").read_text())["types"]
    assert set(shipped) == set(interfaces.SUITE_TYPES)
    for name in interfaces.SUITE_TYPES:
        built = interfaces.build_definition(name)
        assert shipped[name]["definition"] == built.text, name
        assert shipped[name]["type_hash"] == built.type_hash, name
        assert built.type_hash.startswith("RIHS01_") and len(built.type_hash) == 7 + 64


def test_definitions_are_rosbag2_style():
    text = interfaces.definition("nav_msgs/msg/Odometry").text
    blocks = text.split("=" * 80 + "\n")
    names = [b.splitlines()[0] for b in blocks[1:]]
    assert names == sorted(names, key=names.index)  # each dependency once
    assert len(set(names)) == len(names)
    for needed in ("MSG: std_msgs/Header", "MSG: geometry_msgs/PoseWithCovariance", "MSG: builtin_interfaces/Time"):
        assert needed in names


def test_every_topic_of_the_table_has_a_shipped_type():
    for info in TOPICS:
        assert info.type in interfaces.SUITE_TYPES


def test_messages_never_carry_nan(run):
    _, telemetry = run
    tel = telemetry[-1]
    bad = type(tel)(**{**tel.__dict__, "pitch_rad": float("nan")})
    with pytest.raises(NonFiniteError):
        telemetry_messages(bad, 0)
    positions = tel.node_positions_m.copy()
    positions[3, 1] = math.inf
    with pytest.raises(NonFiniteError):
        telemetry_messages(type(tel)(**{**tel.__dict__, "node_positions_m": positions}), 0)
    with pytest.raises(NonFiniteError):
        wind_message(0, float("nan"), 0.0)


def test_wind_check():
    assert check_wind("map", 20.0, 0.3, -1.0, 100.0) == (20.0, -1.0)
    for frame, values, reason in [
        ("base_link", (20.0, 0.0, 0.0), "frame_id"),
        ("", (20.0, 0.0, 0.0), "frame_id"),
        ("map", (float("nan"), 0.0, 0.0), "non-finite"),
        ("map", (20.0, math.inf, 0.0), "non-finite"),
        ("map", (150.0, 0.0, 0.0), "max_wind_speed"),
    ]:
        with pytest.raises(BadWindError, match=reason):
            check_wind(frame, *values, 100.0)


def test_offline_bag_topics_frames_and_metadata(run, offline_bag):
    params, telemetry = run
    path, summary = offline_bag
    assert summary.complete and not summary.truncated
    expected = {info.topic: info.type for info in TOPICS}
    assert summary.topics == expected
    steps = len(telemetry)
    assert summary.counts["/aerostat/pose"] == steps and summary.counts["/clock"] == steps
    assert summary.counts["/tether/shape"] == len(range(0, steps, 2))  # 5 Hz at dt 0.1
    for topic, meta in summary.channel_metadata.items():
        assert meta["topic_type_hash"] == interfaces.definition(expected[topic]).type_hash
        profiles = yaml.safe_load(meta["offered_qos_profiles"])
        assert profiles[0]["reliability"] == "reliable" and profiles[0]["durability"] == "volatile"
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        stats = reader.get_summary().statistics
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert header.profile == "ros2"
    assert stats.message_count == summary.message_count
    rosbag2 = yaml.safe_load(metadata["rosbag2"]["serialized_metadata"])
    assert rosbag2["version"] == 9 and rosbag2["ros_distro"] == "jazzy"
    assert rosbag2["message_count"] == summary.message_count
    # content: frames, stamps, the quaternion of the model's pitch, tensions anchor to hull
    poses = [decode(m.type, m.data) for m in read_bag(path, ["/aerostat/pose"])]
    for msg, tel in zip(poses, telemetry, strict=True):
        assert msg.header.frame_id == "map"
        assert msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 == pytest.approx(tel.time_s, abs=1e-9)
        q = msg.pose.orientation
        assert pitch_from_quaternion((q.x, q.y, q.z, q.w)) == pytest.approx(tel.pitch_rad, abs=1e-12)
        assert (msg.pose.position.x, msg.pose.position.y, msg.pose.position.z) == pytest.approx(
            (tel.hull_position_m[0], 0.0, tel.hull_position_m[1])
        )
    last = decode("std_msgs/msg/Float64MultiArray", list(read_bag(path, ["/tether/tension"]))[-1].data)
    np.testing.assert_array_equal(last.data, telemetry[-1].node_tensions_N)
    odom = decode("nav_msgs/msg/Odometry", next(iter(read_bag(path, ["/aerostat/odom"]))).data)
    assert odom.child_frame_id == "base_link"
    load = decode("geometry_msgs/msg/WrenchStamped", next(iter(read_bag(path, ["/tether/load"]))).data)
    assert load.wrench.force.x < 0 and load.wrench.force.z < 0  # the tether pulls the hull down, upwind
    del params


def test_cdr_bytes_are_unchanged():
    """The CDR of every suite type, byte for byte, as the earlier serializer (mcap-ros2-support's) wrote it."""
    tel = Telemetry(
        time_s=12.5, hull_position_m=(480.25, 790.5), pitch_rad=0.0625, hull_velocity_mps=(1.5, -0.25),
        pitch_rate_radps=-0.01, body_velocity_mps=(-1.25, 0.75), alpha_deg=3.5, confluence_point_m=(478.0, 784.0),
        tether_force_on_hull_N=(-2100.0, -4600.0), tether_force_on_anchor_N=(1200.0, 3900.0),
        tension_top_N=5056.75, tension_ground_N=4080.5,
        node_positions_m=np.array([[0.0, 0.0], [240.0, 400.0], [478.0, 784.0]]),
        node_tensions_N=np.array([4080.5, 4500.25, 5056.75]), wind_at_hull_mps=(20.0, 1.25),
        wind_at_anchor_mps=(20.0, -0.5),
    )  # fmt: skip
    t_ns = 12_500_000_000
    messages = [
        wind_message(t_ns, 20.0, -0.5),
        clock_message(t_ns),
        diagnostics_message(t_ns, [DiagnosticStatus(1, "a: b", "warn", values={"k": "v", "x": "1.5"})]),
        *telemetry_messages(tel, t_ns).values(),
    ]
    assert {m[0] for m in messages} == {info.type for info in TOPICS}
    digest = hashlib.sha256()
    for message in messages:
        data = serialize(message)
        if message[0] == "sensor_msgs/msg/JointState":
            # newer than that serializer (the winch's state): the node's own packing instead, byte for byte
            from tether_sim_ros.cdr import encode_joint_state

            assert data == encode_joint_state(t_ns, tel.tether_length_m, tel.reel_speed_mps, tel.tension_ground_N)
            continue
        digest.update(message[0].encode() + len(data).to_bytes(4, "little") + data)
    assert digest.hexdigest() == "b1bd7348a438db865968e41a443858a29819b0b2914a2eb9abcee6eb699e8dc6"
    with pytest.raises(BagError, match="no field"):
        serialize(("rosgraph_msgs/msg/Clock", {"clock": {"sec": 1}, "tick": 2}))
    with pytest.raises(BagError, match="expected 36"):
        serialize(("geometry_msgs/msg/PoseWithCovariance", {"covariance": [0.0] * 35}))


def test_offline_bag_reads_with_rosbags(offline_bag):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path, summary = offline_bag
    count = 0
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == summary.topics
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
    assert count == summary.message_count


def test_truncated_file_streams_and_repairs(tmp_path):
    path = tmp_path / "live.mcap"
    writer = BagWriter(path)
    for k in range(300):
        writer.write("/wind", wind_message(k * 100_000_000, 20.0, 0.01 * k), k * 100_000_000)
        if k % 10 == 9:
            writer.flush()
    writer._stream.flush()  # what the OS holds when the process dies: everything up to the last flush
    cut = tmp_path / "killed.mcap"
    shutil.copy(path, cut)
    with open(cut, "ab") as stream:
        stream.write(b"\x06" + b"\xff" * 40)  # the start of a chunk the process never finished
    summary = bag_summary(cut)
    assert summary.truncated and not summary.complete
    assert summary.counts["/wind"] == 300
    result = subprocess.run(
        [sys.executable, "-m", "tether_sim.cli", "bag-repair", str(cut), "--json"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["messages"] == 300 and not report["was_complete"]
    repaired = bag_summary(cut)
    assert repaired.complete and repaired.counts == {"/wind": 300}
    assert [decode(m.type, m.data).vector.z for m in read_bag(cut)][-1] == pytest.approx(2.99)
    again = repair_bag(cut, tmp_path / "copy.mcap")
    assert again.was_complete and again.messages == 300


def test_the_docs_topic_table_is_the_code_s():
    """The README's topic table is exactly tether_sim.messages.TOPICS (name, type, frame, rate, meaning, sign).

    tools/update_readme_params.py writes it."""
    text = (ROOT / "README.md").read_text()
    start = text.index("<!-- topics-table:start -->\n") + len("<!-- topics-table:start -->\n")
    table = text[start : text.index("<!-- topics-table:end -->")].strip().splitlines()
    rows = [
        f"| `{t.topic}` | `{t.type}` | {t.frame} | {t.rate} | {t.publisher} | {t.meaning} | {t.convention} |"
        for t in TOPICS
    ]
    assert table[2:] == rows


def test_the_core_imports_no_ros():
    """Every module of tether_sim (bags and messages included) imports without rclpy or a message package."""
    code = (
        "import importlib, pkgutil, sys, tether_sim\n"
        "for m in pkgutil.iter_modules(tether_sim.__path__):\n"
        "    importlib.import_module('tether_sim.' + m.name)\n"
        "bad = sorted(n for n in sys.modules if n.split('.')[0] in ('rclpy', 'std_msgs', 'geometry_msgs', 'nav_msgs',"
        " 'rosgraph_msgs', 'diagnostic_msgs', 'std_srvs', 'builtin_interfaces', 'rcl_interfaces'))\n"
        "print(bad)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "[]", result.stdout


def test_packed_cdr_equals_the_offline_serializer(run):
    """The aerostat node's packed telemetry bytes (tether_sim_ros.cdr) are the offline bags' bytes exactly."""
    from tether_sim_ros.cdr import TELEMETRY_TOPICS, TelemetryEncoder, decode_vector3_stamped

    encoder = TelemetryEncoder()
    for tel in run[1][::10]:
        for time_ns in (0, 1_234_567_890, 1_797_320_888_291_394_305):
            packed = encoder.encode(tel, time_ns, TELEMETRY_TOPICS)
            for name, message in telemetry_messages(tel, time_ns).items():
                assert packed[name] == serialize(message), name
    data = serialize(wind_message(1_500_000_000, 20.5, -1.25))
    assert decode_vector3_stamped(data) == (1_500_000_000, "map", 20.5, 0.0, -1.25)
    long_frame = serialize(("geometry_msgs/msg/Vector3Stamped",
                            {"header": {"stamp": {"sec": 3, "nanosec": 7}, "frame_id": "odom_x"},
                             "vector": {"x": 1.0, "y": 2.0, "z": 3.0}}))
    assert decode_vector3_stamped(long_frame) == (3_000_000_007, "odom_x", 1.0, 2.0, 3.0)
    with pytest.raises(ValueError):
        decode_vector3_stamped(data[:-8])
    assert decode_vector3_stamped(b"\x00\x07\x00\x00" + data[4:]) is None  # not plain CDR: rclpy decodes it


def test_an_offline_bag_that_fails_midway_leaves_no_file(run, tmp_path):
    """A failure while writing (a time before 0: a BagError naming it; the run itself raising: its own
    error) leaves neither the bag nor its partial file: never an unreadable file."""
    params, telemetry = run
    path = tmp_path / "failed.mcap"

    class RunStoppedError(Exception):
        pass

    def breaks_after_ten():
        yield from telemetry[:10]
        raise RunStoppedError("the run stopped")

    with pytest.raises(RunStoppedError):
        write_offline_bag(path, breaks_after_ten(), dt=params.sim.dt)
    assert list(tmp_path.iterdir()) == []
    lead_in = [Telemetry(**{**vars(telemetry[0]), "time_s": -params.sim.dt}), *telemetry[:5]]
    with pytest.raises(BagError, match=r"t = -0.1 s is before the bag's time 0"):
        write_offline_bag(path, lead_in, dt=params.sim.dt)
    assert list(tmp_path.iterdir()) == []


def test_header_stamp_is_the_stamp_rosbags_decodes(run):
    """header_stamp_ns reads the bytes of every suite type as rosbags' deserializer does (both byte
    orders), and None for the headerless /tether/tension."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    _, telemetry = run
    t_ns = 1_234_567_890_123  # sec 1234, a nanosecond part that needs all its bits
    messages = {f"/{name}": message for name, message in telemetry_messages(telemetry[5], t_ns).items()}
    messages["/clock"] = clock_message(t_ns)
    messages["/wind"] = wind_message(t_ns, 20.0, 1.5)
    messages["/diagnostics"] = diagnostics_message(t_ns, [DiagnosticStatus(0, "x", "ok")])
    assert set(messages) == {info.topic for info in TOPICS}
    for topic, message in messages.items():
        little = serialize(message)
        decoded = store.deserialize_cdr(little, message[0])
        stamp = decoded.header.stamp if hasattr(decoded, "header") else getattr(decoded, "clock", None)
        big = store.serialize_cdr(decoded, message[0], little_endian=False)
        for data in (little, bytes(big)):
            if stamp is None:
                assert topic == "/tether/tension" and header_stamp_ns(message[0], data) is None
            else:
                assert header_stamp_ns(message[0], data) == stamp.sec * 10**9 + stamp.nanosec == t_ns, topic


def test_sim_time_log_times_give_each_message_its_step_s_stamp(run):
    """The recorder's rule (SimTimeLogTimes) on the order aerostat_node publishes in fast mode (/clock
    t_k, then every output of step k, then /clock t_k+1; source timestamps rising), heard in an
    order that keeps each topic's sequence but shuffles the topics against each other: every
    stamped message at its stamp, every /tether/tension at the stamp of its step, none lost."""
    import random

    _, telemetry = run
    dt_ns = 100_000_000
    published: dict[str, list[tuple[int, int, str, bytes]]] = {}  # topic -> (source, step stamp, type, data)
    source = 1_000
    for k, tel in enumerate(telemetry):
        t_ns = k * dt_ns
        outputs = {"/clock": clock_message(t_ns),
                   **{f"/{name}": m for name, m in telemetry_messages(tel, t_ns).items()}}
        for topic, (type_name, fields) in outputs.items():
            source += 7
            published.setdefault(topic, []).append((source, t_ns, type_name, serialize((type_name, fields))))
    published["/winch/command"] = [(500, 0, "std_msgs/msg/Float64", serialize(("std_msgs/msg/Float64",
                                                                                {"data": 0.3})))]
    for seed in range(5):
        order = random.Random(seed)
        queues = {topic: list(items) for topic, items in published.items()}
        log_times = SimTimeLogTimes()
        written = []
        while queues:
            topic = order.choice(sorted(queues))
            source_ns, _, type_name, data = queues[topic].pop(0)
            if not queues[topic]:
                del queues[topic]
            written += log_times.add(topic, type_name, data, source_ns)
        written += log_times.drain()
        assert log_times.waiting == 0 and log_times.late == 0
        assert len(written) == sum(len(items) for items in published.values())
        by_source = {source_ns: stamp for items in published.values() for source_ns, stamp, _, _ in items}
        for w in written:
            assert w.log_time_ns == by_source[w.publish_time_ns], (seed, w.topic)


def test_sim_time_log_times_do_not_hold_messages_without_a_clock():
    """No /clock at all (a recorder in simulation time with nothing publishing it): a headerless
    message is held only until a message published history_s later is heard, then written at ROS
    time 0 and counted as late; nothing is kept without bound."""
    tension = serialize(("std_msgs/msg/Float64MultiArray", {"data": [1.0, 2.0]}))
    pose = serialize(telemetry_messages(_still_telemetry(), 5_000_000_000, ["aerostat/pose"])["aerostat/pose"])
    log_times = SimTimeLogTimes(history_s=60.0)
    assert log_times.add("/tether/tension", "std_msgs/msg/Float64MultiArray", tension, 1_000) == []
    assert [m.log_time_ns for m in log_times.add("/aerostat/pose", "geometry_msgs/msg/PoseStamped", pose,
                                                 59 * 10**9)] == [5_000_000_000]
    assert log_times.waiting == 1 and log_times.late == 0
    released = log_times.add("/aerostat/pose", "geometry_msgs/msg/PoseStamped", pose, 61 * 10**9)
    assert [(m.topic, m.log_time_ns) for m in released] == [("/tether/tension", 0), ("/aerostat/pose", 5_000_000_000)]
    assert log_times.waiting == 0 and log_times.late == 1


def _still_telemetry() -> Telemetry:
    params = load_params()
    return CoupledSystem.at_trim(params, kind="gust").telemetry()


def test_read_bag_in_log_time_order_across_chunks(tmp_path):
    """A recorder in simulation time writes in arrival order (/wind ahead of the rest): read with
    log_time_order, a complete file comes out sorted by log time (mcap's index, across chunks);
    the same bytes cut short have no index and come out in file order."""
    path = tmp_path / "arrival.mcap"
    writer = BagWriter(path, chunk_size=1024)
    written = []
    for k in range(200):
        clock_ns, wind_ns = k * 100_000_000, (k + 10) * 100_000_000  # /wind published 1 s ahead of /clock
        writer.write("/wind", wind_message(wind_ns, 20.0, 0.0), wind_ns)
        writer.write("/clock", clock_message(clock_ns), clock_ns)
        written += [wind_ns, clock_ns]
        if k % 20 == 19:
            writer.flush()
    writer._stream.flush()
    cut = tmp_path / "cut.mcap"
    shutil.copy(path, cut)
    writer.close()
    assert [m.log_time_ns for m in read_bag(path)] == written  # file order
    ordered = [m.log_time_ns for m in read_bag(path, log_time_order=True)]
    assert ordered == sorted(written) and ordered != written
    assert [m.log_time_ns for m in read_bag(path, ["/wind"], log_time_order=True)] == written[0::2]
    assert [m.log_time_ns for m in read_bag(cut, log_time_order=True)] == written
