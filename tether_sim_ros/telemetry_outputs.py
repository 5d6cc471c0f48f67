"""The simulator's telemetry topics from a node: one publisher each, published as CDR bytes
(:class:`tether_sim_ros.cdr.TelemetryEncoder`, equal to rclpy's serialization) at the rates and to
the peers :class:`tether_sim.node_policy.OutputSchedule` decides.

``/winch/state`` goes out a second time on the ros2_control joint-state topic (the same bytes).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from tether_sim.node_policy import OutputSchedule
from tether_sim.telemetry import Telemetry

from .cdr import TelemetryEncoder
from .qos import OUTPUT_QOS

__all__ = ["JOINT_STATE", "OUTPUT_TYPES", "SHAPE", "TelemetryPublishers"]

OUTPUT_TYPES: dict[str, type] = {
    "aerostat/pose": PoseStamped,
    "aerostat/twist": TwistStamped,
    "aerostat/odom": Odometry,
    "tether/load": WrenchStamped,
    "winch/load": WrenchStamped,
    "winch/state": JointState,
    "tether/shape": Path,
    "tether/tension": Float64MultiArray,
}
"""The telemetry topics (relative names) and their message types."""
SHAPE = "tether/shape"
"""The one output at its own rate (``shape_rate``); the others go out at ``output_rate``."""
JOINT_STATE = "joint_state"
"""The endpoint name of the ros2_control joint-state publisher (its topic is a parameter)."""


class TelemetryPublishers:
    """The publishers of :data:`OUTPUT_TYPES` and the joint-state one, on ``node``, with their schedule.

    No QoS-event handlers (``event_callbacks``): each would be one more entity the executor polls at every
    wake-up (50 a second at sim.dt 0.02); the outputs' QoS is fixed and documented instead.
    """

    def __init__(self, node: Node, joint_state_topic: str, event_callbacks: PublisherEventCallbacks) -> None:
        """Raises rclpy's InvalidTopicNameException for a bad ``joint_state_topic``."""
        # the joint state first: a recorder that finds topics by discovery and sees the table's outputs (the ones
        # whose subscribers start a run) then sees it too, and subscribes to it from the same start
        self.joint_state = node.create_publisher(JointState, joint_state_topic, OUTPUT_QOS,
                                                 event_callbacks=event_callbacks)
        self.publishers = {name: node.create_publisher(cls, name, OUTPUT_QOS, event_callbacks=event_callbacks)
                           for name, cls in OUTPUT_TYPES.items()}
        self.schedule = OutputSchedule([name for name in OUTPUT_TYPES if name != SHAPE], SHAPE,
                                       also_on={"winch/state": JOINT_STATE})
        self.encoder = TelemetryEncoder()

    def endpoints(self) -> dict[str, Any]:
        """Every publisher by endpoint name (for :class:`tether_sim_ros.matching.MatchedEndpoints`)."""
        return {**self.publishers, JOINT_STATE: self.joint_state}

    def publish(self, telemetry: Telemetry, steps: int, stamp_ns: int, matched: Mapping[str, bool]) -> None:
        """Publish step ``steps``'s ``telemetry`` (checked finite) stamped ``stamp_ns`` on the topics due and heard
        (``matched``: endpoint name -> has a subscriber)."""
        encoded = self.encoder.encode(telemetry, stamp_ns, self.schedule.topics(steps, matched))
        publishers = self.publishers
        for name, data in encoded.items():
            if matched[name]:
                publishers[name].publish(data)
        winch_state = encoded.get("winch/state")
        if winch_state is not None and matched[JOINT_STATE]:
            self.joint_state.publish(winch_state)
