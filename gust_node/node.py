"""gust_node: the wind at the anchor, as a ground-station anemometer would measure it, on /wind.

The wind is the core's :func:`tether_sim.simulation.anchor_wind` (the same models and names as the
command line's), evaluated at the anchor ``(x, z) = (0, 0)`` (parameter ``model``):

* ``steady``: the mean wind ``wind.speed``;
* ``gust``: the one-cosine gust of ``gust.*`` whose front passes the anchor at ``gust.start``
  (it reaches the hull ``x_hull / U`` later: the aerostat node logs that delay at start);
* ``turbulence``: von Karman turbulence of ``turbulence.*`` (the anchor sees the synthesised series);
* ``file``: a recorded wind, parameter ``file``: a CSV with columns ``t_s, wind_x_mps, wind_z_mps``
  (a header line) or the ``/wind`` topic of an MCAP bag, replayed from its first sample.

Model time is seconds since the node started publishing (real time), or the simulation time of
``/clock`` when ``use_sim_time`` is true (fast mode: on each clock tick it publishes every sample
up to the first one at or after that time plus ``lead``, so the simulator can take its steps). Samples are on the
grid ``k / rate``. Service ``~/trigger_gust`` (std_srvs/Trigger) adds the configured one-cosine
gust, its front at the anchor now, on top of the model.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from tether_sim.messages import wind_message
from tether_sim.params import Params
from tether_sim.simulation import ANCHOR_WIND_MODELS, anchor_wind, with_triggered_gust
from tether_sim.system import TrimError
from tether_sim_ros.conversions import fill
from tether_sim_ros.parameters import NodeParameter, ParameterSet, StartupParameterError
from tether_sim_ros.qos import OUTPUT_QOS
from tether_sim_ros.runner import run_node

NAME = "gust_node"
PHYSICS = ("wind", "gust", "turbulence", "sim.dt")

PARAMETERS = (
    NodeParameter("model", "gust", "wind model at the anchor: steady, gust (one-cosine, front at the anchor at "
                  "gust.start), turbulence (von Karman), file (CSV or bag /wind)", kind=str,
                  choices=ANCHOR_WIND_MODELS),
    NodeParameter("file", "", "model 'file': CSV 't_s, wind_x_mps, wind_z_mps' or an MCAP bag with /wind", kind=str),
    NodeParameter("rate", 0.0, "samples per second (of model time); 0: 1/sim.dt", "Hz", lo=0.0, hi=1000.0),
    NodeParameter("lead", 1.0, "fast mode: publish samples up to this much model time ahead of /clock, so the "
                  "simulator need not wait for each one", "s", lo=0.0, hi=60.0),
    NodeParameter("wait_for_subscribers", 0, "do not start until /wind has at least this many subscribers", kind=int,
                  lo=0, hi=100),
)


class GustNode(Node):
    """The /wind publisher (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=PHYSICS, on_change=self._on_parameters)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self._build()
        self._publisher = self.create_publisher(Vector3Stamped, "wind", OUTPUT_QOS)
        self.create_service(Trigger, "~/trigger_gust", self._on_trigger)
        self._next = 0  # index of the next sample on the grid
        self._start_ns: int | None = None
        self._last_clock = -math.inf
        if self.sim_time:
            self.create_subscription(Clock, "clock", self._on_clock, OUTPUT_QOS)
        self._timer = self.create_timer(self.period, self._on_timer)
        self.get_logger().info(
            f"model {self.settings['model']}, {1.0 / self.period:g} Hz, "
            f"{'following /clock' if self.sim_time else 'real time'}"
        )

    def _build(self) -> None:
        params: Params = self.settings.params
        rate = self.settings["rate"]
        self.period = params.sim.dt if rate <= 0.0 else 1.0 / rate
        self.period_ns = round(self.period * 1e9)
        try:
            self.base = anchor_wind(params, self.settings["model"], self.settings["file"])
        except (ValueError, TrimError) as exc:
            raise StartupParameterError(str(exc)) from None
        self.model: Any = self.base

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        try:
            self._build()
        except StartupParameterError as exc:
            self.get_logger().error(f"{exc}; the wind model is unchanged")
            return
        self._timer.cancel()
        self._timer = self.create_timer(self.period, self._on_timer)
        self.get_logger().info(f"wind model rebuilt after {', '.join(sorted(changes))} changed")

    def wind_at(self, t: float) -> tuple[float, float]:
        """The wind (m/s) at the anchor at model time ``t`` (s), triggered gusts included."""
        wx, wz = self.model.velocity(np.zeros(1), np.zeros(1), t)
        return float(wx[0]), float(wz[0])

    def _ready(self) -> bool:
        return self._publisher.get_subscription_count() >= self.settings["wait_for_subscribers"]

    def _publish(self, index: int, stamp: int) -> None:
        t = index * self.period_ns * 1e-9
        wx, wz = self.wind_at(t)
        self._publisher.publish(fill(Vector3Stamped(), wind_message(stamp, wx, wz)[1]))

    def _on_timer(self) -> None:
        """Real time: one sample per tick, stamped with the wall clock (fast mode: catch up on /clock)."""
        if self.sim_time:
            self._follow_clock()
            return
        if self._start_ns is None:
            if not self._ready():
                return
            self._start_ns = self.get_clock().now().nanoseconds
        now = self.get_clock().now().nanoseconds
        index = max(self._next, (now - self._start_ns) // self.period_ns)
        self._publish(index, self._start_ns + index * self.period_ns)
        self._next = index + 1

    def _on_clock(self, msg: Clock) -> None:
        """Fast mode: every sample up to the first at or after the clock's time."""
        clock_ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        if clock_ns < self._last_clock:  # the simulator was reset: time starts again
            self._next = 0
            self.model = self.base  # without the gusts triggered before
        self._last_clock = clock_ns
        self._follow_clock()

    def _follow_clock(self) -> None:
        if self._last_clock < 0 or not self._ready():
            return
        last = -(-(int(self._last_clock) + round(self.settings["lead"] * 1e9)) // self.period_ns)  # ceil
        while self._next <= last:
            self._publish(self._next, self._next * self.period_ns)
            self._next += 1

    def _now_s(self) -> float:
        if self.sim_time:
            return max(0.0, self._last_clock * 1e-9)
        if self._start_ns is None:
            return 0.0
        return (self.get_clock().now().nanoseconds - self._start_ns) * 1e-9

    def _on_trigger(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        del request
        gust = self.settings.params.gust
        now = self._now_s()
        try:
            self.model = with_triggered_gust(self.model, self.settings.params, now)
        except ValueError as exc:
            response.success, response.message = False, f"no gust triggered: {exc}"
            return response
        response.success = True
        response.message = (
            f"one-cosine gust {gust.speed:g} m/s, {gust.length:g} m: front at the anchor at t = {now:.2f} s, "
            f"passing in {gust.length / self.model.convection_speed:.2f} s"
        )
        self.get_logger().info(response.message)
        return response


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``gust_node``."""
    return run_node(GustNode, NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
