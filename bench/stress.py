#!/usr/bin/env python3
"""The stress campaign: does anything but a named ground strike end a run in the model's envelope?

Every run goes through ``tether-sim sweep`` (so the campaign runs on a Dask cluster too: ``--scheduler
ADDR``), for each configuration (the physical default ``config/kari_32m.yaml`` and the note-trim preset
``config/kari_32m_note_trim.yaml``):

* ``table3``: the note's 24 Table 3 conditions x 5 seeds x 3600 s;
* ``strong``: sigma 4.1 and 5 m/s at 35 m/s, 5 seeds x 3600 s;
* ``winch``: sigma 4.1 m/s at 32.5 m/s, 5 seeds x 3600 s, the winch driven at its limits by two profiles
  (full-range cycles at +-``winch.max_speed`` between the length limits, and reversals every 60 s);
* ``gusts``: one-cosine gusts of +-1, +-2 and +-3 times the reference speed (4.11 m/s) and 0.5, 1 and 4 times
  the reference length (131.2 m) at the five Table 3 winds, 120 s each.

Per part and configuration it counts the runs, the solver failures and non-finite states (any failed run
but a ground strike), the ground strikes (each named with its time and the command that reproduces it),
and gives the lowest hull altitude and clearance, the worst Newton iterations per step, the step
subdivisions and the wall time. Records ``bench/results_stress.json`` and prints the Markdown table that
``docs/stress.md`` carries. About 25-40 minutes on 2 cores (``--parts`` runs a subset, ``--seeds`` fewer seeds,
``--duration`` shorter turbulence runs for a quick look).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = {"default": ROOT / "config" / "kari_32m.yaml", "note_trim": ROOT / "config" / "kari_32m_note_trim.yaml"}
PARTS = ("table3", "strong", "winch", "gusts")
REFERENCE_GUST_SPEED = 4.11  # m/s, the note's U_de
REFERENCE_GUST_LENGTH = 131.2  # m, four hull lengths
WINDS = (12.5, 17.5, 22.5, 27.5, 32.5)
TABLE3 = [(s, u) for s in (0.9, 1.7, 2.5, 3.3, 4.1) for u in WINDS if not (s == 4.1 and u == 12.5)]


def _profiles(folder: Path, max_speed: float, length: float, lo: float, hi: float, duration: float) -> list[str]:
    """Two reel-speed profiles at the winch's speed limit: full-range cycles between the length limits (each
    leg a little longer than the travel, so the drive meets the limit and stops there), and reversals every 60 s."""
    legs = [((length - lo) / max_speed + 30.0, -max_speed)]
    while sum(t for t, _ in legs) < duration:
        legs.append(((hi - lo) / max_speed + 30.0, max_speed if legs[-1][1] < 0 else -max_speed))
    names = []
    for name, schedule in (("full_range", legs), ("reversals", [(60.0, max_speed * (-1) ** (k + 1))
                                                                 for k in range(int(duration // 60) + 1)])):
        t, rows = 0.0, ["t_s,speed_mps", "0,0"]
        for span, speed in schedule:
            rows += [f"{t + 2.0:g},{speed:g}", f"{t + span:g},{speed:g}"]  # 2 s ramps between legs
            t += span
        (folder / f"winch_{name}.csv").write_text("\n".join(rows) + "\n")
        names.append(f"winch_{name}.csv")
    return names


def write_specs(folder: Path, seeds: int, duration: float) -> dict[str, Path]:
    """The four parts' sweep specs (YAML) in ``folder``."""
    from tether_sim.params import load_params

    folder.mkdir(parents=True, exist_ok=True)
    winch = load_params().winch
    specs: dict[str, list[str]] = {
        "table3": [f"  - {{wind: {u}, sigma: {s}}}" for s, u in TABLE3],
        "strong": ["  - {wind: 35.0, sigma: 4.1}", "  - {wind: 35.0, sigma: 5.0}"],
        "winch": [f"  - {{name: {Path(p).stem}, wind: 32.5, sigma: 4.1, winch_profile: {p}}}"
                  for p in _profiles(folder, winch.max_speed, load_params().tether.length, winch.min_length,
                                     winch.max_length, duration)],
        "gusts": [f"  - {{name: g{k}_{u}_{ude:+g}_{h:g}, study: gust, seeds: 1, wind: {u}, gust.speed: {ude}, "
                  f"gust.length: {h}, gust.start: 5.0, duration: 120}}"
                  for k, (u, ude, h) in enumerate((u, round(m * REFERENCE_GUST_SPEED, 2),
                                                   round(f * REFERENCE_GUST_LENGTH, 1))
                                                  for u in WINDS for m in (-3, -2, -1, 1, 2, 3) for f in (0.5, 1, 4))],
    }
    paths = {}
    for part, lines in specs.items():
        path = folder / f"{part}.yaml"
        path.write_text(f"defaults: {{duration: {duration:g}, seed_base: 1, seeds: {seeds}}}\nconditions:\n"
                        + "\n".join(lines) + "\n")
        paths[part] = path
    return paths


def _float(value: str) -> float:
    return float(value) if value not in ("", "None") else math.nan


def summarise(rows: list[dict[str, str]], wall_s: float) -> dict[str, Any]:
    """The campaign's figures of one part's ``runs.csv``."""
    strikes = [r for r in rows if r["event"] == "ground_strike"]
    failures = [r for r in rows if r["error"] and r["event"] != "ground_strike"]
    finite = all(math.isfinite(_float(r["tension_top_max_N"])) and math.isfinite(_float(r["hull_altitude_min_m"]))
                 for r in rows if not r["error"] or r["tension_top_max_N"])
    per_step = [_float(r["newton_iterations"]) / _float(r["steps"]) for r in rows if _float(r["steps"]) > 0]
    return {
        "runs": len(rows),
        "solver_failures": len(failures),
        "non_finite": 0 if finite else sum(1 for r in rows if not math.isfinite(_float(r["tension_top_max_N"]))),
        "ground_strikes": len(strikes),
        "hull_altitude_min_m": min(_float(r["hull_altitude_min_m"]) for r in rows),
        "hull_clearance_min_m": min(_float(r["hull_clearance_min_m"]) for r in rows),
        "newton_iterations_per_step_max": max(per_step) if per_step else math.nan,
        "step_subdivisions": int(sum(_float(r["step_subdivisions"]) for r in rows)),
        "step_subdivisions_max": int(max(_float(r["step_subdivisions"]) for r in rows)),
        "wall_time_s": wall_s,
        "strikes": [{"condition": r["condition"], "seed": r["seed"], "error": r["error"], "reproduce": r["reproduce"]}
                    for r in strikes],
        "failures": [{"condition": r["condition"], "seed": r["seed"], "error": r["error"], "reproduce": r["reproduce"]}
                     for r in failures],
    }


def run_part(spec: Path, config: Path, out: Path, jobs: int, scheduler: str | None) -> dict[str, Any]:
    command = [sys.executable, "-m", "tether_sim.cli", "sweep", "--spec", str(spec), "--config", str(config),
               "--out", str(out), "--json"] + (["--scheduler", scheduler] if scheduler else ["--jobs", str(jobs)])
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if done.returncode != 0:
        raise SystemExit(f"stress: {' '.join(command)} exited {done.returncode}: {done.stderr.strip()[-500:]}")
    with open(out / "runs.csv", newline="", encoding="utf-8") as stream:
        return {"command": " ".join(command), **summarise(list(csv.DictReader(stream)), wall)}


def table(results: dict[str, dict[str, dict[str, Any]]]) -> str:
    head = ("| configuration | part | runs | solver failures | non-finite | ground strikes | lowest hull altitude (m) "
            "| lowest hull clearance (m) | Newton iterations per step (worst run's mean) "
            "| subdivisions (all / worst run) | wall time (s) |\n|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for config, parts in results.items():
        for part, r in parts.items():
            lines.append(f"| {config} | {part} | {r['runs']} | {r['solver_failures']} | {r['non_finite']} "
                         f"| {r['ground_strikes']} | {r['hull_altitude_min_m']:.1f} | {r['hull_clearance_min_m']:.1f} "
                         f"| {r['newton_iterations_per_step_max']:.2f} | {r['step_subdivisions']} / "
                         f"{r['step_subdivisions_max']} | {r['wall_time_s']:.0f} |")
    return head + "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "out" / "stress"), help="folder for the specs and the sweeps")
    parser.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS))
    parser.add_argument("--configs", nargs="+", choices=list(CONFIGS), default=list(CONFIGS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=3600.0, help="s, each turbulence run")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--scheduler", help="a Dask scheduler address instead of the local pool")
    parser.add_argument("--record", default=str(ROOT / "bench" / "results_stress.json"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    specs = write_specs(out / "specs", args.seeds, args.duration)
    results: dict[str, dict[str, dict[str, Any]]] = {}
    for config in args.configs:
        for part in args.parts:
            r = run_part(specs[part], CONFIGS[config], out / config / part, args.jobs, args.scheduler)
            results.setdefault(config, {})[part] = r
            print(f"{config} {part}: {r['runs']} runs, {r['solver_failures']} failures, {r['ground_strikes']} "
                  f"strikes, {r['wall_time_s']:.0f} s", file=sys.stderr, flush=True)
    record = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": {"node": platform.node(), "processor": platform.processor() or platform.machine(),
                    "python": platform.python_version()},
        "seeds": args.seeds, "duration_s": args.duration, "jobs": args.jobs, "results": results,
    }
    Path(args.record).write_text(json.dumps(record, indent=1) + "\n")
    print(table(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
