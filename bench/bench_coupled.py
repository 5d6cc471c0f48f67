#!/usr/bin/env python3
"""Benchmark: wall time per simulated second of the coupled aerostat and tether, N = 21, 51, 101.

Case: von Karman turbulence (sigma 0.9 m/s) at 17.5 m/s from trim, default step; the trim and the
turbulence synthesis are not timed. Best of ``--repeat`` runs (noise on a shared machine only ever
adds time); compare the ratios between sizes from one run.

    python bench/bench_coupled.py [--duration 120] [--repeat 2] [--out bench/results_coupled.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from tether_sim.params import load_params
from tether_sim.studies import turbulence_params
from tether_sim.system import CoupledSystem


def time_run(nodes: int, duration: float) -> dict[str, float]:
    params = turbulence_params(load_params(overrides={"tether.nodes": nodes}), 17.5, 0.9, 3600.0, 1)
    system = CoupledSystem.at_trim(params, kind="turbulence")
    steps = round(duration / params.sim.dt)
    start = time.perf_counter()
    for _ in range(steps):
        system.step()
    wall = time.perf_counter() - start
    return {
        "nodes": nodes,
        "dt_s": params.sim.dt,
        "simulated_s": duration,
        "wall_per_simulated_s": wall / duration,
        "real_time_factor": duration / wall,
        "newton_iterations_per_step": system.stats.newton_iterations / system.stats.steps,
        "wall_per_step_ms": 1e3 * wall / steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=120.0)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    results = []
    for nodes in (21, 51, 101):
        runs = [time_run(nodes, args.duration) for _ in range(args.repeat)]
        best = min(runs, key=lambda r: r["wall_per_simulated_s"])
        results.append(best)
        print(f"N = {nodes:3d}: {best['wall_per_simulated_s'] * 1e3:6.1f} ms per simulated s "
              f"({best['real_time_factor']:.0f}x real time, {best['newton_iterations_per_step']:.2f} iterations/step, "
              f"{best['wall_per_step_ms']:.2f} ms/step)")
    if args.out:
        args.out.write_text(json.dumps({"python": platform.python_version(), "date": time.strftime("%Y-%m-%d"),
                                        "results": results}, indent=2) + "\n")


if __name__ == "__main__":
    main()
