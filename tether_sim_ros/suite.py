"""Start the node suite on a scenario and record it: ``python -m tether_sim_ros.suite`` (``make run``).

Starts ``recorder_node``, ``gust_node`` and ``aerostat_node`` as separate processes (their console
entry points, as a person would), in fast mode by default: the simulator publishes ``/clock``, the
gust node follows it, the recorder logs each message at its simulation time, and the aerostat node
waits until the recorder hears all its topics, then runs ``--duration`` simulated seconds and exits;
the other two are then stopped (SIGINT, SIGTERM), the recorder finalizes the bag, and a JSON summary
of the bag is printed. Its times (``simulated_s``, ``peak_tension_time_s``) are simulation time from
step 0, read from the simulator's stamps. ``--realtime`` runs paced to the wall clock instead (it
then takes ``--duration`` seconds).
Extra ``--ros-args`` for all three nodes can follow ``--``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from tether_sim.bag import bag_summary, decode, read_bag
from tether_sim.messages import TOPICS, WINCH_JOINT_STATE_TOPIC

__all__ = ["main"]


def _executable(name: str) -> str:
    candidate = Path(sys.executable).with_name(name)
    if not candidate.exists():
        raise SystemExit(f"{name} not found next to {sys.executable}: install the package (pip install -e .)")
    return str(candidate)


def _stamped_times(path: Path) -> tuple[float, float, float]:
    """(simulated seconds, peak tension N, its time s) of a suite bag, all from the simulator's stamps.

    Times are the stamps of /aerostat/pose less that of step 0 (0 in fast mode; the start's wall
    clock in real time). /tether/tension has no header: its n-th message is of the same step as the
    n-th /aerostat/pose (the simulator publishes both at every output step; the recorder hears both
    from step 0, as aerostat_node waits for it), which holds in both modes, whatever the log times.
    """
    stamps: list[int] = []
    peaks: list[float] = []
    for m in read_bag(path, ["/aerostat/pose", "/tether/tension"]):  # each topic in the order it was sent
        msg = decode(m.type, m.data)
        if m.topic == "/aerostat/pose":
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
        else:
            peaks.append(float(np.max(msg.data)) if len(msg.data) else 0.0)
    if not stamps or len(stamps) != len(peaks):
        raise SystemExit(f"suite: {path} holds {len(stamps)} /aerostat/pose and {len(peaks)} /tether/tension "
                         "messages: cannot time the tensions by the poses of their steps")
    peak = int(np.argmax(peaks))
    return (stamps[-1] - stamps[0]) * 1e-9, peaks[peak], (stamps[peak] - stamps[0]) * 1e-9


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tether_sim_ros.suite", description=__doc__.split("\n\n")[0])
    parser.add_argument("--output", default="out/reference_gust.mcap", help="bag to write (default %(default)s)")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default %(default)s)")
    parser.add_argument("--model", default="gust", choices=("steady", "gust", "turbulence", "file"),
                        help="gust_node wind model (default: the reference one-cosine gust)")
    parser.add_argument("--realtime", action="store_true", help="paced to the wall clock instead of fast mode")
    parser.add_argument("--timeout", type=float, default=300.0, help="give up after this many wall seconds")
    args, extra = parser.parse_known_args(argv)
    ros_extra = [a for a in extra if a != "--"]
    output = Path(args.output)
    output.parent.mkdir(parents=True, exist_ok=True)
    output.unlink(missing_ok=True)
    fast = not args.realtime
    sim = ["-p", f"use_sim_time:={'true' if fast else 'false'}"]
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    # the recorder subscribes to every topic of the suite from its start (a topic it found by discovery later, as it
    # finds /winch/joint_states, would start at a different step in two runs): the topic table's and the
    # simulator's ros2_control joint state
    topics = "[" + ",".join(f"'{t}'" for t in [*(info.topic for info in TOPICS), WINCH_JOINT_STATE_TOPIC]) + "]"
    commands = {
        "recorder_node": [_executable("recorder_node"), "--ros-args", "-p", f"output:={output}",
                          "-p", f"topics:={topics}", *sim, *ros_extra],
        "gust_node": [_executable("gust_node"), "--ros-args", "-p", f"model:={args.model}", *sim,
                      "-p", "wait_for_subscribers:=2", *ros_extra],
        "aerostat_node": [_executable("aerostat_node"), "--ros-args", "-p", f"mode:={'fast' if fast else 'realtime'}",
                          "-p", f"duration:={args.duration}", "-p", "wait_for_subscribers:=1", *ros_extra],
    }
    processes: dict[str, subprocess.Popen[bytes]] = {}
    started = time.monotonic()
    try:
        for name, command in commands.items():
            processes[name] = subprocess.Popen(command, env=env)
        status = processes["aerostat_node"].wait(timeout=args.timeout)
    except subprocess.TimeoutExpired:
        print(f"suite: the simulator did not finish in {args.timeout:g} s", file=sys.stderr)
        status = 1
    finally:
        stops = (("aerostat_node", signal.SIGINT), ("gust_node", signal.SIGINT), ("recorder_node", signal.SIGTERM))
        for name, sig in stops:
            process = processes.get(name)
            if process is not None and process.poll() is None:
                process.send_signal(sig)
        for process in processes.values():
            try:
                process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.kill()
    wall = time.monotonic() - started
    if status != 0 or not output.is_file():
        print(f"suite: aerostat_node exited with status {status}", file=sys.stderr)
        return 1
    summary = bag_summary(output)
    simulated_s, peak, when = _stamped_times(output)
    simulated = max(simulated_s, 1e-9)
    print(json.dumps({
        "bag": str(output),
        "complete": summary.complete,
        "mode": "fast" if fast else "realtime",
        "simulated_s": round(simulated_s, 3),
        "wall_s": round(wall, 2),
        "messages": summary.counts,
        "bytes": summary.bytes,
        "bytes_per_simulated_minute": round(summary.bytes * 60.0 / simulated),
        "peak_tension_N": round(peak, 1),
        "peak_tension_time_s": round(when, 2),
    }, indent=2))
    return 0 if summary.complete else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
