"""replay_node: play a recorded MCAP bag back onto its topics, with the original timing and /clock.

For ground-station tests on machines without ``ros2 bag``: the messages of ``input`` are published
(their recorded bytes, unchanged) on their topics in log-time order (a complete bag is read through
its index: a recorder in simulation time writes in arrival order, see
:class:`tether_sim.bag.SimTimeLogTimes`; a bag cut short, in file order), each when
``(log_time - first log_time) / rate`` seconds of wall time have passed. With ``clock`` true,
``/clock`` carries the bag's log time (and a recorded ``/clock`` topic is not replayed, so there is
one clock): before the messages of each log time, that time itself, and between them at
``clock_rate`` Hz; it never goes back (until a ``loop`` restarts it). So consumers with
``use_sim_time:=true`` see the recording's time, and a message is never heard before the clock has
reached its log time: for the suite's bags (log time = stamp, recorder_node) the clock is in step
with the stamps. Publishers offer the recorded QoS (reliability, durability). ``topics`` limits
the replay; ``loop`` starts over at the end; otherwise the node exits 0 after the last message.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import yaml
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.task import Future
from rosgraph_msgs.msg import Clock

from tether_sim.bag import BagError, BagMessage, bag_summary, read_bag
from tether_sim.messages import clock_message
from tether_sim_ros.conversions import fill, message_class
from tether_sim_ros.parameters import NodeParameter, ParameterSet, StartupParameterError
from tether_sim_ros.qos import OUTPUT_QOS, from_bag_qos
from tether_sim_ros.runner import run_node

NAME = "replay_node"
ACK_TIMEOUT_S = 5.0
"""At the end of the bag: how long (wall time, s) to wait for the subscribers to acknowledge the last messages."""

PARAMETERS = (
    NodeParameter("input", "", "the MCAP bag to play", kind=str, read_only=True),
    NodeParameter("rate", 1.0, "playback speed (2: twice as fast)", "-", lo=0.0, lo_open=True, hi=1000.0),
    NodeParameter("topics", [], "topics to play; empty: all", kind=list, read_only=True),
    NodeParameter("clock", True, "publish /clock from the bag's log time (and skip a recorded /clock)", kind=bool,
                  read_only=True),
    NodeParameter("clock_rate", 100.0, "/clock messages per second of bag time between the messages' own log "
                  "times (each of which is also sent)", "Hz", lo=0.0, lo_open=True, hi=10000.0),
    NodeParameter("loop", False, "start over after the last message", kind=bool),
    NodeParameter("wait_for_subscribers", 0, "do not start until every topic has at least this many subscribers",
                  kind=int, lo=0, hi=100),
)


class ReplayNode(Node):
    """The replay (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=())
        self.done = Future()
        self.path = Path(self.settings["input"])
        if not self.path.is_file():
            raise StartupParameterError(f"input = {self.settings['input']!r}: no such file")
        try:
            summary = bag_summary(self.path)
        except BagError as exc:
            raise StartupParameterError(f"input = {self.settings['input']!r}: {exc}") from None
        wanted = set(self.settings["topics"])
        self.clock = self.settings["clock"]
        self._outputs: dict[str, Any] = {}
        for topic, type_name in summary.topics.items():
            if (wanted and topic not in wanted) or (self.clock and topic == "/clock"):
                continue
            profiles = yaml.safe_load(summary.channel_metadata[topic].get("offered_qos_profiles") or "[]") or []
            try:
                cls = message_class(type_name)
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"not replaying {topic}: message type {type_name} is not installed")
                continue
            self._outputs[topic] = self.create_publisher(cls, topic, from_bag_qos(profiles))
        self._clock_publisher = self.create_publisher(Clock, "/clock", OUTPUT_QOS) if self.clock else None
        self.start_ns, self.end_ns = summary.start_ns, summary.end_ns
        self._messages: Iterator[BagMessage] | None = None
        self._pending: BagMessage | None = None
        self._wall0: float | None = None
        self._clock_next = 0.0
        self._clock_last = -1  # the last /clock sent (ns); -1: none since the start
        self.played = 0
        steady = RosClock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.001, self._on_timer, clock=steady)
        self.get_logger().info(
            f"{self.path}: {summary.message_count} messages, {summary.duration_s:.1f} s on {len(self._outputs)} "
            f"topics, at {self.settings['rate']:g}x"
        )

    def _ready(self) -> bool:
        wanted = self.settings["wait_for_subscribers"]
        return all(p.get_subscription_count() >= wanted for p in self._outputs.values())

    def _bag_time(self, wall: float) -> float:
        """Bag log time (ns) reached at monotonic time ``wall``."""
        assert self._wall0 is not None
        return self.start_ns + (wall - self._wall0) * self.settings["rate"] * 1e9

    def _on_timer(self) -> None:
        if self._wall0 is None:
            if not self._ready():
                return
            self._wall0 = time.monotonic()
            self._messages = iter(read_bag(self.path, list(self._outputs), log_time_order=True))
            self._pending = next(self._messages, None)
            self._clock_next, self._clock_last = 0.0, -1
        now_ns = self._bag_time(time.monotonic())
        while self._pending is not None and self._pending.log_time_ns <= now_ns:
            self._publish_clock(self._pending.log_time_ns)  # the clock reaches a message's time before it goes out
            self._outputs[self._pending.topic].publish(self._pending.data)
            self.played += 1
            assert self._messages is not None
            self._pending = next(self._messages, None)
        if now_ns >= self._clock_next:
            self._publish_clock(min(int(now_ns), self.end_ns))
        if self._pending is None:
            self._publish_clock(self.end_ns)  # the clock ends at the bag's last log time
            if self.settings["loop"]:
                self._wall0 = None
            elif not self.done.done():
                # reliable delivery to the end: the process exits next, and a writer destroyed before its last
                # samples were acknowledged loses them (seen under load: the last poses never arrived)
                for publisher in [*self._outputs.values(), *([self._clock_publisher] if self._clock_publisher else [])]:
                    publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))
                self.get_logger().info(f"played {self.played} messages")
                self.done.set_result(0)

    def _publish_clock(self, bag_ns: int) -> None:
        """/clock at ``bag_ns`` unless the clock is already there (it never goes back)."""
        if self._clock_publisher is None or bag_ns <= self._clock_last:
            return
        self._clock_publisher.publish(fill(Clock(), clock_message(int(bag_ns))[1]))
        self._clock_last = int(bag_ns)
        self._clock_next = bag_ns + 1e9 / self.settings["clock_rate"]


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``replay_node``."""
    return run_node(ReplayNode, NAME, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
