#!/usr/bin/env python3
"""Benchmark: wall time per simulated second of the dynamic tether, N = 21, 51, 101 nodes.

The case is the command line's default study: the note's tether, top pinned at (300, 900) m in a
20 m/s wind, heaving 2 m with a 10 s period, at the default step (``sim.dt``). Each size runs
``--duration`` simulated seconds after the static solve (which is not timed); the best of
``--repeat`` runs is reported, since the machine is shared and noise only ever adds time. Ratios
between sizes from one run are the figures to compare across machines.

    python bench/bench_cable.py [--duration 60] [--repeat 3] [--out bench/results_cable.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from tether_sim.cable import CableProperties, uniform_wind
from tether_sim.params import load_params
from tether_sim.scenarios import PrescribedMotion
from tether_sim.statics import static_between
from tether_sim.tether import Tether


def time_run(nodes: int, duration: float) -> dict[str, float]:
    params = load_params(overrides={"tether.nodes": nodes})
    props = CableProperties.from_params(params)
    wind = uniform_wind(20.0)
    shape = static_between(props, (300.0, 900.0), wind)
    tether = Tether(shape.Y, params, wind=wind, props=props)
    motion = PrescribedMotion(axis=1, amplitude=2.0, period=10.0)
    origin = np.array([300.0, 900.0])
    tether.set_top_velocity(motion.velocity(0.0))
    dt = params.sim.dt
    steps = round(duration / dt)
    start = time.perf_counter()
    for k in range(1, steps + 1):
        tether.step(k * dt - tether.time, motion.velocity, lambda t: origin + motion.displacement(t))
    wall = time.perf_counter() - start
    return {
        "nodes": nodes,
        "dt_s": dt,
        "simulated_s": duration,
        "wall_s": wall,
        "wall_per_simulated_s": wall / duration,
        "newton_iterations_per_step": tether.stats.newton_iterations / tether.stats.steps,
        "wall_per_newton_iteration_ms": 1e3 * wall / tether.stats.newton_iterations,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds per size")
    parser.add_argument("--repeat", type=int, default=3, help="runs per size; the best is kept")
    parser.add_argument("--out", type=Path, help="write the results as JSON here")
    args = parser.parse_args()
    results = []
    for nodes in (21, 51, 101):
        runs = [time_run(nodes, args.duration) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r["wall_s"])
        results.append(best)
        print(
            f"N = {nodes:3d}: {best['wall_per_simulated_s'] * 1e3:7.2f} ms per simulated s "
            f"({best['newton_iterations_per_step']:.2f} Newton iterations/step, "
            f"{best['wall_per_newton_iteration_ms']:.3f} ms each)"
        )
    base = results[1]["wall_per_simulated_s"]
    for r in results:
        r["ratio_to_51_nodes"] = r["wall_per_simulated_s"] / base
    if args.out:
        record = {
            "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
            "numpy": np.__version__,
            "date": time.strftime("%Y-%m-%d"),
            "results": results,
        }
        args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
