#!/usr/bin/env python3
"""Two versions of ``aerostat_node`` side by side: CPU at 50 Hz, in one run, under the same conditions.

A node's CPU share scales with how busy the shared host is at the moment (2-3x within a day here),
so two versions measured one after the other differ by more than most changes do. This runs both at
once instead: the ``aerostat_node`` of source tree A and that of tree B in one ROS domain (reserved
with ``domain_coordinator``, localhost discovery), both fed ``/wind`` by one ``gust_node``
(turbulence at ``sim.dt`` 0.02 s) and both heard on every output by one listener in this process, in
real time at 50 Hz. Over ``--windows`` consecutive windows of ``--window`` s it reads each node
process's CPU time (``/proc/PID/stat``) and prints both shares and their ratio B/A per window; the
median ratio is the result (each window sees the same host for both). Results in
``bench/results_node_ab.json``.

    git worktree add /tmp/before <commit>          # the version to compare with
    .venv/bin/python bench/bench_node_ab.py /tmp/before .   [--window 10 --windows 8]

Each tree's compiled code is cached in its own ``__pycache__``: a tree never run before compiles at
its first start (a minute or two); the run waits for both nodes' poses before it measures.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_product as product  # the benchmarks' shared process and ROS helpers


def git_commit(tree: Path) -> str | None:
    """The commit checked out in ``tree`` (None outside git)."""
    done = subprocess.run(["git", "-C", str(tree), "rev-parse", "HEAD"], capture_output=True, text=True, check=False)
    return done.stdout.strip() or None


def node_command(tree: Path, index: int) -> list[str]:
    """``aerostat_node`` of ``tree`` (its sources first on the path), renamed so that two can run at once."""
    code = f"import sys; sys.path.insert(0, {str(tree)!r}); from aerostat_node.node import main; sys.exit(main())"
    return [str(product.BIN / "python"), "-c", code, "--ros-args", "-r", f"__node:=aerostat_{index}",
            "-p", "mode:=realtime", "-p", "sim.dt:=0.02"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("tree_a", type=Path, help="source tree of version A (a checkout of this repository)")
    parser.add_argument("tree_b", type=Path, help="source tree of version B")
    parser.add_argument("--window", type=float, default=10.0, help="seconds per measured window")
    parser.add_argument("--windows", type=int, default=8)
    parser.add_argument("--out", type=Path, default=Path(__file__).with_name("results_node_ab.json"))
    args = parser.parse_args()
    trees = [args.tree_a.resolve(), args.tree_b.resolve()]
    for tree in trees:
        if not (tree / "aerostat_node" / "node.py").exists():
            print(f"bench_node_ab: {tree} is not a source tree of tether_sim (no aerostat_node/node.py)",
                  file=sys.stderr)
            return 2
    load_before = product.load()
    with product.ros_domain() as (domain, env):
        listener, gust = product.listener_and_gust(domain, env)
        nodes = [subprocess.Popen(node_command(tree, i), env=dict(env, PYTHONPATH=str(tree)),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                 for i, tree in enumerate(trees)]
        try:
            product.wait_until_both_publish(listener, nodes)  # same topics: 100 poses a second once both step

            def report(k: int, pair: list[float]) -> None:
                print(f"window {k}: A {pair[0]:.2f} %  B {pair[1]:.2f} %  B/A {pair[1] / pair[0]:.3f}", flush=True)

            shares = product.cpu_windows(listener, nodes, args.window, args.windows, report)
        finally:
            for node in nodes:
                product.stop(node)
            product.stop(gust)
            listener.close()
    ratios = [b / a for a, b in shares]
    result = {
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "machine": product.machine(),
        "tree_a": str(trees[0]),
        "tree_b": str(trees[1]),
        "commits": [git_commit(tree) for tree in trees],
        "window_s": args.window,
        "cpu_percent_of_one_core": {"a": [round(a, 2) for a, _ in shares], "b": [round(b, 2) for _, b in shares]},
        "ratio_b_over_a_median": round(statistics.median(ratios), 3),
        "ratio_b_over_a_range": [round(min(ratios), 3), round(max(ratios), 3)],
        "load_before": load_before,
        "load_after": product.load(),
    }
    print(f"B/A median {result['ratio_b_over_a_median']} (range {result['ratio_b_over_a_range'][0]}-"
          f"{result['ratio_b_over_a_range'][1]}); A median {statistics.median(a for a, _ in shares):.2f} %, "
          f"B median {statistics.median(b for _, b in shares):.2f} %")
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
