#!/usr/bin/env python3
"""Benchmark: the spectral (linearised) estimate of a 60-minute turbulence run against running it.

Case: sigma 0.9 m/s at 17.5 m/s, default geometry and step, N = 21, 51, 101 nodes. Times
``tether_sim.linear.spectral_tension`` (trim, linearisation by central differences: about
2 (4 N + 6) + 4 (N + 1) coupled steps, then the transfer function at the 3600 harmonics) and, in the
same run, ``--duration`` seconds of time stepping (``bench_coupled.time_run``), from which the
wall time of the 3600 s run is extrapolated. Best of ``--repeat``; compare the ratio, which a noisy
shared machine affects far less than either time.

    python bench/bench_spectral.py [--duration 60] [--repeat 2] [--out bench/results_spectral.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from bench_coupled import time_run

from tether_sim.linear import spectral_tension
from tether_sim.params import load_params
from tether_sim.studies import turbulence_params


def time_spectral(nodes: int) -> dict[str, float]:
    params = turbulence_params(load_params(overrides={"tether.nodes": nodes}), 17.5, 0.9, 3600.0, 1)
    start = time.perf_counter()
    estimate = spectral_tension(params)
    return {
        "nodes": nodes,
        "spectral_wall_s": time.perf_counter() - start,
        "harmonics": int(estimate.frequency_hz.size),
        "tension_top_std_N": estimate.tension_top_std_N,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=60.0, help="time stepping timed (s simulated)")
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    results = []
    for nodes in (21, 51, 101):
        spectral = min((time_spectral(nodes) for _ in range(args.repeat)), key=lambda r: r["spectral_wall_s"])
        stepping = min((time_run(nodes, args.duration) for _ in range(args.repeat)),
                       key=lambda r: r["wall_per_simulated_s"])
        run_wall = 3600.0 * stepping["wall_per_simulated_s"]
        speed_up = run_wall / spectral["spectral_wall_s"]
        row = {**spectral, "run_3600s_wall_s_extrapolated": run_wall, "speed_up": speed_up}
        results.append(row)
        print(f"N = {nodes:3d}: spectral {row['spectral_wall_s']:5.1f} s, 3600 s run ~{run_wall:6.0f} s "
              f"({row['speed_up']:.0f}x); predicted std {row['tension_top_std_N']:.1f} N")
    if args.out:
        record = {"python": platform.python_version(), "date": time.strftime("%Y-%m-%d"), "results": results}
        args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    main()
