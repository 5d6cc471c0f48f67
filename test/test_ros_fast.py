"""Fast mode and the recorder across real processes: reproducibility, offline vs recorded, SIGKILL.

* fast mode is reproducible: two runs with the same parameters and seed record the same messages
  at the same log times, and the log time is each message's stamp (/tether/tension: its step's);
* a bag written offline by the core and one recorded from the nodes for the same scenario agree
  once aligned in time (same topics and types; peak tension within 1 %, tension series within 2 %
  RMS of its variation);
* a recorder killed with SIGKILL loses at most about one second; bag-repair completes its file and
  rosbags then reads every message;
* an invalid parameter at start: one line naming it, exit status 2.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from ros_harness import listening, ros_graph, wait_until

from tether_sim.bag import bag_summary, decode, read_bag, write_offline_bag
from tether_sim.messages import TOPICS
from tether_sim.params import load_params
from tether_sim.system import CoupledSystem, solve_trim
from tether_sim.wind import MeanWind


@pytest.fixture(scope="module")
def graph():
    with ros_graph() as g:
        yield g


def run_fast(graph, name: str, duration: float, gust_args=(), aerostat_args=()) -> Path:
    """The suite in fast mode, recorded; returns the finished bag."""
    bag = graph.workdir / f"{name}.mcap"
    # the topic table's topics, subscribed from the start (aerostat_node waits for them): the winch's
    # /winch/state and /winch/joint_states are not in the offline bags (Telemetry has no winch state) and
    # a recorder that discovers them later would start them at different steps in two runs
    topics = "[" + ",".join(f"'{info.topic}'" for info in TOPICS) + "]"
    recorder = graph.start("recorder_node", "-p", f"output:={bag}", "-p", "use_sim_time:=true", "-p",
                           f"topics:={topics}")
    gust = graph.start("gust_node", "-p", "use_sim_time:=true", "-p", "wait_for_subscribers:=2", *gust_args)
    aerostat = graph.start("aerostat_node", "-p", "mode:=fast", "-p", f"duration:={duration}",
                           "-p", "wait_for_subscribers:=1", *aerostat_args)
    try:
        assert aerostat.popen.wait(timeout=120) == 0, aerostat.text()
    finally:
        gust.stop(signal.SIGINT)
        assert recorder.stop(signal.SIGTERM) == 0, recorder.text()
    return bag


def decoded(bag: Path, topic: str, until_s: float | None = None) -> list:
    out = []
    for m in read_bag(bag, [topic]):
        msg = decode(m.type, m.data)
        if until_s is not None and hasattr(msg, "header"):
            if msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9 > until_s + 1e-9:
                continue
        out.append(msg)
    return out


def tension_series(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """(times, tension at the hull) from /tether/tension, timed by /aerostat/pose stamps of the same steps."""
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in decoded(bag, "/aerostat/pose")]
    tensions = [float(m.data[-1]) for m in decoded(bag, "/tether/tension")]
    peaks = [float(np.max(m.data)) for m in decoded(bag, "/tether/tension")]
    assert len(stamps) == len(tensions)
    return np.array(stamps), np.array(tensions), np.array(peaks)


def _without_repeats(messages: list) -> list:
    return [m for i, m in enumerate(messages) if i == 0 or m != messages[i - 1]]


def timed(bag: Path) -> dict[str, list[tuple[int, int | None]]]:
    """Per topic, (log time, header or /clock stamp; None without one) of every message in log-time
    order, as rosbags (an independent reader and CDR decoder) reads them."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    out: dict[str, list[tuple[int, int | None]]] = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, log_time, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            stamp = msg.header.stamp if hasattr(msg, "header") else getattr(msg, "clock", None)
            out.setdefault(connection.topic, []).append(
                (log_time, None if stamp is None else stamp.sec * 1_000_000_000 + stamp.nanosec))
    return out


def check_log_times_are_stamps(bag: Path) -> None:
    """Log time == stamp on every stamped message; /tether/tension (no header) at the stamps of the
    /aerostat/pose of the same steps (the n-th of each: both go out at every output step)."""
    messages = timed(bag)
    for topic, items in messages.items():
        if topic != "/tether/tension":
            assert all(log == stamp for log, stamp in items), (topic, [i for i in items if i[0] != i[1]][:3])
    poses = sorted(stamp for _, stamp in messages["/aerostat/pose"])
    tensions = [log for log, stamp in messages["/tether/tension"]]
    assert all(stamp is None for _, stamp in messages["/tether/tension"])
    assert sorted(tensions) == poses


def test_fast_mode_is_reproducible(graph):
    args = ("-p", "model:=turbulence", "-p", "turbulence.seed:=7")
    first = run_fast(graph, "turbulence_a", 8.0, gust_args=args)
    second = run_fast(graph, "turbulence_b", 8.0, gust_args=args)
    a, b = bag_summary(first), bag_summary(second)
    assert a.topics == b.topics
    for topic in a.topics:
        if topic == "/diagnostics":
            continue
        one, two = decoded(first, topic, until_s=8.0), decoded(second, topic, until_s=8.0)
        if topic == "/clock":
            # a simulator kept waiting for its wind (> 3 s of wall time, e.g. on a loaded machine)
            # announces the same clock again; a repeat carries no new time, so repeats are dropped
            one, two = _without_repeats(one), _without_repeats(two)
        assert len(one) == len(two) > 0, topic
        assert one == two, topic
    loads = [[s for s in m.status if s.name.endswith("tether load")] for m in decoded(first, "/diagnostics")]
    again = [[s for s in m.status if s.name.endswith("tether load")] for m in decoded(second, "/diagnostics")]
    assert loads == again
    wind = decoded(first, "/wind", until_s=8.0)
    assert len({round(m.vector.z, 9) for m in wind}) > 10  # turbulence, not a constant
    # the log times: each message's simulation time, so the same in both runs, however the recorder lagged
    for bag in (first, second):
        check_log_times_are_stamps(bag)
    times_a, times_b = timed(first), timed(second)
    end_ns = 8 * 1_000_000_000
    for topic in a.topics:
        one = [log for log, _ in times_a[topic] if log <= end_ns]  # /wind goes on up to the gust node's lead
        two = [log for log, _ in times_b[topic] if log <= end_ns]
        if topic == "/clock":
            one, two = _without_repeats(one), _without_repeats(two)
        assert len(one) == len(two) > 0 and one == two, topic


def test_suite_runs_give_the_same_log_times_and_a_summary_timed_by_stamps(graph):
    """``python -m tether_sim_ros.suite`` (``make run``) twice on the reference gust: the same log times
    on every topic, log time == stamp in each bag, and the summary's peak_tension_time_s is the
    stamp of the step whose /tether/tension holds the peak (rosbags: the log time of that message,
    and the pose stamp of the same step), the same in both runs."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    duration = 40.0  # s: the reference gust's peak at the hull comes at about 36 s
    runs = []
    for name in ("suite_a", "suite_b"):
        bag = graph.workdir / f"{name}.mcap"
        result = graph.run([sys.executable, "-m", "tether_sim_ros.suite", "--output", str(bag),
                            "--duration", f"{duration:g}"], timeout=240)
        assert result.returncode == 0, result.stderr[-3000:]
        runs.append((bag, json.loads(result.stdout)))
    for bag, summary in runs:
        check_log_times_are_stamps(bag)
        messages = timed(bag)
        peaks = []
        with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            tension = [c for c in reader.connections if c.topic == "/tether/tension"]
            for connection, log_time, raw in reader.messages(connections=tension):
                peaks.append((float(np.max(reader.deserialize(raw, connection.msgtype).data)), log_time))
        peak, at_ns = max(peaks, key=lambda p: p[0])
        step = sorted(log for _, log in peaks).index(at_ns)
        pose_ns = sorted(stamp for _, stamp in messages["/aerostat/pose"])[step]
        assert pose_ns == at_ns
        assert summary["peak_tension_N"] == round(peak, 1)
        assert summary["peak_tension_time_s"] == round(at_ns * 1e-9, 2)
        assert summary["simulated_s"] == duration
    (bag_a, summary_a), (bag_b, summary_b) = runs
    for key in ("simulated_s", "peak_tension_N", "peak_tension_time_s"):
        assert summary_a[key] == summary_b[key], key
    times_a, times_b = timed(bag_a), timed(bag_b)
    assert set(times_a) == set(times_b)
    end_ns = round(duration * 1e9)
    for topic in times_a:
        one = [log for log, _ in times_a[topic] if log <= end_ns]  # /wind goes on up to the gust node's lead
        two = [log for log, _ in times_b[topic] if log <= end_ns]
        if topic == "/clock":
            one, two = _without_repeats(one), _without_repeats(two)
        assert len(one) == len(two) > 0 and one == two, topic
    # replay_node plays such a bag (written in arrival order: /wind runs up to 1 s ahead) by log time, and
    # its /clock reaches each message's stamp before the message: every stamp heard is a clock value heard
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from rosgraph_msgs.msg import Clock

    heard = {"/aerostat/pose": PoseStamped, "/wind": Vector3Stamped, "/clock": Clock}
    with listening(graph, heard) as listener:
        replay = graph.start("replay_node", "-p", f"input:={bag_a}", "-p", "rate:=10.0",
                             "-p", "topics:=[/aerostat/pose, /wind]", "-p", "wait_for_subscribers:=1")
        assert replay.popen.wait(timeout=60) == 0, replay.text()
        counts = {topic: len(times_a[topic]) for topic in ("/aerostat/pose", "/wind")}
        for topic, count in counts.items():
            assert listener.wait_count(topic, count, timeout=10.0), topic
        with listener.lock:
            stamps = {topic: [r.msg.header.stamp.sec * 1_000_000_000 + r.msg.header.stamp.nanosec
                              for r in listener.messages[topic]] for topic in counts}
            clocks = [r.msg.clock.sec * 1_000_000_000 + r.msg.clock.nanosec for r in listener.messages["/clock"]]
    assert clocks == sorted(clocks)
    for topic, values in stamps.items():
        assert values == sorted(stamp for _, stamp in times_a[topic]), topic  # all, in time order
        assert set(values) <= set(clocks), topic
    print(f"\nsuite twice: peak {summary_a['peak_tension_N']} N at {summary_a['peak_tension_time_s']} s in both; "
          f"{sum(len(v) for v in times_a.values())} log times, the same in both runs")


def test_offline_bag_agrees_with_the_recorded_nodes(graph):
    anchor_start, duration = 1.0, 45.0
    recorded = run_fast(graph, "reference_gust", duration, gust_args=("-p", f"gust.start:={anchor_start}"))
    # the same scenario offline: the command line's field is referenced at the hull, onset x_hull/U later
    params = load_params()
    trim = solve_trim(params)
    x_hull, z_hull = trim.hull_state[:2]
    delay = x_hull / float(MeanWind.from_params(params.wind).speed_at(z_hull))
    offline_params = load_params(overrides={"gust.start": anchor_start + delay})
    system = CoupledSystem.at_trim(offline_params, kind="gust")

    def telemetry():
        yield system.telemetry()
        while system.time < duration - 1e-9:
            system.step()
            yield system.telemetry()

    offline = recorded.with_name("offline.mcap")
    write_offline_bag(offline, telemetry(), breaking_load=params.tether.breaking_load, dt=params.sim.dt)
    live, off = bag_summary(recorded), bag_summary(offline)
    assert live.topics == off.topics
    t_live, top_live, peak_live = tension_series(recorded)
    t_off, top_off, peak_off = tension_series(offline)
    # align in time: the best lag of the cross-correlation (it is 0: both clocks start at the trim)
    common = min(len(top_live), len(top_off))
    x, y = top_live[:common] - top_live[:common].mean(), top_off[:common] - top_off[:common].mean()
    lags = range(-20, 21)
    scores = [float(np.dot(x[max(0, k):common + min(0, k)], y[max(0, -k):common - max(0, k)])) for k in lags]
    lag = list(lags)[int(np.argmax(scores))]
    assert lag == 0
    np.testing.assert_allclose(t_live[:common], t_off[:common], atol=1e-9)
    assert peak_live.max() == pytest.approx(peak_off.max(), rel=0.01)
    rms = float(np.sqrt(np.mean((top_live[:common] - top_off[:common]) ** 2)))
    assert rms <= 0.02 * float(np.std(top_off[:common]))
    assert top_off.max() - top_off.min() > 1000.0  # the gust did reach the hull within the run
    print(f"\noffline vs recorded: peak {peak_live.max():.1f} / {peak_off.max():.1f} N, RMS difference {rms:.3g} N "
          f"({100 * rms / np.std(top_off[:common]):.3g} % of the std {np.std(top_off[:common]):.0f} N)")


def test_sigkill_loses_at_most_about_a_second(graph):
    bag = graph.workdir / "killed.mcap"
    recorder = graph.start("recorder_node", "-p", f"output:={bag}")
    graph.start("gust_node", "-p", "wait_for_subscribers:=2")
    aerostat = graph.start("aerostat_node", "-p", "wait_for_subscribers:=1")

    def recorded_poses() -> int:
        try:
            return bag_summary(bag).counts.get("/aerostat/pose", 0) if bag.exists() else 0
        except Exception:  # the file is being written
            return 0

    assert wait_until(lambda: recorded_poses() >= 30, 40.0), aerostat.text() + recorder.text()
    graph.killed = True
    killed_at = time.time_ns()
    recorder.popen.send_signal(signal.SIGKILL)
    recorder.popen.wait(timeout=10)
    truncated = bag_summary(bag)
    assert not truncated.complete
    lost_s = (killed_at - truncated.end_ns) * 1e-9
    print(f"\nSIGKILL: {truncated.message_count} messages kept, the last {lost_s:.3f} s before the kill lost")
    assert 0.0 <= lost_s <= 1.0
    result = subprocess.run([sys.executable, "-m", "tether_sim.cli", "bag-repair", str(bag), "--json"],
                            capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["messages"] == truncated.message_count
    repaired = bag_summary(bag)
    assert repaired.complete and repaired.counts == truncated.counts

    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    count = 0
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
    assert count == repaired.message_count


@pytest.mark.parametrize(
    ("node", "args", "named"),
    [
        ("aerostat_node", ("-p", "tether.length:=-5.0"), "tether.length"),
        ("aerostat_node", ("-p", "tether.length:=0.0"), "(0, 100000]"),
        ("aerostat_node", ("-p", "mode:=slow"), "mode"),
        ("gust_node", ("-p", "model:=hurricane"), "model"),
        ("gust_node", ("-p", "model:=file", "-p", "file:=/nonexistent.csv"), "no such file"),
        ("recorder_node", ("-p", "flush_period:=5.0"), "flush_period"),
        ("replay_node", ("-p", "input:=/nonexistent.mcap"), "no such file"),
    ],
)
def test_invalid_parameter_at_start_exits_2(graph, node, args, named):
    from ros_harness import executable

    result = graph.run([executable(node), "--ros-args", *args], timeout=60)
    assert result.returncode == 2, result.stdout + result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert lines and named in lines[-1] and lines[-1].startswith(f"{node}: error:")
