"""replay_node across processes: a bag's messages back on their topics, with the original timing and /clock."""

from __future__ import annotations

import itertools
import statistics

import pytest
from conftest import require_ros

require_ros()  # skipped without ROS; an error under TETHER_SIM_REQUIRE_ROS=1 (make test)

from geometry_msgs.msg import PoseStamped
from ros_harness import listening, ros_graph
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from tether_sim.bag import bag_summary, decode, read_bag, write_offline_bag
from tether_sim.params import load_params
from tether_sim.system import CoupledSystem


def test_replay_plays_a_bag_with_its_timing_and_clock(tmp_path):
    params = load_params()
    system = CoupledSystem.at_trim(params, kind="gust")

    def telemetry():
        yield system.telemetry()
        for _ in range(30):
            system.step()
            yield system.telemetry()

    bag = tmp_path / "short.mcap"
    write_offline_bag(bag, telemetry(), breaking_load=params.tether.breaking_load, dt=params.sim.dt)
    recorded = [decode(m.type, m.data) for m in read_bag(bag, ["/aerostat/pose"])]
    summary = bag_summary(bag)
    with ros_graph() as graph, listening(graph, {"/aerostat/pose": PoseStamped, "/clock": Clock}) as listener:
        replay = graph.start("replay_node", "-p", f"input:={bag}", "-p", "rate:=2.0",
                             "-p", "topics:=[/aerostat/pose]", "-p", "wait_for_subscribers:=1")
        assert replay.popen.wait(timeout=60) == 0, replay.text()
        assert "played 31 messages" in replay.text()
        assert listener.wait_count("/aerostat/pose", len(recorded), timeout=5.0)
        with listener.lock:
            poses = list(listener.messages["/aerostat/pose"])
            clocks = [r.msg.clock.sec + r.msg.clock.nanosec * 1e-9 for r in listener.messages["/clock"]]
    assert len(poses) == len(recorded)
    for got, want in zip(poses, recorded, strict=True):
        assert got.msg.header.stamp.sec == want.header.stamp.sec
        assert got.msg.header.stamp.nanosec == want.header.stamp.nanosec
        assert got.msg.pose.position.z == want.pose.position.z
    gaps = [b.mono - a.mono for a, b in itertools.pairwise(poses)]
    assert statistics.median(gaps) == pytest.approx(params.sim.dt / 2.0, rel=0.2)  # rate 2
    assert clocks == sorted(clocks) and len(clocks) >= 10
    assert clocks[-1] == pytest.approx(summary.end_ns * 1e-9, abs=1e-6)


def test_replay_plays_a_discrete_command_line_bag_in_step_with_its_clock(tmp_path):
    """``tether-sim discrete --bag`` (a run with a lead-in before 0): replay_node reads it and plays
    every pose and tension; /clock carries each step's time before that step's messages, so every
    pose stamp is one of the clock values heard, and the clock stays within the bag's [0, end]."""
    import subprocess
    import sys

    bag = tmp_path / "discrete.mcap"
    made = subprocess.run([sys.executable, "-m", "tether_sim.cli", "discrete", "--duration", "2", "--out",
                           str(tmp_path / "discrete"), "--bag", str(bag)], capture_output=True, text=True,
                          timeout=300, check=False)
    assert made.returncode == 0, made.stderr
    recorded = [decode(m.type, m.data) for m in read_bag(bag, ["/aerostat/pose"])]
    summary = bag_summary(bag)
    assert summary.start_ns == 0 and len(recorded) == summary.counts["/tether/tension"] > 10
    heard = {"/aerostat/pose": PoseStamped, "/tether/tension": Float64MultiArray, "/clock": Clock}
    with ros_graph() as graph, listening(graph, heard) as listener:
        replay = graph.start("replay_node", "-p", f"input:={bag}", "-p", "rate:=2.0",
                             "-p", "topics:=[/aerostat/pose, /tether/tension]", "-p", "wait_for_subscribers:=1")
        assert replay.popen.wait(timeout=60) == 0, replay.text()
        assert f"played {2 * len(recorded)} messages" in replay.text()
        assert listener.wait_count("/aerostat/pose", len(recorded), timeout=5.0)
        assert listener.wait_count("/tether/tension", len(recorded), timeout=5.0)
        with listener.lock:
            poses = [r.msg for r in listener.messages["/aerostat/pose"]]
            clocks = [r.msg.clock.sec * 1_000_000_000 + r.msg.clock.nanosec for r in listener.messages["/clock"]]
    stamps = [p.header.stamp.sec * 1_000_000_000 + p.header.stamp.nanosec for p in poses]
    assert stamps == [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in recorded]
    assert set(stamps) <= set(clocks)
    assert clocks == sorted(clocks) and clocks[0] >= 0 and clocks[-1] == summary.end_ns
