"""winch_controller: a reference constant-tension controller for the simulated winch.

Subscribes ``/winch/state`` (sensor_msgs/JointState from aerostat_node: ``effort`` = tension at the
drum, N) and publishes ``/winch/command`` (std_msgs/Float64, reel speed in m/s, + pays out) at
``rate`` Hz of the node's clock (``use_sim_time:=true`` follows the simulator's ``/clock`` in fast
mode). The law is :class:`tether_sim.winch_control.TensionController`: PI on the tension error
``T - tension_setpoint`` with anti-windup, clamped to ``winch.max_speed`` (read from the shared
parameters, as the simulator reads it). A tension above the set point pays out to relieve it.

Each state is used once, at the first tick after it arrived (its stamp times the integral). A tick
with no new state repeats the last command while the last state is younger than ``state_timeout``
(node clock); after that the controller stops publishing, and the simulated winch, without commands,
decelerates to rest and brakes after its own ``winch.command_timeout``. ``tension_setpoint`` 0 holds
the tension of the first state received; all parameters can be changed at run time.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from tether_sim.winch import WINCH_JOINT
from tether_sim.winch_control import DEFAULT_KI, DEFAULT_KP, TensionController
from tether_sim_ros.parameters import NodeParameter, ParameterSet
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.runner import run_node

NAME = "winch_controller"
PHYSICS = ("winch",)

PARAMETERS = (
    NodeParameter("tension_setpoint", 0.0, "drum tension to hold; 0: the tension of the first /winch/state", "N",
                  lo=0.0, hi=1.0e6),
    NodeParameter("kp", DEFAULT_KP, "proportional gain: reel speed per newton of tension error", "m/s/N",
                  lo=0.0, hi=1.0),
    NodeParameter("ki", DEFAULT_KI, "integral gain: reel speed per newton-second of tension error", "m/s/(N s)",
                  lo=0.0, hi=1.0),
    NodeParameter("rate", 10.0, "command rate (node clock)", "Hz", lo=0.0, lo_open=True, hi=1000.0),
    NodeParameter("state_timeout", 0.5, "stop commanding when the last /winch/state is older than this (node "
                  "clock)", "s", lo=0.0, lo_open=True, hi=60.0),
)


class WinchController(Node):
    """The constant-tension controller node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=PHYSICS, on_change=self._on_parameters)
        self.controller = TensionController(self.settings["tension_setpoint"], self.settings["kp"],
                                            self.settings["ki"], self.settings.params.winch.max_speed)
        self._latest: tuple[float, float] | None = None  # (stamp s, drum tension N) not yet used
        self._received_at: float | None = None  # node-clock time (s) of the last state
        self._command = 0.0
        self._publisher = self.create_publisher(Float64, "winch/command", OUTPUT_QOS)
        self.create_subscription(JointState, "winch/state", self._on_state, OUTPUT_QOS)
        self._timer = self.create_timer(1.0 / self.settings["rate"], self._on_tick)
        setpoint = self.settings["tension_setpoint"]
        self.get_logger().info(
            f"holding {f'{setpoint:.0f} N' if setpoint > 0.0 else 'the first tension received'} at the drum, "
            f"kp {self.controller.kp:g} m/s/N, ki {self.controller.ki:g} m/s/(N s), {self.settings['rate']:g} Hz, "
            f"speed within +-{self.controller.max_speed:g} m/s"
        )

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        c = self.controller
        c.kp, c.ki = self.settings["kp"], self.settings["ki"]
        c.max_speed = self.settings.params.winch.max_speed
        if "tension_setpoint" in changes and self.settings["tension_setpoint"] > 0.0:
            c.setpoint_N = self.settings["tension_setpoint"]
            self.get_logger().info(f"tension set point {c.setpoint_N:.0f} N")
        if "rate" in changes:
            self._timer.cancel()
            self._timer = self.create_timer(1.0 / self.settings["rate"], self._on_tick)

    def _on_state(self, msg: JointState) -> None:
        if WINCH_JOINT not in msg.name:
            return
        index = list(msg.name).index(WINCH_JOINT)
        tension = msg.effort[index] if len(msg.effort) > index else math.nan
        stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if not math.isfinite(tension):
            self.get_logger().warning(f"/winch/state without a finite drum tension (effort {tension!r} N): ignored",
                                      throttle_duration_sec=3.0)
            return
        if self.controller.setpoint_N <= 0.0:
            self.controller.setpoint_N = tension
            self.get_logger().info(f"holding the first tension received: {tension:.0f} N")
        self._latest = (stamp, tension)
        self._received_at = self._now_s()

    def _on_tick(self) -> None:
        if self._received_at is None:
            return  # nothing heard yet: no command (the winch stays braked)
        if self._latest is not None:
            stamp, tension = self._latest
            self._latest = None
            self._command = self.controller.update(tension, stamp)
        elif self._now_s() - self._received_at > self.settings["state_timeout"]:
            self.get_logger().warning(
                f"no /winch/state for {self._now_s() - self._received_at:.1f} s: not commanding "
                "(the winch brakes after its command timeout)", throttle_duration_sec=5.0)
            return
        self._publisher.publish(Float64(data=self._command))


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``winch_controller``."""
    return run_node(WinchController, NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
