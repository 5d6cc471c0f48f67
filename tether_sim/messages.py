"""The node suite's ROS interface as plain data: topic table, and Telemetry -> message fields.

One module decides what every topic carries, for the live nodes and for offline bags alike: each
function returns a :data:`Message`, a pair ``(type name, fields)`` whose fields are nested dicts and
lists of plain numbers and strings, named as in the ``.msg`` definitions. The live nodes copy them
into rclpy messages (``tether_sim_ros.conversions.fill``); :mod:`tether_sim.bag` serializes them to
CDR from the ``.msg`` definitions. No ROS import here.

Frames: ``map`` is the model's ground frame (x downwind, z up, anchor at the origin, y = 0 for all
motion); ``base_link`` is the hull (REP 103 forward-left-up at the mass centre); the conversion is
:func:`tether_sim.frames.ros_pose_twist`. Wrenches are expressed in ``map``; their point of
application is documented per topic (a wrench about its own point of application has zero torque).
Times: ``stamp_ns`` is nanoseconds of the clock the message is stamped with (simulation time from 0
in fast mode and in offline bags, wall-clock epoch time in real-time mode).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .frames import ros_pose_twist
from .telemetry import Telemetry
from .winch import WINCH_JOINT

__all__ = [
    "BASE_FRAME",
    "ERROR",
    "MAP_FRAME",
    "OK",
    "PUBLISHER_DEPTH",
    "STALE",
    "TOPICS",
    "TOPIC_BY_NAME",
    "WARN",
    "WINCH_JOINT_COMMAND_TOPIC",
    "WINCH_JOINT_STATE_TOPIC",
    "BadWindError",
    "DiagnosticStatus",
    "Message",
    "NonFiniteError",
    "TopicInfo",
    "check_telemetry",
    "check_wind",
    "clock_message",
    "diagnostics_message",
    "load_status",
    "overloaded",
    "peak_tension",
    "stamp",
    "stamp_ns",
    "telemetry_messages",
    "wind_message",
]

WINCH_JOINT_STATE_TOPIC = "/winch/joint_states"
"""The simulator's ros2_control topic-based joint state of the winch (default of ``winch_joint_state_topic``)."""
WINCH_JOINT_COMMAND_TOPIC = "/winch/joint_commands"
"""The winch's ros2_control topic-based command topic (default of ``winch_joint_command_topic``)."""
MAP_FRAME = "map"
BASE_FRAME = "base_link"

PUBLISHER_DEPTH = 100
"""History depth of every publisher of the suite (reliable, volatile, keep last): 100 samples let a
recorder fall behind by a few hundred milliseconds in fast mode without losing a message."""

Message = tuple[str, dict[str, Any]]
"""A message as plain data: (type name like 'geometry_msgs/msg/PoseStamped', fields)."""

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels


@dataclass(frozen=True)
class TopicInfo:
    """One row of the topic table (the README's, and what the tests check)."""

    name: str  # relative ROS name ('aerostat/pose'); in a bag without namespace: '/' + name
    type: str
    frame: str
    rate: str
    publisher: str
    meaning: str
    convention: str

    @property
    def topic(self) -> str:
        """The absolute topic name without a namespace, as in the bags."""
        return "/" + self.name


TOPICS: tuple[TopicInfo, ...] = (
    TopicInfo(
        "wind",
        "geometry_msgs/msg/Vector3Stamped",
        MAP_FRAME,
        "`rate`: 1/sim.dt (10 Hz)",
        "gust_node",
        "wind velocity measured at the anchor (the upstream reference point), m/s",
        "x downwind (the mean wind is +x), z up, y = 0; a gust here reaches the hull x_hull/U later",
    ),
    TopicInfo(
        "aerostat/pose",
        "geometry_msgs/msg/PoseStamped",
        MAP_FRAME,
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "hull mass centre (m) and attitude of base_link",
        "base_link forward-left-up: nose along -x of map at zero pitch (yaw pi); nose-up pitch theta is "
        "the rotation -theta about base_link y; q = (sin(theta/2), 0, cos(theta/2), 0)",
    ),
    TopicInfo(
        "aerostat/twist",
        "geometry_msgs/msg/TwistStamped",
        MAP_FRAME,
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "mass-centre velocity (m/s) and angular velocity (rad/s), expressed in map",
        "angular.y = +pitch rate (nose-up positive: a rotation about +y of map)",
    ),
    TopicInfo(
        "aerostat/odom",
        "nav_msgs/msg/Odometry",
        f"{MAP_FRAME} -> {BASE_FRAME}",
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "pose as aerostat/pose; twist in base_link (child frame); covariances zero (exact)",
        "twist.linear = (u, 0, -w) of the model's forward/down body velocity; angular.y = -pitch rate",
    ),
    TopicInfo(
        "tether/load",
        "geometry_msgs/msg/WrenchStamped",
        MAP_FRAME,
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "force of the tether on the hull (N), applied at the confluence point (where tether/shape ends)",
        "expressed in map; torque zero (about the point of application); points down-upwind (-x, -z) "
        "when taut",
    ),
    TopicInfo(
        "winch/load",
        "geometry_msgs/msg/WrenchStamped",
        MAP_FRAME,
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "force of the tether on the anchor/winch (N), applied at the anchor (map origin)",
        "expressed in map; torque zero; points up-downwind (+x, +z) when taut",
    ),
    TopicInfo(
        "winch/state",
        "sensor_msgs/msg/JointState",
        "-",
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "the winch at the anchor: name ['winch'], position = deployed unstretched tether length (m), velocity = "
        "reel speed (m/s), effort = tension at the drum (N)",
        "velocity + pays out, - hauls in; frame_id empty (a joint has no frame)",
    ),
    TopicInfo(
        "tether/shape",
        "nav_msgs/msg/Path",
        MAP_FRAME,
        "`shape_rate` (5 Hz)",
        "aerostat_node",
        "positions of the tether nodes (m), anchor first, the last one at the confluence point",
        "poses carry the identity orientation (positions only)",
    ),
    TopicInfo(
        "tether/tension",
        "std_msgs/msg/Float64MultiArray",
        "-",
        "`output_rate`: every step (10 Hz)",
        "aerostat_node",
        "tension (N) at every tether node, anchor to hull (layout.dim[0].label 'node')",
        "positive in tension; never below the slack floor tether.tension_floor",
    ),
    TopicInfo(
        "diagnostics",
        "diagnostic_msgs/msg/DiagnosticArray",
        "-",
        "`diagnostics_rate` (1 Hz), and at once on an ERROR",
        "aerostat_node",
        "simulator health: tether load vs tether.breaking_load, solver, timing (overruns), wind input",
        "level OK 0, WARN 1, ERROR 2; values are key/value strings",
    ),
    TopicInfo(
        "clock",
        "rosgraph_msgs/msg/Clock",
        "-",
        "every step (fast mode only)",
        "aerostat_node",
        "simulation time; a step to time t is announced by clock t, then its outputs are stamped t",
        "consumers set use_sim_time true",
    ),
)
TOPIC_BY_NAME: dict[str, TopicInfo] = {info.name: info for info in TOPICS}


class NonFiniteError(ValueError):
    """A number bound for a message is NaN or infinite (the simulator never publishes those)."""


class BadWindError(ValueError):
    """A /wind message is refused; the message says why."""


def stamp_ns(seconds: float, origin_ns: int = 0) -> int:
    """``origin_ns + seconds`` in integer nanoseconds (rounded: steps of 0.05 s land on exact ns)."""
    return int(origin_ns) + round(float(seconds) * 1e9)


def stamp(time_ns: int) -> dict[str, int]:
    """builtin_interfaces/Time fields of ``time_ns`` (>= 0)."""
    sec, nanosec = divmod(int(time_ns), 1_000_000_000)
    return {"sec": sec, "nanosec": nanosec}


def _header(time_ns: int, frame: str) -> dict[str, Any]:
    return {"stamp": stamp(time_ns), "frame_id": frame}


def _xyz(v: Sequence[float]) -> dict[str, float]:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def _quaternion(q: Sequence[float]) -> dict[str, float]:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def _plane(v: Sequence[float]) -> dict[str, float]:
    """Ground (x, z) -> map (x, 0, z)."""
    return {"x": float(v[0]), "y": 0.0, "z": float(v[1])}


def _check_finite(name: str, values: Iterable[float]) -> None:
    for value in values:
        if not math.isfinite(value):
            raise NonFiniteError(f"{name}: {value!r} is not a finite number; nothing is published")


def wind_message(time_ns: int, wind_x: float, wind_z: float) -> Message:
    """/wind: the wind (m/s) at the anchor, in map (x downwind, z up)."""
    _check_finite("wind", (wind_x, wind_z))
    return (
        "geometry_msgs/msg/Vector3Stamped",
        {"header": _header(time_ns, MAP_FRAME), "vector": _plane((wind_x, wind_z))},
    )


def clock_message(time_ns: int) -> Message:
    """/clock: the simulation time."""
    return ("rosgraph_msgs/msg/Clock", {"clock": stamp(time_ns)})


def check_telemetry(tel: Telemetry) -> None:
    """Raise :class:`NonFiniteError` if any number the simulator publishes is NaN or infinite."""
    _check_finite(
        "telemetry",
        (
            *tel.hull_position_m,
            tel.pitch_rad,
            *tel.hull_velocity_mps,
            tel.pitch_rate_radps,
            *tel.body_velocity_mps,
            *tel.tether_force_on_hull_N,
            *tel.tether_force_on_anchor_N,
            tel.tension_ground_N,
            tel.tether_length_m,
            tel.reel_speed_mps,
        ),
    )
    if not (np.all(np.isfinite(tel.node_positions_m)) and np.all(np.isfinite(tel.node_tensions_N))):
        _check_finite("tether node positions", (float(v) for v in tel.node_positions_m.ravel()))
        _check_finite("tether node tensions", (float(v) for v in tel.node_tensions_N))


def telemetry_messages(
    tel: Telemetry, time_ns: int, topics: Iterable[str] | None = None
) -> dict[str, Message]:
    """The simulator's topics for one :class:`~tether_sim.telemetry.Telemetry`, keyed by relative name.

    ``topics`` limits the output to some of 'aerostat/pose', 'aerostat/twist', 'aerostat/odom',
    'tether/load', 'winch/load', 'winch/state', 'tether/shape', 'tether/tension' (default: all). Raises
    :class:`NonFiniteError` if any number is NaN or infinite.
    """
    wanted = set(TOPIC_BY_NAME) if topics is None else set(topics)
    check_telemetry(tel)
    positions = tel.node_positions_m
    tensions = tel.node_tensions_N
    rt = ros_pose_twist(tel.hull_position_m, tel.pitch_rad, tel.hull_velocity_mps, tel.body_velocity_mps,
                        tel.pitch_rate_radps)
    pose = {"position": _xyz(rt.position), "orientation": _quaternion(rt.orientation)}
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    out: dict[str, Message] = {}
    if "aerostat/pose" in wanted:
        out["aerostat/pose"] = ("geometry_msgs/msg/PoseStamped", {"header": _header(time_ns, MAP_FRAME), "pose": pose})
    if "aerostat/twist" in wanted:
        out["aerostat/twist"] = (
            "geometry_msgs/msg/TwistStamped",
            {
                "header": _header(time_ns, MAP_FRAME),
                "twist": {"linear": _xyz(rt.linear_map), "angular": _xyz(rt.angular_map)},
            },
        )
    if "aerostat/odom" in wanted:
        out["aerostat/odom"] = (
            "nav_msgs/msg/Odometry",
            {
                "header": _header(time_ns, MAP_FRAME),
                "child_frame_id": BASE_FRAME,
                "pose": {"pose": pose, "covariance": [0.0] * 36},
                "twist": {
                    "twist": {"linear": _xyz(rt.linear_base), "angular": _xyz(rt.angular_base)},
                    "covariance": [0.0] * 36,
                },
            },
        )
    if "tether/load" in wanted:
        out["tether/load"] = (
            "geometry_msgs/msg/WrenchStamped",
            {
                "header": _header(time_ns, MAP_FRAME),
                "wrench": {"force": _plane(tel.tether_force_on_hull_N), "torque": dict(zero)},
            },
        )
    if "winch/load" in wanted:
        out["winch/load"] = (
            "geometry_msgs/msg/WrenchStamped",
            {
                "header": _header(time_ns, MAP_FRAME),
                "wrench": {"force": _plane(tel.tether_force_on_anchor_N), "torque": dict(zero)},
            },
        )
    if "winch/state" in wanted:
        out["winch/state"] = (
            "sensor_msgs/msg/JointState",
            {
                "header": _header(time_ns, ""),
                "name": [WINCH_JOINT],
                "position": [float(tel.tether_length_m)],
                "velocity": [float(tel.reel_speed_mps)],
                "effort": [float(tel.tension_ground_N)],
            },
        )
    if "tether/shape" in wanted:
        header = _header(time_ns, MAP_FRAME)
        identity = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        out["tether/shape"] = (
            "nav_msgs/msg/Path",
            {
                "header": header,
                "poses": [
                    {"header": header, "pose": {"position": _plane(p), "orientation": identity}}
                    for p in positions.tolist()
                ],
            },
        )
    if "tether/tension" in wanted:
        count = len(tensions)
        out["tether/tension"] = (
            "std_msgs/msg/Float64MultiArray",
            {
                "layout": {"dim": [{"label": "node", "size": count, "stride": count}], "data_offset": 0},
                "data": [float(v) for v in tensions],
            },
        )
    return out


@dataclass(frozen=True)
class DiagnosticStatus:
    """One diagnostic_msgs/DiagnosticStatus: level (OK 0, WARN 1, ERROR 2, STALE 3), name, message, values."""

    level: int
    name: str
    message: str
    hardware_id: str = "tether_sim"
    values: Mapping[str, str] = field(default_factory=dict)


def diagnostics_message(time_ns: int, statuses: Sequence[DiagnosticStatus]) -> Message:
    """/diagnostics: a DiagnosticArray of ``statuses``."""
    return (
        "diagnostic_msgs/msg/DiagnosticArray",
        {
            "header": _header(time_ns, ""),
            "status": [
                {
                    "level": int(s.level),
                    "name": s.name,
                    "message": s.message,
                    "hardware_id": s.hardware_id,
                    "values": [{"key": str(k), "value": str(v)} for k, v in s.values.items()],
                }
                for s in statuses
            ],
        },
    )


def peak_tension(tel: Telemetry) -> float:
    """The largest node tension (N; 0 for a tether without nodes)."""
    return float(np.max(tel.node_tensions_N)) if len(tel.node_tensions_N) else 0.0


def overloaded(tel: Telemetry, breaking_load: float) -> bool:
    """The load rule of :func:`load_status`: the largest node tension exceeds ``breaking_load`` (N)."""
    return peak_tension(tel) > breaking_load


def load_status(tel: Telemetry, breaking_load: float, name: str = "aerostat_node: tether load") -> DiagnosticStatus:
    """The tether-load status: ERROR while :func:`overloaded` (the largest node tension exceeds ``breaking_load``,
    N), else OK."""
    peak = peak_tension(tel)
    values = {
        "time_s": f"{tel.time_s:.3f}",
        "tension_max_N": f"{peak:.1f}",
        "tension_top_N": f"{tel.tension_top_N:.1f}",
        "tension_ground_N": f"{tel.tension_ground_N:.1f}",
        "breaking_load_N": f"{breaking_load:.1f}",
    }
    if overloaded(tel, breaking_load):
        message = f"tether tension {peak:.0f} N exceeds the breaking load {breaking_load:.0f} N"
        return DiagnosticStatus(ERROR, name, message, values=values)
    return DiagnosticStatus(OK, name, f"tension {peak:.0f} N, {100.0 * peak / breaking_load:.0f}% of breaking load",
                            values=values)


def check_wind(frame_id: str, x: float, y: float, z: float, max_speed: float) -> tuple[float, float]:
    """Validate a /wind vector; returns (W_x, W_z) in m/s or raises :class:`BadWindError` with the reason.

    Refused: a frame other than ``map``, a NaN or infinite component, a speed above ``max_speed``.
    The cross-wind component y is checked but not used (the model moves in the x-z plane).
    """
    if frame_id != MAP_FRAME:
        raise BadWindError(f"frame_id {frame_id!r}: expected {MAP_FRAME!r} (x downwind, z up)")
    values = (float(x), float(y), float(z))
    if not all(math.isfinite(v) for v in values):
        raise BadWindError(f"non-finite wind ({values[0]!r}, {values[1]!r}, {values[2]!r}) m/s")
    speed = math.sqrt(sum(v * v for v in values))
    if speed > max_speed:
        raise BadWindError(f"wind speed {speed:.4g} m/s exceeds max_wind_speed {max_speed:g} m/s")
    return values[0], values[2]
