#!/usr/bin/env python3
"""``aerostat_node`` against its floor (``bench/floor_node.py``), side by side: what the node's own work costs.

Issue 8's node targets (at most 5 % of one core at 50 Hz; a warm start to the first pose within
1.5 s) are measured on a shared host whose speed changes 2-3x within a day. This sets each figure
beside the same figure of a process that does nothing but what the node's interface and stack
demand (``floor_node.py``), measured in the same run, so that what is the node's and what is the
floor's can be told apart:

* ``cpu``: ``aerostat_node`` and ``floor_node.py --publish`` at once in one ROS domain (reserved with
  ``domain_coordinator``, localhost discovery), both fed ``/wind`` by one ``gust_node`` (turbulence at
  ``sim.dt`` 0.02 s) and both heard on every output by one listener in this process (reliable,
  depth 100). Over ``--windows`` windows of ``--window`` s: each process's CPU share
  (``/proc/PID/stat``), and the node's minus the floor's (the simulation, its checks, the encoding and
  the node's Python), and the node's over the floor's (the ratio holds while the host's speed changes).
* ``startup``: ``floor_node.py --startup`` (numpy, numba with one cached function, rclpy, one pose
  publisher) and ``aerostat_node`` in real time, each timed from spawn to the first ``/aerostat/pose``
  heard; a cold run of each (its own empty numba cache), then ``--repeat`` warm runs of each,
  interleaved.

    .venv/bin/python bench/bench_floors.py [--only cpu|startup] [--window 10 --windows 6 --repeat 5]

Results in ``bench/results_floors.json`` (date, machine, load average before and after).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_product as product  # the benchmarks' shared process and ROS helpers

FLOOR = Path(__file__).resolve().with_name("floor_node.py")


def floor_command(mode: str) -> list[str]:
    return [str(product.BIN / "python"), str(FLOOR), mode]


def node_command() -> list[str]:
    return [str(product.BIN / "aerostat_node"), "--ros-args", "-p", "mode:=realtime", "-p", "sim.dt:=0.02"]


def cpu_side_by_side(window: float, windows: int) -> dict[str, Any]:
    with product.ros_domain() as (domain, env):
        listener, gust = product.listener_and_gust(domain, env)
        processes = {"aerostat_node": subprocess.Popen(node_command(), env=env, stdout=subprocess.DEVNULL,
                                                       stderr=subprocess.STDOUT),
                     "floor_node": subprocess.Popen(floor_command("--publish"), env=env,
                                                    stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)}
        try:
            product.wait_until_both_publish(listener, list(processes.values()))  # both write /aerostat/pose

            def report(k: int, pair: list[float]) -> None:
                node, floor = pair
                print(f"window {k}: node {node:.2f} %  floor {floor:.2f} %  node - floor {node - floor:.2f} %",
                      flush=True)

            shares = product.cpu_windows(listener, list(processes.values()), window, windows, report)
        finally:
            for p in processes.values():
                product.stop(p)
            product.stop(gust)
            listener.close()
    node = [pair[0] for pair in shares]
    floor = [pair[1] for pair in shares]
    own = [n - f for n, f in zip(node, floor, strict=True)]
    return {
        "window_s": window,
        "cpu_percent_of_one_core": {"aerostat_node": [round(v, 2) for v in node],
                                    "floor_node": [round(v, 2) for v in floor]},
        "aerostat_node_median": round(statistics.median(node), 2),
        "floor_node_median": round(statistics.median(floor), 2),
        "node_minus_floor_median": round(statistics.median(own), 2),
        "node_over_floor_median": round(statistics.median(n / f for n, f in zip(node, floor, strict=True)), 2),
        "target_percent": 5.0,
    }


def startup_side_by_side(repeat: int) -> dict[str, Any]:
    commands = {"floor_node": floor_command("--startup"),
                "aerostat_node": [str(product.BIN / "aerostat_node"), "--ros-args", "-p", "mode:=realtime"]}
    runs: dict[str, dict[str, Any]] = {name: {"warm": []} for name in commands}
    with tempfile.TemporaryDirectory(prefix="bench_floors_cache_") as tmp, product.ros_domain() as (domain, env):
        caches = {name: Path(tmp) / name for name in commands}
        for cache in caches.values():
            cache.mkdir()
        for name, command in commands.items():  # cold: compile into an empty cache (the node: its first steps too)
            runs[name]["cold"] = product.node_startup(env, domain, caches[name], complete_cache=True, command=command)
        for _ in range(repeat):
            for name, command in commands.items():
                runs[name]["warm"].append(product.node_startup(env, domain, caches[name], command=command))
    for name, entry in runs.items():
        values = [r["spawn_to_first_pose_s"] for r in entry["warm"] if r["spawn_to_first_pose_s"] is not None]
        entry["warm_s"] = values
        entry["warm_median_s"] = statistics.median(values) if values else None
        print(f"{name}: warm start to the first pose {', '.join(f'{v:.2f}' for v in values)} s", flush=True)
    return {"target_warm_node_s": 1.5, **runs}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=("cpu", "startup"), help="one of the two comparisons")
    parser.add_argument("--window", type=float, default=10.0, help="cpu: seconds per measured window")
    parser.add_argument("--windows", type=int, default=6)
    parser.add_argument("--repeat", type=int, default=5, help="startup: warm runs of each")
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("results_floors.json"))
    args = parser.parse_args()
    result: dict[str, Any] = {"date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "machine": product.machine(),
                              "load_before": product.load()}
    if args.only in (None, "cpu"):
        result["cpu"] = cpu_side_by_side(args.window, args.windows)
    if args.only in (None, "startup"):
        result["startup"] = startup_side_by_side(args.repeat)
    result["machine_speed_reference"] = product.machine_speed()
    result["load_after"] = product.load()
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
