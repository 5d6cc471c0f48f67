"""Fast mode's ``/clock`` from the simulator node: each step's time announced before the step is taken
(the lockstep protocol of :meth:`tether_sim.simulation.StreamedSimulation.pump`), and announced again
when the wind that must answer it does not come (:class:`tether_sim.node_policy.ClockReminder`)."""

from __future__ import annotations

import time
from typing import Any

from rosgraph_msgs.msg import Clock

from tether_sim.messages import clock_message, stamp_ns
from tether_sim.node_policy import ClockReminder

from .conversions import fill

__all__ = ["ClockAnnouncer"]

HINT = "is gust_node running with use_sim_time:=true?"
"""What the reminder's warning asks: a gust node on the wall clock never answers a simulated clock."""


class ClockAnnouncer:
    """Announces simulated times on a rosgraph_msgs/Clock ``publisher``; ``logger``: an rclpy logger."""

    def __init__(self, publisher: Any, logger: Any, reminder: ClockReminder | None = None) -> None:
        self.publisher = publisher
        self.logger = logger
        self.reminder = reminder or ClockReminder()

    def announce(self, time_s: float, origin_ns: int) -> None:
        """Publish the clock ``time_s`` (s of simulated time after ``origin_ns``, ns)."""
        self.reminder.announced(time_s, time.monotonic())
        self.publisher.publish(fill(Clock(), clock_message(stamp_ns(time_s, origin_ns))[1]))

    def remind(self, origin_ns: int) -> bool:
        """Announce the last time again, with a throttled warning, when it is due
        (:meth:`ClockReminder.due`); True if it was."""
        if not self.reminder.due(time.monotonic()):
            return False
        t = self.reminder.time_s
        self.logger.warning(f"waiting for /wind stamped {t:.3f} s ({HINT})", throttle_duration_sec=5.0)
        self.announce(t, origin_ns)
        return True
