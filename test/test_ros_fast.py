"""Fast mode and the recorder across real processes: reproducibility, offline vs recorded, SIGKILL.

* fast mode is reproducible: two runs with the same parameters and seed record the same messages;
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

from ros_harness import ros_graph, wait_until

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
