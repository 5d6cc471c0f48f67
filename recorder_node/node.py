"""recorder_node: the suite's topics into one rosbag2-compatible MCAP file.

Subscribes (serialized, no deserialization) to the suite's topics at once, and to any other topic
that appears on the graph (parameter ``topics``: empty records everything except ``/rosout`` and
``/parameter_events``; otherwise just the names listed), and writes each message with its source
time (``publish_time``: the publisher's wall clock) and a ``log_time`` by this rule:

* simulation time (``use_sim_time:=true``, the suite's fast mode): the simulation time the message
  belongs to, whenever it is heard (:class:`tether_sim.bag.SimTimeLogTimes`): a stamped message
  (a std_msgs/Header first, and /clock) at its stamp; a headerless one (``/tether/tension``) at the
  /clock that was current when it was published (source timestamps compared), which for the
  simulator's outputs is the stamp of their step. So two identical fast runs give identical log
  times, however far the recorder falls behind. The file is in arrival order (``/wind`` is
  published up to the gust node's ``lead`` ahead of the clock); readers that play it sort by log
  time through the index (replay_node, ``ros2 bag play``);
* wall-clock time (real time): the receive time, as rosbag2 records (the stamps are wall-clock
  times of the steps, so log time minus stamp is the delivery latency).

QoS: it requests what all publishers offer (rosbag2's rule) and records the offered profiles and
the type hash in each channel's metadata.

The file (parameter ``output``; default ``tether_sim_<date>_<time>.mcap`` in the working directory)
is flushed every ``flush_period`` seconds of wall time (0.5 s): a SIGKILL loses at most that much,
and ``tether-sim bag-repair FILE`` completes such a file. SIGINT/SIGTERM: the node stops, writes the
headerless messages still waiting for a later /clock (at the last /clock known), finalizes the file
(summary, statistics) and exits 0.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from tether_sim.bag import BagError, BagWriter, SimTimeLogTimes, TimedMessage
from tether_sim.interfaces import InterfaceNotFoundError, definition
from tether_sim.messages import TOPICS
from tether_sim_ros.conversions import message_class
from tether_sim_ros.parameters import NodeParameter, ParameterSet, StartupParameterError
from tether_sim_ros.qos import OUTPUT_QOS, request_qos, to_bag_qos
from tether_sim_ros.runner import run_node

NAME = "recorder_node"
IGNORED = ("/rosout", "/parameter_events")

PARAMETERS = (
    NodeParameter("output", "", "MCAP file to write; empty: tether_sim_<YYYYmmdd_HHMMSS>.mcap in the working "
                  "directory", kind=str, read_only=True),
    NodeParameter("topics", [], "topics to record (absolute names); empty: all", kind=list, read_only=True),
    NodeParameter("flush_period", 0.5, "wall time between flushes to disk (the most a SIGKILL loses)", "s",
                  lo=0.0, lo_open=True, hi=1.0),
    NodeParameter("chunk_size", 1048576, "a chunk is also closed when it grows past this", "bytes", kind=int,
                  lo=1024, hi=1 << 30, read_only=True),
    NodeParameter("compression", "zstd", "chunk compression", kind=str, choices=("zstd", "lz4", "none"),
                  read_only=True),
    NodeParameter("discovery_period", 0.5, "wall time between looks for new topics", "s", lo=0.05, hi=60.0),
)


class RecorderNode(Node):
    """The recorder (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__(NAME)
        self.settings = ParameterSet(self, PARAMETERS, physics=(), on_change=self._on_parameters)
        self.done = Future()
        output = self.settings["output"] or time.strftime("tether_sim_%Y%m%d_%H%M%S.mcap")
        self.path = Path(output)
        try:
            self.writer = BagWriter(self.path, self.settings["chunk_size"], self.settings["compression"])
        except BagError as exc:
            raise StartupParameterError(f"output = {output!r}: {exc}") from None
        self.wanted = set(self.settings["topics"])
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self._log_times = SimTimeLogTimes() if self.sim_time else None
        self._recorded: dict[str, Any] = {}
        self.count = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._flush_timer = self.create_timer(self.settings["flush_period"], self._flush, clock=steady)
        self._discover_timer = self.create_timer(self.settings["discovery_period"], self._discover, clock=steady)
        for info in TOPICS:
            if self._selected(info.topic):
                self._subscribe(info.topic, info.type, [OUTPUT_QOS])
        self._discover()
        self.get_logger().info(f"recording {'all topics' if not self.wanted else sorted(self.wanted)} to {self.path}")

    def _selected(self, topic: str) -> bool:
        return topic in self.wanted if self.wanted else topic not in IGNORED

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        if "flush_period" in changes:
            self._flush_timer.timer_period_ns = round(self.settings["flush_period"] * 1e9)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._recorded or not self._selected(topic) or len(types) != 1:
                continue
            offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
            if offered:
                self._subscribe(topic, types[0], offered)

    def _subscribe(self, topic: str, type_name: str, offered: Sequence[Any]) -> None:
        try:
            definition(type_name)
            cls = message_class(type_name)
        except (InterfaceNotFoundError, ImportError, AttributeError, ValueError) as exc:
            self.get_logger().warning(f"not recording {topic}: no definition of {type_name} ({exc})")
            self._recorded[topic] = None
            return

        def received(data: bytes, info: Any) -> None:
            self._write(topic, type_name, data, info)

        self._recorded[topic] = self.create_subscription(cls, topic, received, request_qos(offered), raw=True)

    def _write(self, topic: str, type_name: str, data: bytes, info: Any) -> None:
        if self.done.done():
            return
        source = int(info["source_timestamp"])
        if self._log_times is None:
            self._append(TimedMessage(topic, type_name, data, int(info["received_timestamp"]), source))
            return
        late = self._log_times.late
        for timed in self._log_times.add(topic, type_name, bytes(data), source):
            self._append(timed)
        if self._log_times.late > late:
            self.get_logger().warning(
                f"{self._log_times.late} headerless messages waited more than a minute (wall time) for a later "
                "/clock and were logged at the last one known: is a node publishing /clock?",
                throttle_duration_sec=10.0)

    def _append(self, timed: TimedMessage) -> None:
        if timed.topic not in self.writer.topics:
            offered = [to_bag_qos(p.qos_profile) for p in self.get_publishers_info_by_topic(timed.topic)]
            self.writer.add_topic(timed.topic, timed.type, offered or None)
        self.writer.write_serialized(timed.topic, timed.data, timed.log_time_ns, timed.publish_time_ns)
        self.count += 1

    def _flush(self) -> None:
        if not self.done.done():
            self.writer.flush()

    def close(self) -> None:
        """Finalize the file (called by the runner after SIGINT/SIGTERM)."""
        if self._log_times is not None:
            for timed in self._log_times.drain():
                self._append(timed)
        self.writer.close()
        self.get_logger().info(f"wrote {self.count} messages on {len(self.writer.topics)} topics to {self.path}")


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of ``recorder_node``."""
    return run_node(RecorderNode, NAME, args, own_signals=True)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
