"""The simulator's telemetry topics as CDR bytes, packed directly: the node's 50 Hz publishing path.

:func:`tether_sim.messages.telemetry_messages` defines what each topic carries (plain fields);
rclpy would turn those into message objects and serialize them, which costs tens of microseconds
of Python per message (field setters, nested objects, the C conversion of every attribute) and, for
``/tether/shape`` with its 51 poses, about half a millisecond. :class:`TelemetryEncoder` packs the
same fields with one precompiled :class:`struct.Struct` per message layout into the exact bytes
rclpy's serializer produces (little-endian CDR with its 4-byte encapsulation header; checked against
``rclpy.serialization.serialize_message`` and the offline bag serializer in the tests), and
:meth:`rclpy.publisher.Publisher.publish` sends such ``bytes`` as a serialized message. Types,
frames and values are those of :mod:`tether_sim.messages`, unchanged.

Only fixed layouts are packed here (strings of the suite's constant frame names, sequences whose
length is the node count); anything else goes through rclpy's own serializer. No ROS import.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from functools import lru_cache

from tether_sim.frames import ros_pose_twist
from tether_sim.messages import BASE_FRAME, MAP_FRAME
from tether_sim.telemetry import Telemetry
from tether_sim.winch import WINCH_JOINT

__all__ = ["TELEMETRY_TOPICS", "TelemetryEncoder", "decode_float64", "decode_vector3_stamped", "encode_joint_state"]

TELEMETRY_TOPICS = (
    "aerostat/pose",
    "aerostat/twist",
    "aerostat/odom",
    "tether/load",
    "winch/load",
    "winch/state",
    "tether/shape",
    "tether/tension",
)
"""The topics :meth:`TelemetryEncoder.encode` packs (relative names, as :func:`telemetry_messages`)."""

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR, little endian, no options (what rmw_fastrtps writes)
_NS = 1_000_000_000


def _string(text: str) -> tuple[bytes, int]:
    """A CDR string: its bytes with the terminating NUL, and the uint32 length that precedes them."""
    data = text.encode() + b"\x00"
    return data, len(data)


_MAP, _MAP_LEN = _string(MAP_FRAME)
_BASE, _BASE_LEN = _string(BASE_FRAME)
_NODE, _NODE_LEN = _string("node")


def _pad(offset: int, alignment: int) -> str:
    """Padding bytes (``struct`` 'x') that align ``offset`` (from the start of the CDR body) to ``alignment``."""
    return "x" * (-offset % alignment)


def _header_format(offset: int, frame_len: int) -> tuple[str, int]:
    """std_msgs/Header (stamp sec, nanosec, frame_id) at ``offset``: its struct format and the offset after it."""
    fmt = _pad(offset, 4)
    offset += len(fmt)
    return f"{fmt}iII{frame_len}s", offset + 12 + frame_len


def _doubles(offset: int, count: int) -> tuple[str, int]:
    fmt = _pad(offset, 8)
    offset += len(fmt)
    return f"{fmt}{count}d", offset + 8 * count


def _layout(*parts: tuple[str, int]) -> struct.Struct:
    return struct.Struct("<4s" + "".join(fmt for fmt, _ in parts))


def _stamped(body_doubles: int) -> struct.Struct:
    """A ``map``-framed header followed by ``body_doubles`` float64 (PoseStamped, TwistStamped, WrenchStamped)."""
    header, offset = _header_format(0, _MAP_LEN)
    return _layout((header, offset), _doubles(offset, body_doubles))


def _odometry() -> struct.Struct:
    header, offset = _header_format(0, _MAP_LEN)
    child = f"{_pad(offset, 4)}I{_BASE_LEN}s"
    offset += len(_pad(offset, 4)) + 4 + _BASE_LEN
    pose, offset = _doubles(offset, 7 + 36)  # pose (position, orientation), covariance
    twist, offset = _doubles(offset, 6 + 36)  # twist (linear, angular), covariance
    return struct.Struct("<4s" + header + child + pose + twist)


_POSE = _stamped(7)
_SIX = _stamped(6)  # TwistStamped and WrenchStamped share the layout
_ODOMETRY = _odometry()
_ZERO_COVARIANCE = (0.0,) * 36


@lru_cache(maxsize=8)
def _path(count: int) -> struct.Struct:
    """nav_msgs/Path of ``count`` PoseStamped (all in ``map``): the padding differs for the first pose."""
    header, offset = _header_format(0, _MAP_LEN)
    parts = [header, f"{_pad(offset, 4)}I"]
    offset += len(_pad(offset, 4)) + 4
    for _ in range(count):
        pose_header, offset = _header_format(offset, _MAP_LEN)
        doubles, offset = _doubles(offset, 7)
        parts += [pose_header, doubles]
    return struct.Struct("<4s" + "".join(parts))


@lru_cache(maxsize=8)
def _tension(count: int) -> struct.Struct:
    """std_msgs/Float64MultiArray: one dimension labelled 'node' of ``count`` values."""
    offset = 4  # the dim sequence's length
    label = f"I{_NODE_LEN}s"
    offset += 4 + _NODE_LEN
    sizes = f"{_pad(offset, 4)}III"  # size, stride, then the layout's data_offset
    offset += len(_pad(offset, 4)) + 12
    length = f"{_pad(offset, 4)}I"
    offset += len(_pad(offset, 4)) + 4
    data, _ = _doubles(offset, count)
    return struct.Struct("<4sI" + label + sizes + length + data)


class TelemetryEncoder:
    """CDR bytes of the simulator's telemetry topics, equal to rclpy's serialization of
    ``telemetry_messages(tel, time_ns)`` (see the module docstring)."""

    def encode(self, tel: Telemetry, time_ns: int, topics: Iterable[str]) -> dict[str, bytes]:
        """The serialized message of each of ``topics`` (names of :data:`TELEMETRY_TOPICS`) for ``tel``
        stamped ``time_ns``. ``tel`` must already be checked finite (``check_telemetry``)."""
        sec, nanosec = divmod(int(time_ns), _NS)
        header = (_ENCAPSULATION, sec, nanosec, _MAP_LEN, _MAP)
        rt = ros_pose_twist(tel.hull_position_m, tel.pitch_rad, tel.hull_velocity_mps, tel.body_velocity_mps,
                            tel.pitch_rate_radps)
        out: dict[str, bytes] = {}
        for topic in topics:
            if topic == "aerostat/pose":
                out[topic] = _POSE.pack(*header, *rt.position, *rt.orientation)
            elif topic == "aerostat/twist":
                out[topic] = _SIX.pack(*header, *rt.linear_map, *rt.angular_map)
            elif topic == "aerostat/odom":
                out[topic] = _ODOMETRY.pack(*header, _BASE_LEN, _BASE, *rt.position, *rt.orientation,
                                            *_ZERO_COVARIANCE, *rt.linear_base, *rt.angular_base, *_ZERO_COVARIANCE)
            elif topic == "tether/load":
                fx, fz = tel.tether_force_on_hull_N
                out[topic] = _SIX.pack(*header, float(fx), 0.0, float(fz), 0.0, 0.0, 0.0)
            elif topic == "winch/load":
                fx, fz = tel.tether_force_on_anchor_N
                out[topic] = _SIX.pack(*header, float(fx), 0.0, float(fz), 0.0, 0.0, 0.0)
            elif topic == "winch/state":
                out[topic] = encode_joint_state(time_ns, tel.tether_length_m, tel.reel_speed_mps, tel.tension_ground_N)
            elif topic == "tether/tension":
                values = tel.node_tensions_N.tolist()
                count = len(values)
                out[topic] = _tension(count).pack(_ENCAPSULATION, 1, _NODE_LEN, _NODE, count, count, 0, count,
                                                  *values)
            elif topic == "tether/shape":
                fields: list[object] = [*header, len(tel.node_positions_m)]
                for x, z in tel.node_positions_m.tolist():
                    fields += (sec, nanosec, _MAP_LEN, _MAP, x, 0.0, z, 0.0, 0.0, 0.0, 1.0)
                out[topic] = _path(len(tel.node_positions_m)).pack(*fields)
            else:
                raise ValueError(f"{topic!r} is not one of {', '.join(TELEMETRY_TOPICS)}")
        return out


_HEAD = {1: struct.Struct("<iII"), 0: struct.Struct(">iII")}  # encapsulation id 1: CDR_LE, 0: CDR_BE
_VECTOR = {1: struct.Struct("<3d"), 0: struct.Struct(">3d")}


def decode_vector3_stamped(data: bytes) -> tuple[int, str, float, float, float] | None:
    """geometry_msgs/Vector3Stamped CDR bytes -> (stamp in ns, frame_id, x, y, z); None if ``data`` is
    not plain CDR (another encapsulation: the caller deserializes it with rclpy instead).

    Raises ValueError if the bytes are too short for what they announce.
    """
    if len(data) < 16 or data[0] != 0 or data[1] not in _HEAD or data[2:4] != b"\x00\x00":
        return None
    kind = data[1]
    sec, nanosec, length = _HEAD[kind].unpack_from(data, 4)
    start = 4 + 12
    end = start + length
    offset = end + (-(end - 4) % 8)  # the doubles are aligned to 8 from the start of the body
    if length < 1 or offset + 24 > len(data):
        raise ValueError(f"a Vector3Stamped of {len(data)} bytes cannot hold a frame_id of {length} bytes")
    frame_id = data[start : end - 1].decode("utf-8", errors="replace")
    x, y, z = _VECTOR[kind].unpack_from(data, offset)
    return sec * _NS + nanosec, frame_id, x, y, z


_WINCH, _WINCH_LEN = _string(WINCH_JOINT)


def _joint_state() -> struct.Struct:
    """sensor_msgs/JointState with an empty frame_id, one name ('winch') and one position, velocity and effort."""
    header, offset = _header_format(0, 1)
    parts = [header, f"{_pad(offset, 4)}I"]  # name: sequence<string> of one
    offset += len(_pad(offset, 4)) + 4
    parts.append(f"{_pad(offset, 4)}I{_WINCH_LEN}s")
    offset += len(_pad(offset, 4)) + 4 + _WINCH_LEN
    for _ in range(3):  # position, velocity, effort: sequence<double> of one each
        parts.append(f"{_pad(offset, 4)}I")
        offset += len(_pad(offset, 4)) + 4
        doubles, offset = _doubles(offset, 1)
        parts.append(doubles)
    return struct.Struct("<4s" + "".join(parts))


_JOINT_STATE = _joint_state()


def encode_joint_state(time_ns: int, length_m: float, speed_mps: float, tension_N: float) -> bytes:
    """The winch as sensor_msgs/JointState CDR bytes (equal to rclpy's serialization of the same message).

    ``header.stamp`` = ``time_ns`` (ns), ``header.frame_id`` empty (a joint has no frame), ``name`` =
    ['winch'], ``position`` = [deployed unstretched length, m], ``velocity`` = [reel speed, m/s, + pays
    out], ``effort`` = [tension at the drum, N]. The values must be finite (the node checks them first).
    """
    sec, nanosec = divmod(int(time_ns), _NS)
    return _JOINT_STATE.pack(_ENCAPSULATION, sec, nanosec, 1, b"\x00", 1, _WINCH_LEN, _WINCH,
                             1, float(length_m), 1, float(speed_mps), 1, float(tension_N))


_FLOAT64 = {1: struct.Struct("<d"), 0: struct.Struct(">d")}


def decode_float64(data: bytes) -> float | None:
    """std_msgs/Float64 CDR bytes -> its value; None if ``data`` is not plain CDR (the caller deserializes
    it with rclpy instead). Raises ValueError if the bytes are too short to hold a float64."""
    if len(data) < 4 or data[0] != 0 or data[1] not in _FLOAT64 or data[2:4] != b"\x00\x00":
        return None
    if len(data) < 12:
        raise ValueError(f"a Float64 of {len(data)} bytes: expected 12")
    return float(_FLOAT64[data[1]].unpack_from(data, 4)[0])
