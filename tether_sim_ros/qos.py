"""QoS profiles of the suite, and their translation to and from rosbag2's offered_qos_profiles."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from tether_sim.messages import PUBLISHER_DEPTH

__all__ = ["OUTPUT_QOS", "from_bag_qos", "request_qos", "to_bag_qos"]

OUTPUT_QOS = QoSProfile(
    depth=PUBLISHER_DEPTH,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Every topic the suite publishes (/wind, /clock and the simulator's outputs)."""

_INFINITE_NS = 9223372036 * 10**9 + 854775807


def _duration(value: Any) -> dict[str, int]:
    ns = value.nanoseconds if isinstance(value, Duration) else int(value)
    if ns <= 0 or ns >= _INFINITE_NS:
        return {"sec": 9223372036, "nsec": 854775807}
    sec, nsec = divmod(ns, 10**9)
    return {"sec": sec, "nsec": nsec}


def to_bag_qos(profile: QoSProfile) -> dict[str, Any]:
    """An rclpy QoS profile (as a publisher offers it) in rosbag2's metadata-version-9 form."""
    # here, not at import: only the recorder writes bags, and tether_sim.bag (mcap, rosbags) costs
    # every node's start about 0.1 s
    from tether_sim.bag import qos_profile

    history = {HistoryPolicy.KEEP_ALL: "keep_all"}.get(profile.history, "keep_last")
    reliability = {ReliabilityPolicy.BEST_EFFORT: "best_effort"}.get(profile.reliability, "reliable")
    durability = {DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}.get(profile.durability, "volatile")
    entry = qos_profile(depth=profile.depth, reliability=reliability, durability=durability, history=history)
    entry["deadline"] = _duration(profile.deadline)
    entry["lifespan"] = _duration(profile.lifespan)
    entry["liveliness_lease_duration"] = _duration(profile.liveliness_lease_duration)
    liveliness = {LivelinessPolicy.AUTOMATIC: "automatic", LivelinessPolicy.MANUAL_BY_TOPIC: "manual_by_topic"}
    entry["liveliness"] = liveliness.get(profile.liveliness, "automatic")
    entry["avoid_ros_namespace_conventions"] = bool(profile.avoid_ros_namespace_conventions)
    return entry


def from_bag_qos(profiles: Sequence[Mapping[str, Any]]) -> QoSProfile:
    """The profile to publish a recorded topic with: its first offered profile's reliability and durability."""
    if not profiles:
        return OUTPUT_QOS
    first = profiles[0]
    reliability = ReliabilityPolicy.BEST_EFFORT if first.get("reliability") in ("best_effort", 2) else (
        ReliabilityPolicy.RELIABLE
    )
    durability = DurabilityPolicy.TRANSIENT_LOCAL if first.get("durability") in ("transient_local", 1) else (
        DurabilityPolicy.VOLATILE
    )
    depth = int(first.get("depth") or PUBLISHER_DEPTH)
    return QoSProfile(depth=max(1, depth), reliability=reliability, durability=durability)


def request_qos(offered: Sequence[QoSProfile], depth: int = 1000) -> QoSProfile:
    """What a recorder requests to hear every publisher (rosbag2's rule): reliable only if all offer it,
    transient-local only if all offer it; a deep history so that it can fall behind briefly."""
    reliable = all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
