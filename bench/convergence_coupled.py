#!/usr/bin/env python3
"""Order of accuracy of the coupled hull-tether step: successive step halvings on the reference gust.

For theta = 0.5 (trapezoidal: expected order 2) and the default theta, the reference discrete gust
(20 m/s, 4.11 m/s, 131.2 m) runs 30 s at (nodes, dt) = (26, 0.4 s), (51, 0.2 s), (101, 0.1 s),
(201, 0.05 s): space and time refined together, as a hyperbolic system's order must be
measured (refining dt alone at fixed ds leaves the unresolved axial modes out of the asymptotic
range). Reported: the peak
tension, and the largest difference of the tension sampled once a second between successive
steps, with the observed order log2(d_coarse / d_fine).

    python bench/convergence_coupled.py [--out bench/results_convergence_coupled.json]
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path

import numpy as np

from tether_sim.params import load_params
from tether_sim.studies import run_discrete

STEPS = (0.4, 0.2, 0.1, 0.05)
NODES = (26, 51, 101, 201)  # ds halves with dt: the Courant numbers of the tether's waves stay fixed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--duration", type=float, default=30.0)
    args = parser.parse_args()
    default_theta = load_params().sim.theta
    report: dict[str, object] = {"case": "reference discrete gust", "duration_s": args.duration}
    for theta in (0.5, default_theta):
        peaks, series = [], []
        for dt, nodes in zip(STEPS, NODES, strict=True):
            params = load_params(
                overrides={"sim.dt": dt, "tether.nodes": nodes, "sim.theta": theta, "sim.newton_tolerance": 1e-10}
            )
            result = run_discrete(params, args.duration)
            peaks.append(result.summary["tension_top_max_N"])
            seconds = np.arange(0.0, args.duration + 1e-9, 1.0)  # every step size lands on whole seconds
            series.append(np.interp(seconds, result.columns["t_s"], result.columns["tension_top_N"]))
        diffs = [float(np.max(np.abs(a - b))) for a, b in itertools.pairwise(series)]
        orders = [math.log2(a / b) for a, b in itertools.pairwise(diffs)]
        peak_changes = [abs(a / b - 1.0) for a, b in itertools.pairwise(peaks)]
        report[f"theta_{theta:g}"] = {
            "dt_s": list(STEPS),
            "nodes": list(NODES),
            "peak_tension_N": peaks,
            "peak_change_per_halving": peak_changes,
            "max_series_difference_N": diffs,
            "observed_order": orders,
        }
        print(f"theta = {theta:g}")
        for dt, peak in zip(STEPS, peaks, strict=True):
            print(f"  dt {dt:6.3f} s: peak {peak:9.2f} N")
        print("  series differences (N): " + ", ".join(f"{d:.3g}" for d in diffs))
        print("  observed orders:        " + ", ".join(f"{o:.2f}" for o in orders))
    if args.out:
        args.out.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
