#!/usr/bin/env python3
"""Are the default node count and step converged? Tension statistics against half the step and
twice the nodes, for the command line's default heave study.

Case: top at (300, 900) m, 20 m/s wind, heave 2 m with a 10 s period, 120 s. Statistics are taken
over the whole run (as ``tether-sim cable`` reports them) and over t >= 20 s, after the start-up:
the motion starts with its full velocity at t = 0 (the command line's contract), which launches an
axial shock that no step resolves, and that shock sets the whole-run extremes.

    python bench/convergence_cable.py [--out bench/results_convergence.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from tether_sim.params import load_params
from tether_sim.scenarios import PrescribedMotion, run_prescribed_motion


def statistics(samples: np.ndarray) -> dict[str, float]:
    return {"mean": samples.mean(), "std": samples.std(), "min": samples.min(), "max": samples.max()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=120.0)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    base = load_params()
    runs = {}
    for label, nodes, dt in (
        ("default", base.tether.nodes, base.sim.dt),
        ("refined", 2 * base.tether.nodes - 1, base.sim.dt / 2),
    ):
        params = load_params(overrides={"tether.nodes": nodes, "sim.dt": dt})
        result = run_prescribed_motion(params, (300.0, 900.0), 20.0, PrescribedMotion(1, 2.0, 10.0), args.duration)
        late = result.time_s >= 20.0
        runs[label] = {
            "nodes": nodes,
            "dt_s": dt,
            "whole_run": {
                "tension_top": statistics(result.tension_top_N),
                "tension_ground": statistics(result.tension_ground_N),
            },
            "after_20_s": {
                "tension_top": statistics(result.tension_top_N[late]),
                "tension_ground": statistics(result.tension_ground_N[late]),
            },
        }
    report = {"case": "heave 2 m / 10 s at (300, 900) m, wind 20 m/s", "runs": runs, "relative_difference": {}}
    for window in ("whole_run", "after_20_s"):
        report["relative_difference"][window] = {}
        for end in ("tension_top", "tension_ground"):
            a, b = runs["default"][window][end], runs["refined"][window][end]
            diff = {k: abs(a[k] - b[k]) / abs(b[k]) for k in a}
            report["relative_difference"][window][end] = diff
            # the std is compared relative to itself, the others relative to their values
            print(f"{window:10s} {end:15s} " + "  ".join(f"{k} {100 * v:5.2f}%" for k, v in diff.items()))
    if args.out:
        args.out.write_text(json.dumps(report, indent=2, default=float) + "\n")


if __name__ == "__main__":
    main()
