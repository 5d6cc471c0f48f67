"""rosbag2-compatible MCAP files: write (live or offline), read (also truncated files), repair.

What makes a file one that ``ros2 bag info/play`` (rosbag2's MCAP storage plugin, Jazzy), Foxglove
and the ``rosbags`` library accept (rosbag2's MCAP storage format):

* profile ``ros2``; one schema per message type, encoding ``ros2msg``, named ``pkg/msg/Type``, whose
  data is the full definition with dependencies (:mod:`tether_sim.interfaces`); channels with
  message encoding ``cdr`` and the metadata ``offered_qos_profiles`` (YAML, rosbag2 metadata
  version 9: policies as strings) and ``topic_type_hash`` (RIHS01);
* messages with ``log_time`` (received) and ``publish_time`` (sent), in nanoseconds;
* on closing, a ``rosbag2`` metadata record (``serialized_metadata``: the bag's metadata, version 9,
  ``ROS_DISTRO`` jazzy) and the summary section with a Statistics record and chunk indexes.

Data reach the disk in chunks (zstd-compressed). :meth:`BagWriter.flush` closes the open chunk and
flushes the file; the recorder calls it at least once a second, so a process killed with SIGKILL
loses at most that much: :func:`read_bag` streams such a truncated file up to its last complete
chunk and :func:`repair_bag` rewrites it into a complete file.

Offline bags (:func:`write_offline_bag`) serialize the plain message fields of
:mod:`tether_sim.messages` to CDR with the public serializer of the pinned ``rosbags`` library
(``Typestore.serialize_cdr``), on types registered from the very definitions the schemas carry
(:mod:`tether_sim.interfaces`; fields a plain message leaves out take their ROS defaults); so the
command line writes the same topics, types and frames as the live suite, without ROS or DDS. The
bytes equal rclpy's (``test/test_ros_conversions.py``). Reading decodes with mcap-ros2-support's
public ``DecoderFactory``. No ROS import here.
"""

from __future__ import annotations

import bisect
import math
import os
import struct
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from .interfaces import InterfaceDefinition, definition
from .messages import (
    TOPIC_BY_NAME,
    clock_message,
    diagnostics_message,
    load_status,
    stamp_ns,
    telemetry_messages,
    wind_message,
)
from .messages import Message as PlainMessage
from .telemetry import Telemetry

__all__ = [
    "DEFAULT_QOS",
    "BagError",
    "BagMessage",
    "BagSummary",
    "BagWriter",
    "RepairResult",
    "SimTimeLogTimes",
    "TimedMessage",
    "bag_summary",
    "decode",
    "header_stamp_ns",
    "qos_profile",
    "read_bag",
    "repair_bag",
    "serialize",
    "write_offline_bag",
]

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
LIBRARY = "tether_sim"
DEFAULT_CHUNK_SIZE = 1024 * 1024
_INFINITE = {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE as rosbag2 writes it


class BagError(RuntimeError):
    """A bag cannot be written, read or repaired; the message says why."""


def qos_profile(
    depth: int = 10,
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
) -> dict[str, Any]:
    """One offered QoS profile as rosbag2 (metadata version 9) writes it (policies as strings)."""
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


DEFAULT_QOS = qos_profile(depth=0)
"""What the suite's publishers offer (reliable, volatile, keep last), as the recorder sees it through
discovery, which does not carry the history depth (rosbag2 records depth 0 the same way)."""


def _dump_qos(profiles: Sequence[Mapping[str, Any]]) -> str:
    if not profiles:
        return ""
    return yaml.safe_dump([dict(p) for p in profiles], default_flow_style=False, sort_keys=False).strip()


@dataclass
class _Topic:
    name: str
    type: str
    channel_id: int
    schema_id: int
    qos: list[dict[str, Any]]
    type_hash: str
    count: int = 0


# --------------------------------------------------------------------------------------------
# Serialization (rosbags' public typestore, built from the shipped definitions)
# --------------------------------------------------------------------------------------------

_NUMPY_TYPES = {
    "bool": np.bool_, "byte": np.uint8, "char": np.uint8, "octet": np.uint8,
    "int8": np.int8, "uint8": np.uint8, "int16": np.int16, "uint16": np.uint16,
    "int32": np.int32, "uint32": np.uint32, "int64": np.int64, "uint64": np.uint64,
    "float32": np.float32, "float64": np.float64,
}


class _Serializer:
    """Plain messages -> CDR (little endian, with the 4-byte encapsulation header) via rosbags."""

    def __init__(self) -> None:
        self._store = get_typestore(Stores.EMPTY)

    def _fields(self, type_name: str) -> list[tuple[str, Any]]:
        if type_name not in self._store.fielddefs:
            self._store.register(get_types_from_msg(definition(type_name).text, type_name))
        return self._store.fielddefs[type_name][1]

    def _build(self, type_name: str, fields: Mapping[str, Any] | None) -> Any:
        given = dict(fields or {})
        values = {}
        for name, desc in self._fields(type_name):
            values[name] = self._value(desc, given.pop(name, None), f"{type_name}.{name}")
        if given:
            raise BagError(f"{type_name} has no field {', '.join(sorted(given))}")
        return self._store.types[type_name](**values)

    def _value(self, desc: Any, value: Any, where: str) -> Any:
        kind, detail = desc
        if kind == Nodetype.BASE:
            if value is not None:
                return value
            return "" if detail[0] == "string" else (False if detail[0] == "bool" else 0)
        if kind == Nodetype.NAME:
            return self._build(detail, value)
        item, length = detail if kind == Nodetype.ARRAY else (detail[0], None)
        items = [] if value is None else list(value)
        if length is not None and value is None:
            items = [None] * length
        if length is not None and len(items) != length:
            raise BagError(f"{where}: {len(items)} values, expected {length}")
        if item[0] == Nodetype.BASE and item[1][0] != "string":
            zero = False if item[1][0] == "bool" else 0
            return np.asarray([zero if v is None else v for v in items], dtype=_NUMPY_TYPES[item[1][0]])
        return [self._value(item, v, where) for v in items]

    def __call__(self, message: PlainMessage) -> bytes:
        type_name, fields = message
        return bytes(self._store.serialize_cdr(self._build(type_name, fields), type_name, little_endian=True))


serialize = _Serializer()
"""``serialize((type_name, fields))`` -> the CDR bytes of a plain message of :mod:`tether_sim.messages`."""


class BagWriter:
    """Write a rosbag2-compatible MCAP file (see the module docstring). Use as a context manager.

    ``chunk_size`` (bytes): a chunk is closed when it grows past this, and at every :meth:`flush`
    (the recorder flushes on a timer). ``compression``: 'zstd' (default), 'lz4' or 'none'.
    Topics are registered with :meth:`add_topic` (or on the first :meth:`write` of a plain message).

    ``atomic``: the data go to ``<path>.partial``, renamed to ``path`` by :meth:`close`; leaving the
    ``with`` block on an exception (or :meth:`abort`) deletes it, so ``path`` is either a complete bag
    or absent (offline bags). Without it (the recorder) the file is ``path`` from the start, so a
    killed process leaves a truncated file that :func:`repair_bag` completes.
    """

    def __init__(self, path: str | os.PathLike[str], chunk_size: int = DEFAULT_CHUNK_SIZE, compression: str = "zstd",
                 atomic: bool = False):
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in kinds:
            raise BagError(f"compression {compression!r}: expected one of {', '.join(kinds)}")
        self.path = Path(path)
        self._file = self.path.with_name(self.path.name + ".partial") if atomic else self.path
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream: IO[bytes] = open(self._file, "wb")
        except OSError as exc:
            raise BagError(f"cannot write {self.path}: {exc.strerror} ({exc.filename})") from None
        self._writer = McapWriter(self._stream, chunk_size=int(chunk_size), compression=kinds[compression])
        self._writer.start(profile="ros2", library=LIBRARY)
        self._schemas: dict[str, int] = {}
        self._topics: dict[str, _Topic] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._closed = False

    # -- registration -----------------------------------------------------------------------
    def add_topic(
        self,
        topic: str,
        type_name: str,
        qos_profiles: Sequence[Mapping[str, Any]] | None = None,
        interface: InterfaceDefinition | None = None,
    ) -> None:
        """Register ``topic`` (absolute name) of ``type_name`` with its offered QoS profiles (default: the suite's)."""
        if topic in self._topics:
            if self._topics[topic].type != type_name:
                raise BagError(f"topic {topic} is already recorded as {self._topics[topic].type}, not {type_name}")
            return
        found = interface if interface is not None else definition(type_name)
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(type_name, "ros2msg", found.text.encode())
        profiles = [dict(p) for p in (qos_profiles if qos_profiles is not None else [DEFAULT_QOS])]
        metadata = {"offered_qos_profiles": _dump_qos(profiles)}
        if found.type_hash:
            metadata["topic_type_hash"] = found.type_hash
        channel_id = self._writer.register_channel(topic, "cdr", self._schemas[type_name], metadata)
        self._topics[topic] = _Topic(topic, type_name, channel_id, self._schemas[type_name], profiles, found.type_hash)

    @property
    def topics(self) -> dict[str, str]:
        """Registered topics and their types."""
        return {name: t.type for name, t in self._topics.items()}

    # -- writing ----------------------------------------------------------------------------
    def write_serialized(
        self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None, sequence: int = 0
    ) -> None:
        """Append one CDR-serialized message of a registered ``topic``.

        Times in ns, each in [0, 2**64) (MCAP's uint64); outside that a :class:`BagError` names it.
        """
        entry = self._topics.get(topic)
        if entry is None:
            raise BagError(f"topic {topic} is not registered (add_topic first)")
        log_time_ns = int(log_time_ns)
        publish = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        for name, value in (("log time", log_time_ns), ("publish time", publish)):
            if not 0 <= value < 1 << 64:
                raise BagError(f"{topic}: {name} {value * 1e-9:.9g} s is outside an MCAP time "
                               "(unsigned nanoseconds from 0)")
        self._writer.add_message(entry.channel_id, log_time_ns, bytes(data), publish, sequence)
        entry.count += 1
        self._start_ns = log_time_ns if self._start_ns is None else min(self._start_ns, log_time_ns)
        self._end_ns = max(self._end_ns, log_time_ns)

    def serialize(self, message: PlainMessage) -> bytes:
        """CDR bytes of a plain message ``(type, fields)`` (see :func:`serialize`)."""
        return serialize(message)

    def write(self, topic: str, message: PlainMessage, log_time_ns: int, publish_time_ns: int | None = None) -> None:
        """Serialize and append a plain message; registers ``topic`` with the default QoS if new."""
        if topic not in self._topics:
            self.add_topic(topic, message[0])
        self.write_serialized(topic, self.serialize(message), log_time_ns, publish_time_ns)

    def flush(self) -> None:
        """Close the open chunk and push everything to the operating system (survives a SIGKILL)."""
        if not self._closed:
            self._writer.flush()

    @property
    def message_count(self) -> int:
        return sum(t.count for t in self._topics.values())

    def _serialized_metadata(self) -> str:
        start = self._start_ns or 0
        duration = max(0, self._end_ns - start)
        count = self.message_count
        info = {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.count,
                }
                for t in self._topics.values()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.path.name],
            "files": [
                {
                    "path": self.path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": count,
                }
            ],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }
        return yaml.safe_dump(info, default_flow_style=False, sort_keys=False)

    def close(self) -> None:
        """Finish the file: the rosbag2 metadata record, the summary (statistics, indexes), the footer."""
        if self._closed:
            return
        self._writer.add_metadata("rosbag2", {"serialized_metadata": self._serialized_metadata(),
                                              "ROS_DISTRO": ROS_DISTRO})
        self._writer.finish()
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        self._closed = True
        if self._file != self.path:
            try:
                os.replace(self._file, self.path)
            except OSError as exc:
                self._file.unlink(missing_ok=True)
                raise BagError(f"cannot write {self.path}: {exc.strerror}") from None

    def abort(self) -> None:
        """Stop without finishing: an atomic writer deletes its partial file; otherwise the file stays as written."""
        if self._closed:
            return
        self._closed = True
        self._stream.close()
        if self._file != self.path:
            self._file.unlink(missing_ok=True)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *exc: object) -> None:
        if exc_type is not None and self._file != self.path:
            self.abort()
        else:
            self.close()


# --------------------------------------------------------------------------------------------
# Log times in simulation time (the recorder with use_sim_time)
# --------------------------------------------------------------------------------------------

_STAMP_FIRST = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
_stamp_first: dict[str, bool] = {}


def header_stamp_ns(type_name: str, data: bytes) -> int | None:
    """The stamp (ns) a message carries first, read from its CDR bytes; None if it carries none.

    A type whose first field is a std_msgs/Header (its ``stamp``) or a builtin_interfaces/Time (as
    rosgraph_msgs/Clock's ``clock``) has that time right after the 4-byte encapsulation header: int32
    sec, uint32 nanosec in the stream's byte order (plain CDR, little or big endian, as every ROS 2
    Jazzy RMW writes by default). None for other types (std_msgs/Float64MultiArray), for types
    without a shipped definition, for other encapsulations and for a negative time.
    """
    first = _stamp_first.get(type_name)
    if first is None:
        try:
            fields = serialize._fields(type_name)
        except Exception:  # no definition (InterfaceNotFoundError) or one rosbags cannot parse
            fields = []
        first = bool(fields) and fields[0][1][0] == Nodetype.NAME and fields[0][1][1] in _STAMP_FIRST
        _stamp_first[type_name] = first
    if not first or len(data) < 12 or data[0] != 0 or data[1] not in (0, 1):
        return None
    sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    value = sec * 1_000_000_000 + nanosec
    return value if value >= 0 else None


@dataclass(frozen=True)
class TimedMessage:
    """A message with the log time it is to be written with (ns); ``publish_time_ns``: its source time."""

    topic: str
    type: str
    data: bytes
    log_time_ns: int
    publish_time_ns: int


class SimTimeLogTimes:
    """Each message's log time in simulation time: the time it belongs to, not when it was heard.

    The rule (the recorder in simulation time, ``use_sim_time:=true``):

    * a message that carries a stamp first (:func:`header_stamp_ns`: every stamped type of the
      suite, and ``/clock``) is logged at its stamp;
    * any other (``/tether/tension``, std_msgs/Float64MultiArray; a std_msgs/Float64 on
      ``/winch/command``) at the simulation time current when it was published: the stamp of the
      last ``clock_topic`` message whose source timestamp (the publisher's wall clock, set by DDS at
      ``publish``) is not after the message's own; 0 if it was published before the first one (ROS
      time before any /clock).

    Why this gives a headerless output of the simulator the stamp of its step: in fast mode
    aerostat_node announces /clock t_k, publishes every output of step k (stamped t_k), then
    announces t_k+1, all from one thread (``StreamedSimulation.pump``), so the source timestamps of
    step k's messages lie between those of /clock t_k and t_k+1. It needs one /clock publisher and
    the publishers' source timestamps on one wall clock (one host, as the node suite).

    DDS delivers each topic in order (reliable) but not the topics in step with each other: a
    headerless message waits here until a /clock published after it has arrived (by then every
    earlier one has too), or until :meth:`drain`. Bounds (wall time, by source timestamps): a
    message still waiting ``history_s`` after a newer message of any topic was published (no /clock
    coming: its publisher stopped, or none runs) is written at the last /clock known before it, and
    /clock messages ``history_s`` older than the newest are forgotten (in batches, once twice that
    old; a headerless message older than those takes the oldest kept); either is counted in
    :attr:`late`.
    """

    def __init__(self, clock_topic: str = "/clock", history_s: float = 60.0) -> None:
        self.clock_topic = clock_topic
        self._history_ns = round(history_s * 1e9)
        self._sources: list[int] = []  # source timestamps of the /clock messages heard, ascending
        self._stamps: list[int] = []  # their stamps
        self._forgotten = False
        self._waiting: list[tuple[int, str, str, bytes]] = []  # (source ns, topic, type, data), ascending source
        self._newest_ns = 0  # the newest source timestamp of any message
        self.late = 0

    def add(self, topic: str, type_name: str, data: bytes, source_ns: int) -> list[TimedMessage]:
        """One message as heard: the messages now ready to write (it, and those a new /clock releases)."""
        self._newest_ns = max(self._newest_ns, source_ns)
        ready = self._overdue()
        stamp = header_stamp_ns(type_name, data)
        if stamp is not None:
            ready.append(TimedMessage(topic, type_name, data, stamp, source_ns))
            if topic == self.clock_topic:
                self._remember(source_ns, stamp)
                ready += self._release(lambda source: source < self._sources[-1])
            return ready
        if self._sources and source_ns < self._sources[-1]:
            ready.append(TimedMessage(topic, type_name, data, self._clock_at(source_ns), source_ns))
            return ready
        bisect.insort(self._waiting, (source_ns, topic, type_name, data), key=lambda w: w[0])
        return ready

    def _overdue(self) -> list[TimedMessage]:
        if not self._waiting or self._waiting[0][0] >= self._newest_ns - self._history_ns:
            return []
        late = self.late
        released = self._release(lambda source: source < self._newest_ns - self._history_ns)
        self.late = late + len(released)  # each once (_clock_at may have counted one already)
        return released

    def drain(self) -> list[TimedMessage]:
        """Every waiting message, at the last /clock known before it (when the recording ends)."""
        return self._release(lambda source: True)

    @property
    def waiting(self) -> int:
        """Headerless messages held until a later /clock arrives."""
        return len(self._waiting)

    def _remember(self, source_ns: int, stamp_ns: int) -> None:
        if self._sources and source_ns < self._sources[-1]:
            index = bisect.bisect_right(self._sources, source_ns)
            self._sources.insert(index, source_ns)
            self._stamps.insert(index, stamp_ns)
        else:
            self._sources.append(source_ns)
            self._stamps.append(stamp_ns)
        if len(self._sources) > 1024 and self._sources[0] < self._sources[-1] - 2 * self._history_ns:
            cut = bisect.bisect_left(self._sources, self._sources[-1] - self._history_ns)
            del self._sources[:cut], self._stamps[:cut]
            self._forgotten = True

    def _release(self, due: Callable[[int], bool]) -> list[TimedMessage]:
        count = 0
        while count < len(self._waiting) and due(self._waiting[count][0]):
            count += 1
        released, self._waiting = self._waiting[:count], self._waiting[count:]
        return [TimedMessage(topic, type_name, data, self._clock_at(source), source)
                for source, topic, type_name, data in released]

    def _clock_at(self, source_ns: int) -> int:
        index = bisect.bisect_right(self._sources, source_ns) - 1
        if index >= 0:
            return self._stamps[index]
        if self._forgotten:
            self.late += 1
            return self._stamps[0]
        return 0


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag: topic, type, times (ns) and CDR bytes."""

    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    sequence: int = 0


@dataclass
class _Stream:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: list[Metadata] = field(default_factory=list)
    truncated: bool = False
    complete: bool = False
    error: str = ""


def _records(path: Path, state: _Stream) -> Iterator[Message]:
    try:
        stream = open(path, "rb")
    except OSError as exc:
        raise BagError(f"cannot read {path}: {exc.strerror}") from None
    with stream:
        reader = StreamReader(stream, validate_crcs=True, record_size_limit=1 << 30)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    state.schemas[record.id] = record
                elif isinstance(record, Channel):
                    state.channels[record.id] = record
                elif isinstance(record, Message):
                    yield record
                elif isinstance(record, Metadata):
                    state.metadata.append(record)
            state.complete = True
        except Exception as exc:  # a cut tail: McapError/EndOfFile, or zstd/lz4/struct errors of a cut chunk
            state.truncated = True
            state.error = f"{type(exc).__name__}: {exc}"


def read_bag(
    path: str | os.PathLike[str], topics: Iterable[str] | None = None, log_time_order: bool = False
) -> Iterator[BagMessage]:
    """Stream the messages of an MCAP file, in file order or (``log_time_order``) by log time.

    File order is log-time order for offline bags; a recorder in simulation time writes each message
    as it arrives with its stamp as log time, so its file order is arrival order (``/wind`` runs
    ahead of the simulator; see :class:`SimTimeLogTimes`). ``log_time_order`` reads a complete
    file through its chunk indexes (mcap's indexed reader, a merge of overlapping chunks, ties in
    file order); a file cut short has no index and is read in file order. Works on a truncated file
    (a recorder killed with SIGKILL): it yields every message up to the last complete chunk and stops
    there. ``topics`` limits the output to those topic names.
    """
    wanted = None if topics is None else set(topics)
    if log_time_order:
        indexed = _indexed_messages(Path(path), wanted)
        if indexed is not None:
            yield from indexed
            return
    state = _Stream()
    for record in _records(Path(path), state):
        channel = state.channels.get(record.channel_id)
        if channel is None:
            continue
        if wanted is not None and channel.topic not in wanted:
            continue
        schema = state.schemas.get(channel.schema_id)
        yield BagMessage(
            channel.topic,
            schema.name if schema else "",
            record.log_time,
            record.publish_time,
            bytes(record.data),
            record.sequence,
        )


def _indexed_messages(path: Path, wanted: set[str] | None) -> Iterator[BagMessage] | None:
    """The messages of a complete file in log-time order (its chunk indexes), or None without a summary."""
    try:
        stream = open(path, "rb")
    except OSError as exc:
        raise BagError(f"cannot read {path}: {exc.strerror}") from None
    try:
        reader = make_reader(stream)
        summary = reader.get_summary()
    except Exception:  # no footer or summary: a file cut short
        stream.close()
        return None
    if summary is None or not summary.chunk_indexes:
        stream.close()
        return None

    def messages() -> Iterator[BagMessage]:
        with stream:
            for schema, channel, record in reader.iter_messages(
                    None if wanted is None else sorted(wanted), log_time_order=True):
                yield BagMessage(channel.topic, schema.name if schema else "", record.log_time,
                                 record.publish_time, bytes(record.data), record.sequence)

    return messages()


@dataclass(frozen=True)
class BagSummary:
    """What a bag holds: per-topic types, counts, first/last log times; whether it was cut short."""

    path: Path
    topics: dict[str, str]  # topic -> type
    counts: dict[str, int]
    start_ns: int
    end_ns: int
    complete: bool  # the file ends with a footer (it was closed properly)
    truncated: bool  # the stream ended inside a record (killed while writing)
    channel_metadata: dict[str, dict[str, str]]
    profile: str = "ros2"
    bytes: int = 0

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) * 1e-9


def bag_summary(path: str | os.PathLike[str]) -> BagSummary:
    """Scan a bag (streaming; works on truncated files) and summarize it."""
    path = Path(path)
    state = _Stream()
    counts: dict[int, int] = {}
    start, end = None, 0
    for record in _records(path, state):
        counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
        start = record.log_time if start is None else min(start, record.log_time)
        end = max(end, record.log_time)
    topics, per_topic, meta = {}, {}, {}
    for channel_id, channel in state.channels.items():
        schema = state.schemas.get(channel.schema_id)
        topics[channel.topic] = schema.name if schema else ""
        per_topic[channel.topic] = counts.get(channel_id, 0)
        meta[channel.topic] = dict(channel.metadata)
    return BagSummary(
        path=path,
        topics=topics,
        counts=per_topic,
        start_ns=start or 0,
        end_ns=end,
        complete=state.complete,
        truncated=state.truncated,
        channel_metadata=meta,
        bytes=path.stat().st_size,
    )


class _Decoders:
    """CDR -> message objects (attribute access, like rclpy's) from each bag type's definition."""

    def __init__(self) -> None:
        self._factory = DecoderFactory()
        self._schemas: dict[str, Schema] = {}

    def __call__(self, type_name: str, data: bytes, schema_text: str | None = None) -> Any:
        schema = self._schemas.get(type_name)
        if schema is None:
            text = schema_text if schema_text is not None else definition(type_name).text
            schema = Schema(id=len(self._schemas) + 1, name=type_name, encoding="ros2msg", data=text.encode())
            self._schemas[type_name] = schema
        decoder = self._factory.decoder_for("cdr", schema)
        assert decoder is not None
        return decoder(data)


decode = _Decoders()
"""``decode(type_name, cdr_bytes)`` -> a message object with attribute access (for tests and tools)."""


# --------------------------------------------------------------------------------------------
# Repair
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RepairResult:
    """Outcome of :func:`repair_bag`."""

    source: Path
    output: Path
    messages: int
    topics: dict[str, int]
    was_complete: bool  # the source already ended with a footer
    last_log_time_ns: int  # the last message kept
    source_bytes: int
    output_bytes: int
    error: str  # why the source's stream ended early ('' if complete)


def repair_bag(
    source: str | os.PathLike[str], output: str | os.PathLike[str] | None = None
) -> RepairResult:
    """Rewrite a truncated (or complete) MCAP file into a complete one: every readable message kept.

    Schemas, channels (with their QoS and type-hash metadata) and messages are copied in order; a
    new summary, statistics and rosbag2 metadata record are written. ``output`` defaults to
    ``source`` itself (written to a temporary file next to it, then renamed over it).
    """
    source = Path(source)
    target = source if output is None else Path(output)
    temporary = target.with_name(target.name + ".repair-tmp")
    state = _Stream()
    written = 0
    last = 0
    per_topic: dict[str, int] = {}
    schema_texts: dict[int, InterfaceDefinition] = {}
    try:
        with BagWriter(temporary) as writer:
            for record in _records(source, state):
                channel = state.channels.get(record.channel_id)
                if channel is None:
                    continue
                if channel.topic not in writer.topics:
                    schema = state.schemas.get(channel.schema_id)
                    if schema is None:
                        raise BagError(f"{source}: channel {channel.topic} has no schema")
                    if schema.id not in schema_texts:
                        schema_texts[schema.id] = InterfaceDefinition(
                            schema.name, schema.data.decode(), channel.metadata.get("topic_type_hash", "")
                        )
                    profiles_text = channel.metadata.get("offered_qos_profiles", "")
                    profiles = yaml.safe_load(profiles_text) if profiles_text else []
                    writer.add_topic(channel.topic, schema.name, profiles or [], schema_texts[schema.id])
                writer.write_serialized(channel.topic, record.data, record.log_time, record.publish_time,
                                        record.sequence)
                written += 1
                per_topic[channel.topic] = per_topic.get(channel.topic, 0) + 1
                last = max(last, record.log_time)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    source_bytes = source.stat().st_size
    os.replace(temporary, target)
    return RepairResult(
        source=source,
        output=target,
        messages=written,
        topics=per_topic,
        was_complete=state.complete,
        last_log_time_ns=last,
        source_bytes=source_bytes,
        output_bytes=target.stat().st_size,
        error=state.error,
    )


# --------------------------------------------------------------------------------------------
# Offline bags
# --------------------------------------------------------------------------------------------


def write_offline_bag(
    path: str | os.PathLike[str],
    telemetry: Iterable[Telemetry],
    *,
    breaking_load: float | None = None,
    dt: float = 0.05,
    output_rate: float = 20.0,
    shape_rate: float = 5.0,
    diagnostics_rate: float = 1.0,
    start_ns: int = 0,
    progress: Callable[[float], None] | None = None,
) -> BagSummary:
    """Write the live suite's topics for a run computed offline (no ROS, no DDS).

    ``telemetry``: the simulator's :class:`Telemetry` at every step (time 0 first, steps of
    ``dt`` s, e.g. from ``CoupledSystem.telemetry()`` after each ``step()``). Written, as the suite
    in fast mode publishes them (same topics, types, frames; stamped with simulation time
    ``start_ns + t``, log and publish time equal to the stamp):

    * ``/clock`` at every step; ``/wind`` (the wind at the anchor, ``Telemetry.wind_at_anchor_mps``:
      what the gust node would publish) at every step;
    * ``/aerostat/pose``, ``/aerostat/twist``, ``/aerostat/odom``, ``/tether/load``,
      ``/winch/load``, ``/tether/tension`` at ``output_rate`` Hz, ``/tether/shape`` at ``shape_rate``
      Hz (each as every n-th step, n = round(1 / (rate dt)), at least 1);
    * ``/diagnostics`` (the tether-load status against ``breaking_load`` N) at ``diagnostics_rate``
      Hz, and at every step while the load exceeds it; none if ``breaking_load`` is None.

    ``progress`` (optional) is called with the simulated time in seconds after each step.
    Returns the :func:`bag_summary` of the finished file.

    A time before 0 (``start_ns + t < 0``: an MCAP time is unsigned) raises :class:`BagError`
    naming it, as does a file that cannot be written. The file is written atomically
    (:class:`BagWriter` ``atomic``): on any failure, also one raised by ``telemetry`` itself (which
    then propagates unchanged), ``path`` is not written, never left half-written.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt = {dt!r} s: expected a positive finite step")

    def every(rate: float, name: str) -> int:
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f"{name} = {rate!r} Hz: expected a positive rate")
        return max(1, round(1.0 / (rate * dt)))

    output_every = every(output_rate, "output_rate")
    shape_every = every(shape_rate, "shape_rate")
    diagnostics_every = every(diagnostics_rate, "diagnostics_rate")
    try:
        with BagWriter(path, atomic=True) as writer:
            _write_offline_messages(writer, telemetry, breaking_load, dt, output_every, shape_every,
                                    diagnostics_every, start_ns, progress)
    except BagError as exc:
        reason = str(exc)
        raise BagError(reason if reason.startswith("cannot write") else f"cannot write {path}: {reason}") from None
    except OSError as exc:  # the disk (full, gone): the reason; the partial file is gone
        raise BagError(f"cannot write {path}: {exc.strerror or exc}") from None
    return bag_summary(path)


def _write_offline_messages(writer: BagWriter, telemetry: Iterable[Telemetry], breaking_load: float | None,
                            dt: float, output_every: int, shape_every: int, diagnostics_every: int, start_ns: int,
                            progress: Callable[[float], None] | None) -> None:
    """The messages of :func:`write_offline_bag`, step by step."""
    main_topics = [n for n in TOPIC_BY_NAME if n.startswith(("aerostat/", "tether/", "winch/")) and n != "tether/shape"]
    for tel in telemetry:
        step = round(tel.time_s / dt)
        t_ns = stamp_ns(tel.time_s, start_ns)
        if t_ns < 0:
            raise BagError(f"a step at t = {tel.time_s:.9g} s is before the bag's time 0 (an MCAP time is "
                           "unsigned nanoseconds)")
        writer.write("/clock", clock_message(t_ns), t_ns)
        writer.write("/wind", wind_message(t_ns, *tel.wind_at_anchor_mps), t_ns)
        wanted = []
        if step % output_every == 0:
            wanted += main_topics
        if step % shape_every == 0:
            wanted.append("tether/shape")
        for name, message in telemetry_messages(tel, t_ns, wanted).items():
            writer.write("/" + name, message, t_ns)
        if breaking_load is not None:
            status = load_status(tel, breaking_load)
            if step % diagnostics_every == 0 or status.level >= 2:
                writer.write("/diagnostics", diagnostics_message(t_ns, [status]), t_ns)
        if progress is not None:
            progress(tel.time_s)
