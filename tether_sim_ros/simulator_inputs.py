"""The simulator's inputs from ROS into its core (:class:`tether_sim.simulation.StreamedSimulation`):
``/wind`` samples and the winch's reel-speed commands, decoded, checked, applied or refused with a
throttled warning.

Each is one small class holding only the node's logger and what it decodes with; the core is passed
at each call (``~/reset`` may rebuild it). The caller holds the step's thread (the stepping thread
in real time, the executor in fast mode): a sample or a command is applied at the current step
boundary.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState

from tether_sim.messages import BadWindError, check_wind
from tether_sim.simulation import StreamedSimulation
from tether_sim.winch import CommandSourceError, joint_command_speed

from .inputs import float64_value, vector3_stamped_fields, wind_fields

__all__ = ["WARN_EVERY_S", "WinchCommandInput", "WindInput"]

WARN_EVERY_S = 3.0
"""At most one log line per this many seconds (wall clock) for each kind of bad winch command."""
WIND_WARN_EVERY_S = 1.0
"""At most one log line per this many seconds (wall clock) for refused /wind samples."""


class WindInput:
    """``/wind`` (geometry_msgs/Vector3Stamped, raw CDR bytes or a message) into the core.

    A sample that cannot be decoded, fails ``check`` (:func:`tether_sim.messages.check_wind`: the frame,
    finite, at most ``max_speed``) or is not after the last one is refused: booked by the core
    (:meth:`StreamedSimulation.refuse`, which keeps the last good wind) and logged, throttled.
    """

    def __init__(self, logger: Any, check: Callable[[str, float, float, float, float], tuple[float, float]] = check_wind
                 ) -> None:
        """``logger``: an rclpy logger (``warning(text, throttle_duration_sec=...)``)."""
        self.logger = logger
        self.check = check

    def take(self, core: StreamedSimulation, message: bytes | Vector3Stamped, origin_ns: int, max_speed: float) -> None:
        """Apply one sample; its stamp (ns) becomes simulation time ``(stamp - origin_ns) * 1e-9`` s."""
        try:
            stamp, frame_id, x, y, z = (vector3_stamped_fields(message) if isinstance(message, Vector3Stamped)
                                        else wind_fields(message))
        except ValueError as exc:
            self._refuse(core, float("nan"), str(exc))
            return
        t = (stamp - origin_ns) * 1e-9
        try:
            core.receive(t, *self.check(frame_id, x, y, z, max_speed))
        except (BadWindError, ValueError) as exc:
            self._refuse(core, t, str(exc))

    def _refuse(self, core: StreamedSimulation, t: float, reason: str) -> None:
        core.refuse(t, reason)
        self.logger.warning(f"/wind refused, keeping the last good wind: {reason}",
                            throttle_duration_sec=WIND_WARN_EVERY_S)


class WinchCommandInput:
    """Reel-speed commands (m/s, + pays out) into the core's winch (:meth:`StreamedSimulation.command_winch`).

    From ``/winch/command`` (std_msgs/Float64, raw CDR) and from the ``velocity`` of the winch joint in a
    sensor_msgs/JointState on ``joint_topic`` (ros2_control's topic-based convention; other joints
    ignored). A malformed or non-finite command is refused, one from a source other than the one in force
    refused, one beyond ``winch.max_speed`` clipped: each logged, throttled per :data:`WARN_EVERY_S`.
    """

    def __init__(self, logger: Any, joint_topic: str) -> None:
        self.logger = logger
        self.joint_topic = joint_topic

    def take_float64(self, core: StreamedSimulation, data: bytes) -> None:
        """One serialized std_msgs/Float64 from ``/winch/command``."""
        try:
            value = float64_value(data)
        except ValueError as exc:
            self.logger.warning(f"/winch/command refused: {exc}", throttle_duration_sec=WARN_EVERY_S)
            return
        self.command(core, value, "/winch/command")

    def take_joint_state(self, core: StreamedSimulation, msg: JointState) -> None:
        """One JointState from ``joint_topic`` (:func:`tether_sim.winch.joint_command_speed`)."""
        try:
            speed = joint_command_speed(msg.name, msg.position, msg.velocity, msg.effort)
        except ValueError as exc:
            self.logger.warning(f"{self.joint_topic}: {exc}", throttle_duration_sec=WARN_EVERY_S)
            return
        if speed is not None:
            self.command(core, speed, self.joint_topic)

    def command(self, core: StreamedSimulation, value: float, source: str) -> None:
        """Apply the reel-speed command ``value`` (m/s) from ``source`` now, or refuse it with a warning."""
        try:
            result = core.command_winch(value, source)
        except CommandSourceError as exc:
            self.logger.warning(str(exc), throttle_duration_sec=WARN_EVERY_S)
            return
        except ValueError as exc:
            self.logger.warning(f"{source} refused: {exc}", throttle_duration_sec=WARN_EVERY_S)
            return
        if result.clipped:
            winch = core.simulation.winch
            self.logger.warning(
                f"{source} {value:g} m/s clipped to {result.speed_mps:+g} m/s (allowed "
                f"[-{winch.params.max_speed:g}, {winch.params.max_speed:g}] m/s, winch.max_speed); "
                f"{winch.clipped_commands} commands clipped so far", throttle_duration_sec=WARN_EVERY_S)
