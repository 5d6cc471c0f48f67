#!/usr/bin/env python3
"""Linear stability of the trimmed aerostat and tether, against the mean wind, for both geometries.

For each wind the coupled step is linearised about trim (``tether_sim.linear.trim_modes``) and the
least-damped mode reported: growth rate (1/s, > 0: the trim is unstable) and frequency (Hz).

    python bench/stability_trim.py [--out bench/results_stability.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tether_sim.linear import trim_modes
from tether_sim.params import load_params
from tether_sim.system import TrimError

ROOT = Path(__file__).resolve().parent.parent
GEOMETRIES = {"default": None, "note_trim": ROOT / "config" / "kari_32m_note_trim.yaml"}
WINDS = (5.0, 12.5, 17.5, 20.0, 22.5, 27.5, 32.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    report: dict[str, list[dict[str, object]]] = {}
    for name, config in GEOMETRIES.items():
        report[name] = []
        for wind in WINDS:
            try:
                mode = trim_modes(load_params(config, {"wind.speed": wind}))[0]
            except TrimError as exc:
                report[name].append({"wind_mps": wind, "error": str(exc)})
                print(f"{name:9s} U = {wind:5.1f} m/s: {exc}")
                continue
            row = {"wind_mps": wind, "growth_rate_per_s": mode.growth_rate_per_s, "frequency_hz": mode.frequency_hz,
                   "damping_ratio": mode.damping_ratio}
            report[name].append(row)
            verdict = "UNSTABLE" if mode.growth_rate_per_s > 0 else "stable"
            print(f"{name:9s} U = {wind:5.1f} m/s: least-damped mode {mode.frequency_hz:.3f} Hz, "
                  f"growth {mode.growth_rate_per_s:+.4f} 1/s (damping ratio {mode.damping_ratio:+.3f}) {verdict}")
    if args.out:
        args.out.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
