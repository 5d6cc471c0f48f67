"""The live path and the offline path publish the same messages (needs rclpy; no DDS traffic)."""

from __future__ import annotations

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from rclpy.serialization import deserialize_message, serialize_message

from tether_sim.bag import (
    DEFAULT_QOS,
    BagWriter,
)
from tether_sim.messages import (
    DiagnosticStatus,
    clock_message,
    diagnostics_message,
    load_status,
    telemetry_messages,
    wind_message,
)
from tether_sim.params import load_params
from tether_sim.system import CoupledSystem
from tether_sim_ros.conversions import message_class, to_message
from tether_sim_ros.qos import OUTPUT_QOS, to_bag_qos


def test_filled_rclpy_messages_equal_the_offline_serialization(tmp_path):
    system = CoupledSystem.at_trim(load_params(), kind="gust")
    system.step()
    tel = system.telemetry()
    messages = dict(telemetry_messages(tel, 1_234_567_890))
    messages["wind"] = wind_message(5, 20.0, -1.5)
    messages["clock"] = clock_message(5)
    messages["diagnostics"] = diagnostics_message(
        5, [load_status(tel, 100.0), DiagnosticStatus(1, "x", "warn", values={"a": "1"})]
    )
    writer = BagWriter(tmp_path / "x.mcap")
    for name, message in messages.items():
        live = to_message(message)
        offline = deserialize_message(writer.serialize(message), message_class(message[0]))
        assert live == offline, name
    writer.close()
    assert messages["diagnostics"][1]["status"][0]["level"] == 2


def test_offline_bags_offer_the_live_qos():
    offered = to_bag_qos(OUTPUT_QOS)
    assert offered["depth"] == OUTPUT_QOS.depth
    assert {**offered, "depth": 0} == DEFAULT_QOS  # discovery reports depth 0: offline bags write that


def test_packed_telemetry_deserializes_to_the_filled_messages():
    """What aerostat_node publishes as bytes (tether_sim_ros.cdr) is rclpy's message of telemetry_messages."""
    from tether_sim_ros.cdr import TELEMETRY_TOPICS, TelemetryEncoder, decode_vector3_stamped

    system = CoupledSystem.at_trim(load_params(), kind="gust")
    system.step()
    tel = system.telemetry()
    packed = TelemetryEncoder().encode(tel, 1_797_320_888_291_394_305, TELEMETRY_TOPICS)
    for name, message in telemetry_messages(tel, 1_797_320_888_291_394_305).items():
        assert deserialize_message(packed[name], message_class(message[0])) == to_message(message), name
    wind = to_message(wind_message(5_000_000_123, 20.0, -1.5))
    assert decode_vector3_stamped(serialize_message(wind)) == (5_000_000_123, "map", 20.0, 0.0, -1.5)


def test_packed_winch_state_deserializes_to_the_joint_state():
    """/winch/state as aerostat_node packs it (tether_sim_ros.cdr) is the JointState rclpy would send;
    a Float64 command's bytes decode to its value."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from tether_sim_ros.cdr import decode_float64, encode_joint_state

    time_ns = 1_797_320_888_291_394_305
    msg = deserialize_message(encode_joint_state(time_ns, 979.875, -1.25, 6891.2036904904835), JointState)
    expected = JointState(name=["winch"], position=[979.875], velocity=[-1.25], effort=[6891.2036904904835])
    expected.header.stamp.sec, expected.header.stamp.nanosec = divmod(time_ns, 1_000_000_000)
    assert msg == expected and msg.header.frame_id == ""
    assert decode_float64(serialize_message(Float64(data=-0.75))) == -0.75
    with pytest.raises(ValueError, match="5 bytes"):
        decode_float64(b"\x00\x01\x00\x00\x00")  # CDR header, but too short for a float64
    assert decode_float64(b"\x00\x03\x00\x00" + bytes(8)) is None  # not plain CDR: rclpy decodes it
