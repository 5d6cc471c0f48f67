"""Every study command's ``--bag``, read back by two independent readers (rosbags and mcap).

For each of ``discrete`` (whose run starts with a lead-in at negative times), ``turbulence`` and
``winch``, a short run's bag is read by rosbags' AnyReader (its own CDR decoder and Jazzy typestore)
and by the mcap library (file order and the summary's statistics). Checked against the documented
rules (``tether_sim.bag.write_offline_bag``, the command's --bag help), not against another output
of the same code path:

* message counts from the duration, ``sim.dt`` and the documented rates (/clock and /wind every
  step; the main topics at 20 Hz, /tether/shape at 5 Hz, /diagnostics at 1 Hz: every
  round(1 / (rate dt)) steps);
* log time == header stamp on every stamped message, /clock == log time, and /tether/tension at
  the log times of the /aerostat/pose of the same steps;
* the first time is 0 and the last is the duration; the file is in log-time order; /clock advances
  by exactly one step;
* the states in the bag are the ones timeseries.csv holds at the same time (so the stamps name the
  right steps: a bag shifted by the discrete lead-in would fail).

A bag that cannot be written: exit 1, one line, and no file left behind.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from tether_sim.params import load_params

DT = load_params().sim.dt
DURATION = 3.0  # s: 31 steps at sim.dt 0.1, every topic at least once past its first step
MAIN = ["/aerostat/pose", "/aerostat/twist", "/aerostat/odom", "/tether/load", "/winch/load", "/winch/state",
        "/tether/tension"]


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "tether_sim.cli", *args], capture_output=True, text=True,
                          timeout=300, check=False)


def _study(command: str, tmp: Path) -> tuple[list[str], Path, Path]:
    """The command line of a short run of ``command`` with --bag, its bag and its output directory."""
    out, bag = tmp / command, tmp / f"{command}.mcap"
    args = [command, "--duration", f"{DURATION:g}", "--out", str(out), "--bag", str(bag)]
    if command == "turbulence":
        args += ["--sigma", "2.5"]
    if command == "winch":
        profile = tmp / "profile.csv"
        profile.write_text("t_s,speed_mps\n0,-1.0\n2,-1.0\n2.1,0\n")
        args += ["--profile", str(profile)]
    return args, bag, out


def _every(rate_hz: float) -> int:
    return max(1, round(1.0 / (rate_hz * DT)))


def _expected_counts(steps: int) -> dict[str, int]:
    """Steps 0 .. steps-1; a topic at every n-th step from step 0 has ceil(steps / n) messages."""
    counts = {"/clock": steps, "/wind": steps, "/tether/shape": -(-steps // _every(5.0)),
              "/diagnostics": -(-steps // _every(1.0))}
    counts.update({topic: -(-steps // _every(20.0)) for topic in MAIN})
    return counts


def _stamp_ns(msg) -> int | None:
    stamp = msg.header.stamp if hasattr(msg, "header") else getattr(msg, "clock", None)
    return None if stamp is None else stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.mark.parametrize("command", ["discrete", "turbulence", "winch"])
def test_study_bag_reads_with_rosbags_and_mcap(tmp_path, command):
    args, bag, out = _study(command, tmp_path)
    result = _cli(*args)
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    steps = round(DURATION / DT) + 1
    expected = _expected_counts(steps)
    if command == "discrete":
        # the reference gust's run starts before 0 (so the whole tether meets the gust): the case that crashed
        assert summary["lead_in_start_s"] < -DT
        bag_line = next(line for line in result.stdout.splitlines() if line.startswith("bag "))
        assert f"lead_in_left_out_s {-summary['lead_in_start_s']:.6g}" in bag_line

    # rosbags: its own decoder; every message deserialized
    by_topic: dict[str, list[tuple[int, object]]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, log_time, raw in reader.messages():
            by_topic.setdefault(connection.topic, []).append((log_time, reader.deserialize(raw, connection.msgtype)))
    assert {topic: len(messages) for topic, messages in by_topic.items()} == expected
    for topic, messages in by_topic.items():
        for log_time, msg in messages:
            stamp = _stamp_ns(msg)
            if topic == "/tether/tension":
                assert stamp is None  # headerless: timed by its step's pose below
            else:
                assert stamp == log_time, topic
    step_ns = round(DT * 1e9)
    clocks = [log_time for log_time, _ in by_topic["/clock"]]
    assert clocks == [k * step_ns for k in range(steps)]  # from 0, one step apart, to the duration
    assert clocks[-1] == round(DURATION * 1e9)
    assert [t for t, _ in by_topic["/tether/tension"]] == [t for t, _ in by_topic["/aerostat/pose"]]

    # the states are the run's at those times: pose against timeseries.csv (10 significant digits: rel 1e-9)
    with open(out / "timeseries.csv", newline="") as stream:
        rows = {round(float(row["t_s"]) / DT): row for row in csv.DictReader(stream)}
    for log_time, pose in by_topic["/aerostat/pose"]:
        row = rows[round(log_time / step_ns)]
        assert pose.pose.position.x == pytest.approx(float(row["x_m"]), rel=1e-9, abs=1e-9)
        assert pose.pose.position.z == pytest.approx(float(row["z_m"]), rel=1e-9)
    for (_, tension), (_, load) in zip(by_topic["/tether/tension"], by_topic["/tether/load"], strict=True):
        assert tension.data[-1] == pytest.approx(float(rows[round(_stamp_ns(load) / step_ns)]["tension_top_N"]),
                                                 rel=1e-9)

    # mcap: file order is log-time order, and the summary's statistics say the same
    with open(bag, "rb") as stream:
        reader = make_reader(stream)
        in_file = [(channel.topic, message.log_time, message.publish_time)
                   for _, channel, message in reader.iter_messages(log_time_order=False)]
        statistics = reader.get_summary().statistics
    times = [t for _, t, _ in in_file]
    assert times == sorted(times) and times[0] == 0
    assert all(publish == log for _, log, publish in in_file)
    assert Counter(topic for topic, _, _ in in_file) == Counter(expected)
    assert statistics.message_count == sum(expected.values())
    assert (statistics.message_start_time, statistics.message_end_time) == (0, round(DURATION * 1e9))


def test_a_bag_that_cannot_be_written_fails_with_one_line_and_leaves_nothing(tmp_path):
    blocker = tmp_path / "taken"
    blocker.mkdir()  # the bag's name is a directory: the rename at the end fails
    out = tmp_path / "discrete"
    result = _cli("discrete", "--duration", "1", "--out", str(out), "--bag", str(blocker))
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tether-sim: error: --bag: cannot write")
    assert str(blocker) in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["discrete", "taken"]  # no .partial left
    assert not any(blocker.iterdir())
