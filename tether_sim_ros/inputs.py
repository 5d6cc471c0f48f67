"""Inputs taken by a node's own stepping thread, without the executor: subscriptions it never runs.

A node stepping at 50 Hz in real time takes its inputs itself, just before each step: rclpy's executor
rebuilds its wait set at every wake-up, about a millisecond of Python, so a subscription it served at
the step rate would cost several per cent of a core. :class:`TakenByTheStepThread` keeps a
subscription out of the executor's wait set (it is an ordinary subscription on the graph, matched and
counted as any), and :func:`available` takes what has arrived on it without blocking.

:func:`available` is the one place that uses rclpy's internal ``subscription.handle.take_message``: the
public API has no non-blocking take outside an executor, and the executor is what is avoided (measured
in docs/performance.md, "Where the node's time goes at 50 Hz": each wake-up of it about 1 ms with the
simulator's entities, an empty 50 Hz timer alone 5 % of a core). Raw subscriptions give CDR bytes, which
:func:`wind_fields` and :func:`float64_value` unpack (:mod:`tether_sim_ros.cdr`, rclpy's deserializer
for anything that is not plain little-endian CDR).
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from geometry_msgs.msg import Vector3Stamped
from rclpy.callback_groups import CallbackGroup
from rclpy.exceptions import InvalidHandle
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription
from std_msgs.msg import Float64

from tether_sim.messages import PUBLISHER_DEPTH

from .cdr import decode_float64, decode_vector3_stamped

__all__ = ["TakenByTheStepThread", "available", "float64_value", "vector3_stamped_fields", "wind_fields"]


class TakenByTheStepThread(CallbackGroup):
    """A callback group the executor never runs: its subscriptions stay out of the executor's wait set
    (their messages are taken by :func:`available`)."""

    def can_execute(self, entity: object) -> bool:
        del entity
        return False

    def beginning_execution(self, entity: object) -> bool:
        del entity
        return False

    def ending_execution(self, entity: object) -> None:
        del entity


def available(subscription: Subscription) -> Iterator[Any]:
    """The messages that have arrived on ``subscription``, taken without blocking (raw bytes for a raw one).

    Bounded: a flood of messages cannot hold a step up for longer than the history the DDS keeps
    (``PUBLISHER_DEPTH``). Stops quietly when the subscription has been destroyed (the node is shutting down).
    """
    for _ in range(PUBLISHER_DEPTH):
        try:
            with subscription.handle:
                taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
        except InvalidHandle:
            return
        if taken is None:
            return
        yield taken[0]


def vector3_stamped_fields(msg: Vector3Stamped) -> tuple[int, str, float, float, float]:
    """A geometry_msgs/Vector3Stamped as (stamp ns, frame_id, x, y, z)."""
    stamp = msg.header.stamp
    return (stamp.sec * 1_000_000_000 + stamp.nanosec, msg.header.frame_id, msg.vector.x, msg.vector.y,
            msg.vector.z)


def wind_fields(data: bytes) -> tuple[int, str, float, float, float]:
    """A serialized geometry_msgs/Vector3Stamped as (stamp ns, frame_id, x, y, z); ValueError if malformed."""
    fields = decode_vector3_stamped(data)
    if fields is None:  # not plain CDR: rclpy's deserializer
        return vector3_stamped_fields(deserialize_message(data, Vector3Stamped))
    return fields


def float64_value(data: bytes) -> float:
    """A serialized std_msgs/Float64's value; ValueError if malformed."""
    value = decode_float64(data)
    return deserialize_message(data, Float64).data if value is None else value
