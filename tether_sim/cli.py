"""``tether-sim``: the simulator's physics from the command line, without ROS.

Every command reads the parameter file (``--config``, default ``config/kari_32m.yaml``) and
``--set section.key=value`` overrides, validated the same way the ROS nodes validate theirs.
A bad argument or parameter exits with status 2 and one line saying why; a run that fails
(no static shape, solver failure) exits with status 1 and one line.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .cable import CableSolverError
from .parallel import DaskUnavailableError, SchedulerAddressError, SchedulerError, fraction_bar
from .params import ParameterError, Params, flatten, load_params, parameter_spec, parameter_specs, with_overrides
from .scenarios import PrescribedMotion, Statistics, run_prescribed_motion, static_cable
from .simulation import GroundClearanceError
from .statics import StaticsError
from .studies import RunFailedError
from .sweep import SpecError
from .system import CoupledSolverError, TrimError

PROG = "tether-sim"


class UsageError(Exception):
    """A command-line argument is invalid (exit status 2)."""


class RunEndedError(Exception):
    """A run ended part-way (a ground strike, a solver failure) after its outputs were written (exit status 1)."""


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config",
        metavar="FILE",
        help="parameter file (ros__parameters YAML) laid over the default config/kari_32m.yaml",
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        help="override one parameter, e.g. --set tether.elastic_modulus=5e9 (repeatable)",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            "Tethered-aerostat simulator: Bliek's extensible tether by the implicit box method. "
            "Ground frame: x downwind, z up, origin at the tether anchor; SI units; angles in degrees "
            "above the horizontal."
        ),
        epilog="Run '%(prog)s COMMAND --help' for the options of each command.",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True

    cable = commands.add_parser(
        "cable",
        help="static tether between the anchor and a pinned top point; optionally a heave or surge run",
        description=(
            "Solve the static tether from the anchor (0, 0) to the top pinned at (X, Z) m in a uniform "
            "horizontal wind, and print tension_top_N, tension_ground_N, tether_angle_top_deg and "
            "tether_angle_ground_deg. With --heave or --surge the top then moves harmonically from t = 0, "
            "z(t) = Z + AMP sin(2 pi t / PERIOD) (or the same in x), for --duration seconds, starting from "
            "the static shape; the output adds tension_top and tension_ground (mean, std, min, max in N over "
            "the run, sampled every 0.01 s) and top_position_error_max_m (largest distance between the "
            "tether's integrated top node and the prescribed point)."
        ),
    )
    cable.add_argument("--top", nargs=2, type=_finite, metavar=("X", "Z"), required=True, help="top position (m)")
    cable.add_argument(
        "--wind",
        type=_finite,
        metavar="U",
        help="uniform horizontal wind speed (m/s); default: the config's wind.speed",
    )
    motion = cable.add_mutually_exclusive_group()
    motion.add_argument("--heave", nargs=2, type=_finite, metavar=("AMP", "PERIOD"), help="vertical motion (m, s)")
    motion.add_argument("--surge", nargs=2, type=_finite, metavar=("AMP", "PERIOD"), help="horizontal motion (m, s)")
    cable.add_argument("--duration", type=_finite, metavar="SECONDS", help="length of the motion run (s)")
    cable.add_argument("--json", action="store_true", help="print JSON only")
    _add_common(cable)
    cable.set_defaults(handler=_cmd_cable)

    _add_study_commands(commands)

    table = commands.add_parser(
        "params",
        help="print every parameter with its unit, value, allowed range and meaning (Markdown)",
        description="Print the parameter table (docs/parameters.md has a copy: tools/update_readme_params.py).",
    )
    _add_common(table)
    table.set_defaults(handler=_cmd_params)
    _add_bag_commands(commands)
    return parser


def _add_parallel(parser: argparse.ArgumentParser) -> None:
    """--jobs N | --scheduler ADDRESS: where the independent runs of a study go (tether_sim/parallel.py)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=int, metavar="N",
                       help="local parallel processes; default: the number of cores (1: in this process)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the Dask distributed cluster of this scheduler, e.g. tcp://127.0.0.1:8786 "
                            "(needs the optional extra: pip install 'tether_sim[dask]')")


def _check_jobs(args: argparse.Namespace) -> None:
    if getattr(args, "jobs", None) is not None and args.jobs < 1:
        raise UsageError(f"--jobs {args.jobs}: expected at least 1")


def _add_turbulence_condition(parser: argparse.ArgumentParser, duration_help: str) -> None:
    """--wind, --sigma, --duration: one turbulence condition (turbulence and spectral)."""
    parser.add_argument("--wind", type=_finite, metavar="U", help="mean wind (m/s); default: wind.speed")
    parser.add_argument("--sigma", type=_finite, metavar="S", help="target gust intensity (m/s)")
    parser.add_argument("--duration", type=_finite, metavar="T", help=duration_help)


def _add_study_commands(commands: Any) -> None:
    """trim, discrete, turbulence, table3, spectral, figures: the coupled aerostat-tether model."""
    trim = commands.add_parser(
        "trim",
        help="trimmed aerostat and tether in a steady wind",
        description=(
            "Trim in the mean wind: pitch from the moment about the confluence point, tether top force from the "
            "force balance, static tether to the anchor, density at the hull's altitude iterated to a fixed point. "
            "Prints pitch_deg, alpha_deg, tension_top_N, tension_ground_N, tether_angle_top_deg, altitude_m "
            "(mass centre above the anchor) and downwind_offset_m."
        ),
    )
    trim.add_argument("--wind", type=_finite, metavar="U", help="mean wind speed (m/s); default: wind.speed")
    trim.add_argument("--json", action="store_true", help="print JSON only")
    _add_common(trim)
    trim.set_defaults(handler=_cmd_trim)

    discrete = commands.add_parser(
        "discrete",
        help="one-cosine discrete gust from trim (the note's Fig. 2)",
        description=(
            "Run the coupled model from trim through a one-cosine vertical gust (positive: up-gust) whose onset "
            "is defined at the hull (--gust-start). Writes DIR/timeseries.csv, DIR/summary.json and DIR/fig2.png. "
            "Defaults: the note's reference gust, from the config (20 m/s wind, 4.11 m/s, 131.2 m, 50 s)."
        ),
    )
    discrete.add_argument("--wind", type=_finite, metavar="U", help="mean wind (m/s); default: wind.speed")
    discrete.add_argument("--gust-speed", type=_finite, metavar="UDE", help="peak gust speed (m/s, + up)")
    discrete.add_argument("--gust-length", type=_finite, metavar="H", help="gust length (m)")
    discrete.add_argument("--gust-start", type=_finite, metavar="T0", help="onset of the gust at the hull (s)")
    discrete.add_argument("--duration", type=_finite, default=50.0, metavar="T", help="run length (s); default 50")
    discrete.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    _add_record_interval(discrete)
    discrete.add_argument(
        "--bag", metavar="FILE",
        help="also write the suite's topics to this MCAP bag (no ROS needed), stamped and logged at simulation "
             "time from t = 0: the lead-in before 0 (summary lead_in_start_s) is in timeseries.csv, not in the bag"
    )
    _add_common(discrete)
    discrete.set_defaults(handler=_cmd_discrete)

    turbulence = commands.add_parser(
        "turbulence",
        help="von Karman turbulence run(s) from trim (the note's Table 3 statistics)",
        description=(
            "Run the coupled model in frozen von Karman vertical turbulence (Veers' method on the run's harmonic "
            "grid). Writes DIR/summary.json (gust_sigma_simulated_mps, tension_top_mean_N, tension_top_std_N, "
            "tension_top_max_N, tension_top_min_N, tension_ground_mean_N, tension_ground_std_N, ...), "
            "DIR/timeseries.csv and DIR/turbulence.png. With --seeds N, runs seeds K .. K+N-1 and adds the mean "
            "and spread of each statistic across seeds (DIR/seed_K/ holds each run)."
        ),
    )
    _add_turbulence_condition(turbulence, "run length (s); default turbulence.duration")
    turbulence.add_argument("--seed", type=int, metavar="K", help="random seed; default turbulence.seed")
    turbulence.add_argument("--seeds", type=int, default=1, metavar="N", help="ensemble of N seeds (default 1)")
    _add_parallel(turbulence)
    turbulence.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    _add_record_interval(turbulence)
    turbulence.add_argument(
        "--bag", metavar="FILE",
        help="also write the suite's topics to this MCAP bag (no ROS needed; single seed), stamped and logged at "
             "simulation time from t = 0"
    )
    _add_common(turbulence)
    turbulence.set_defaults(handler=_cmd_turbulence)

    table3 = commands.add_parser(
        "table3",
        help="the note's 24 turbulence conditions in parallel, compared with the published rows",
        description=(
            "All 24 conditions of the note's Table 3 (sigma_w 0.9-4.1 m/s x mean wind 12.5-32.5 m/s, 4.1 not at "
            "12.5), one process per core (or on a Dask cluster: --scheduler). Writes DIR/table3.csv, DIR/table3.json "
            "and DIR/table3.png."
        ),
    )
    table3.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    table3.add_argument("--duration", type=_finite, default=3600.0, metavar="T", help="run length (s); default 3600")
    _add_parallel(table3)
    _add_common(table3)
    table3.set_defaults(handler=_cmd_table3)

    spectral = commands.add_parser(
        "spectral",
        help="linearised prediction of a turbulence run's tension statistics (seconds, no time stepping)",
        description=(
            "Linearise the coupled step about trim (tether and hull, gusts at the hull and, with "
            "wind.gusts_on_tether, at every node of the frozen field) and sum |H(f)|^2 S(f) over the run's harmonic "
            "grid: the std of the tether reaction that a long turbulence run gives in the small-gust limit "
            "(tether_sim/linear.py). Prints gust_sigma_simulated_mps, tension_top_std_N, tension_ground_std_N, the "
            "trimmed tensions and the least-damped mode; --out DIR also writes DIR/transfer.csv and "
            "DIR/spectral.png. --table3: all 24 Table 3 conditions (five linearisations: the std is linear in sigma) "
            "into DIR/spectral_table3.csv, compared with the published rows."
        ),
    )
    _add_turbulence_condition(spectral, "run length whose harmonic grid is used (s); default turbulence.duration")
    spectral.add_argument("--table3", action="store_true", help="all 24 Table 3 conditions (needs --out)")
    spectral.add_argument("--out", metavar="DIR", help="output directory (created)")
    spectral.add_argument("--json", action="store_true", help="print JSON only")
    _add_common(spectral)
    spectral.set_defaults(handler=_cmd_spectral)

    figures = commands.add_parser(
        "figures",
        help="the note's Figs. 2, 3 (gust length sweep) and 4 (tether modulus sweep) as PNG and CSV",
        description=(
            "Fig. 2: the reference gust. Fig. 3: the gust length swept from 0.5 to 8 hull lengths. Fig. 4: the "
            "tether modulus swept from 1 to 25 GPa. PNGs with the CSV data behind each in DIR."
        ),
    )
    figures.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    figures.add_argument("--duration", type=_finite, default=50.0, metavar="T", help="run length (s); default 50")
    _add_parallel(figures)
    _add_common(figures)
    figures.set_defaults(handler=_cmd_figures)

    winch = commands.add_parser(
        "winch",
        help="a scripted winch run from trim: reel speed against time from a CSV (t_s, speed_mps)",
        description=(
            "Run the coupled model from trim with the winch driven by the profile FILE (CSV with the columns t_s "
            "and speed_mps: the commanded reel speed in m/s, + pays out, linear between rows, held before the first "
            "and after the last), within the winch's limits (section winch). Writes DIR/timeseries.csv (with "
            "tether_length_m and reel_speed_mps), DIR/summary.json and DIR/winch.png; --bag also writes the suite's "
            "topics."
        ),
    )
    winch.add_argument("--profile", metavar="FILE", required=True, help="the reel-speed profile (CSV: t_s,speed_mps)")
    winch.add_argument("--wind", type=_finite, metavar="U", help="mean wind (m/s); default: wind.speed")
    winch.add_argument("--sigma", type=_finite, metavar="S",
                       help="von Karman turbulence of this intensity (m/s); default: a steady wind")
    winch.add_argument("--duration", type=_finite, metavar="T", required=True, help="run length (s)")
    winch.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    _add_record_interval(winch)
    winch.add_argument("--bag", metavar="FILE", help="also write the suite's topics to this MCAP bag (no ROS needed), "
                                                     "stamped and logged at simulation time from t = 0")
    _add_common(winch)
    winch.set_defaults(handler=_cmd_winch)

    sweep = commands.add_parser(
        "sweep",
        help="turbulence runs over conditions x seeds from a spec file; per-run statistics and the Gumbel design load",
        description=(
            "Run every condition of the spec FILE (YAML or CSV: wind, sigma, duration, any section.key parameter, "
            "seed_base and seeds; see docs/examples/sweep_example.yaml) for each of its seeds, from trim, on the "
            "local pool or a Dask cluster. Writes DIR/runs.csv (one row per run: tension statistics at both ends, "
            "extreme pitch, lowest hull altitude and tether clearance, ground report, or the error of a failed run), "
            "DIR/conditions.csv (one row per condition: spread across seeds and the design load, the most probable "
            "maximum and the 90 % quantile of the one-run maximum top tension from a maximum-likelihood Gumbel fit "
            "of the per-seed maxima), DIR/design_load.png (Gumbel probability plot) and DIR/summary.json."
        ),
    )
    sweep.add_argument("--spec", metavar="FILE", required=True, help="the sweep spec (.yaml, .yml or .csv)")
    sweep.add_argument("--out", metavar="DIR", required=True, help="output directory (created)")
    sweep.add_argument("--json", action="store_true", help="print the summary as JSON")
    _add_parallel(sweep)
    _add_common(sweep)
    sweep.set_defaults(handler=_cmd_sweep)


def _load(args: argparse.Namespace) -> Params:
    return load_params(args.config, args.set)


def _cmd_cable(args: argparse.Namespace) -> dict[str, Any]:
    params = _load(args)
    X, Z = args.top
    if Z <= 0.0:
        raise UsageError(f"--top Z = {Z:g}: the top must be above the anchor (Z > 0 m)")
    wind = params.wind.speed if args.wind is None else args.wind
    try:
        wind = parameter_spec("wind.speed").check(wind)  # the table's range of a wind speed
    except ParameterError as exc:
        raise UsageError(f"--wind: {exc}") from None
    motion_args = args.heave or args.surge
    if motion_args is None and args.duration is not None:
        raise UsageError("--duration needs --heave AMP PERIOD or --surge AMP PERIOD")
    if motion_args is not None and args.duration is None:
        raise UsageError("--heave/--surge need --duration SECONDS")
    if motion_args is None:
        shape = static_cable(params, (X, Z), wind)
        return _static_summary(shape)
    amplitude, period = motion_args
    try:
        motion = PrescribedMotion(axis=1 if args.heave else 0, amplitude=amplitude, period=period)
    except ValueError as exc:
        raise UsageError(f"--{'heave' if args.heave else 'surge'}: {exc}") from None
    if not 0.0 < args.duration <= 1.0e6:
        raise UsageError(f"--duration {args.duration:g}: expected a number of seconds in (0, 1e6]")
    with fraction_bar("cable", args.duration, enabled=not args.json) as bar:
        result = run_prescribed_motion(params, (X, Z), wind, motion, args.duration, progress=bar)
    summary = _static_summary(result.static)
    summary.update(
        {
            "tension_top": Statistics.of(result.tension_top_N).as_dict(),
            "tension_ground": Statistics.of(result.tension_ground_N).as_dict(),
            "top_position_error_max_m": result.top_position_error_max_m,
            "ground_contact_s": result.ground_contact_s,
            "grounded_length_max_m": float(np.max(result.grounded_length_m)),
            "duration_s": args.duration,
            "dt_s": params.sim.dt,
            "nodes": params.tether.nodes,
            "steps": result.steps,
            "newton_iterations": result.newton_iterations,
            "step_subdivisions": result.subdivisions,
        }
    )
    return summary


def _study_params(args: argparse.Namespace, **mapping: str) -> Params:
    """Parameters with the command's options (``option name -> parameter key``) laid over them."""
    params = _load(args)
    overrides = {
        key: getattr(args, option) for option, key in mapping.items() if getattr(args, option, None) is not None
    }
    return with_overrides(params, overrides) if overrides else params


def _out_dir(path: str) -> Path:
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {path}: cannot create the directory ({exc.strerror})") from None
    return out


def _write_csv(path: Path, result: Any) -> None:
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(list(result.columns))
        for row in result.rows():
            writer.writerow([f"{v:.10g}" for v in row])


def _write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")


def _cmd_trim(args: argparse.Namespace) -> dict[str, Any]:
    from .studies import trim_summary

    params = _study_params(args, wind="wind.speed")
    return trim_summary(params)


def _add_record_interval(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--record-interval", type=_finite, metavar="SECONDS",
        help="keep one level of the time series every SECONDS (a whole number of steps); default: every step. "
        "The summary's statistics are over every step either way",
    )


def _record_every(args: argparse.Namespace, params: Any) -> int:
    """``--record-interval`` as a whole number of steps (>= 1)."""
    interval = getattr(args, "record_interval", None)
    if interval is None:
        return 1
    dt = params.sim.dt
    steps = round(interval / dt)
    if steps < 1 or abs(steps * dt - interval) > 1e-9 * max(1.0, interval):
        raise UsageError(f"--record-interval {interval:g}: expected a positive whole number of steps of {dt:g} s")
    return steps


def _cmd_discrete(args: argparse.Namespace) -> dict[str, Any]:
    from .plots import plot_discrete
    from .studies import run_discrete

    params = _study_params(
        args, wind="wind.speed", gust_speed="gust.speed", gust_length="gust.length", gust_start="gust.start"
    )
    if not 0.0 < args.duration <= 1.0e6:
        raise UsageError(f"--duration {args.duration:g}: expected a number of seconds in (0, 1e6]")
    return _run_and_write(args, params, "discrete", lambda bar, sink: run_discrete(
        params, args.duration, progress=bar, telemetry_sink=sink, record_every=_record_every(args, params)),
        plot_discrete, "fig2.png")


def _run_and_write(args: argparse.Namespace, params: Params, name: str,
                   run: Callable[[Callable[[float], None], Callable[[Any], None] | None], Any],
                   plot: Callable[[Any, Path], None], figure: str) -> dict[str, Any]:
    """One recorded run of ``args.duration`` s: ``run(progress, telemetry_sink)`` under a progress bar, then
    DIR/timeseries.csv, DIR/summary.json, DIR/``figure`` by ``plot`` and, with ``--bag``, the bag."""
    out = _out_dir(args.out)
    recorded: list[Any] = []
    sink = recorded.append if args.bag else None
    with fraction_bar(name, args.duration) as bar:
        result, failure = _result_or_failure(lambda: run(bar, sink))
    _write_csv(out / "timeseries.csv", result)
    _write_json(out / "summary.json", result.summary)
    plot(result, out / figure)
    if args.bag:
        result.summary["bag"] = _write_bag(args.bag, recorded, params)
    _raise_failure(failure, out)
    return result.summary


def _result_or_failure(run: Callable[[], Any]) -> tuple[Any, Exception | None]:
    """``run()``'s result, or, for a run that ended part-way, what it computed up to then and the failure."""
    try:
        return run(), None
    except RunFailedError as exc:
        return exc.result, exc


def _raise_failure(failure: Exception | None, out: Path) -> None:
    """After a failed run's partial outputs are written: its one line (exit status 1)."""
    if failure is not None:
        raise RunEndedError(f"{failure}; what was computed up to then is in {out}/")


def _cmd_winch(args: argparse.Namespace) -> dict[str, Any]:
    from .plots import plot_winch
    from .studies import run_winch, turbulence_params
    from .winch import WinchProfile

    base = _study_params(args, wind="wind.speed")
    if not 0.0 < args.duration <= 1.0e6:
        raise UsageError(f"--duration {args.duration:g}: expected a number of seconds in (0, 1e6]")
    try:
        profile = WinchProfile.from_csv(args.profile)
    except OSError as exc:
        raise UsageError(f"--profile {args.profile}: {exc.strerror}") from None
    except ValueError as exc:
        raise UsageError(f"--profile: {exc}") from None
    kind, params = "steady", base
    if args.sigma is not None:
        kind = "turbulence"
        params = turbulence_params(base, base.wind.speed, args.sigma, max(args.duration, 1.0), base.turbulence.seed)
    return _run_and_write(args, params, "winch", lambda bar, sink: run_winch(
        params, profile, args.duration, kind, progress=bar, telemetry_sink=sink,
        record_every=_record_every(args, params)), plot_winch, "winch.png")


def _write_bag(path: str, recorded: list[Any], params: Params) -> dict[str, Any]:
    """The offline bag of a run: the live suite's topics, types and frames, stamped with sim time.

    The bag holds the steps from t = 0 (stamp, log time and /clock all the run's simulation time, as
    in timeseries.csv and the live suite, whose clock starts at the trim): a lead-in before 0 (the
    discrete gust's) is left out, an MCAP time being unsigned. A bag that cannot be written is
    deleted, never left half-written, and the command exits 1 with the reason (ValueError).
    """
    from .bag import BagError, write_offline_bag
    from .messages import stamp_ns

    kept = [tel for tel in recorded if stamp_ns(tel.time_s) >= 0]
    try:
        summary = write_offline_bag(path, kept, breaking_load=params.tether.breaking_load, dt=params.sim.dt)
    except BagError as exc:
        raise ValueError(f"--bag: {exc}") from None
    except Exception as exc:  # the run is computed: whatever fails here is the writing (no file is left)
        raise ValueError(f"--bag: cannot write {path}: {type(exc).__name__}: {exc}") from None
    left_out = -recorded[0].time_s if len(kept) < len(recorded) else 0.0
    return {"file": str(path), "messages": summary.message_count, "start_s": summary.start_ns * 1e-9,
            "duration_s": summary.duration_s, "lead_in_left_out_s": left_out}


def _cmd_turbulence(args: argparse.Namespace) -> dict[str, Any]:
    from .plots import plot_turbulence
    from .studies import ensemble_summary, run_turbulence, run_turbulence_seeds, turbulence_params

    base = _study_params(args)
    wind = base.wind.speed if args.wind is None else args.wind
    sigma = base.turbulence.sigma if args.sigma is None else args.sigma
    duration = base.turbulence.duration if args.duration is None else args.duration
    seed = base.turbulence.seed if args.seed is None else args.seed
    if args.seeds < 1:
        raise UsageError(f"--seeds {args.seeds}: expected a number of runs >= 1")
    if args.bag and args.seeds > 1:
        raise UsageError("--bag records one run: use it without --seeds")
    _check_jobs(args)
    params = turbulence_params(base, wind, sigma, duration, seed)
    out = _out_dir(args.out)
    if args.seeds == 1:
        recorded: list[Any] = []
        with fraction_bar(f"turbulence seed {seed}", duration) as bar:
            result, failure = _result_or_failure(lambda: run_turbulence(
                params, progress=bar, telemetry_sink=recorded.append if args.bag else None,
                record_every=_record_every(args, params)))
        if args.bag:
            result.summary["bag"] = _write_bag(args.bag, recorded, params)
        _write_csv(out / "timeseries.csv", result)
        _write_json(out / "summary.json", result.summary)
        plot_turbulence(result, out / "turbulence.png")
        _raise_failure(failure, out)
        return result.summary
    seeds = [seed + k for k in range(args.seeds)]
    results = run_turbulence_seeds(params, seeds, args.jobs, scheduler=args.scheduler)
    for k, result in zip(seeds, results, strict=True):
        run_dir = _out_dir(str(out / f"seed_{k}"))
        _write_csv(run_dir / "timeseries.csv", result)
        _write_json(run_dir / "summary.json", result.summary)
        plot_turbulence(result, run_dir / "turbulence.png")
    summaries = [r.summary for r in results]
    ensemble = {"runs": summaries, "ensemble": ensemble_summary(summaries)}
    _write_json(out / "summary.json", ensemble)
    return ensemble["ensemble"]


def _cmd_table3(args: argparse.Namespace) -> dict[str, Any]:
    from .plots import plot_table3
    from .studies import TABLE3_PUBLISHED, run_table3

    params = _load(args)
    if not 0.0 < args.duration <= 1.0e6:
        raise UsageError(f"--duration {args.duration:g}: expected a number of seconds in (0, 1e6]")
    _check_jobs(args)
    out = _out_dir(args.out)
    rows = run_table3(params, args.duration, args.jobs, scheduler=args.scheduler)
    columns = ["gust_sigma_target_mps", "wind_mps", "gust_sigma_simulated_mps", "tension_top_mean_N",
               "tension_top_std_N", "published_gust_sigma_simulated_mps", "published_tension_top_mean_N",
               "published_tension_top_std_N", "tension_top_trim_N", "tension_top_max_N", "tension_top_min_N",
               "tension_ground_mean_N", "tension_ground_std_N", "altitude_trim_m", "hull_altitude_min_m",
               "hull_clearance_min_m", "wall_time_s", "event", "error", "reproduce"]
    for row in rows:
        published = TABLE3_PUBLISHED.get((row["gust_sigma_target_mps"], row["wind_mps"]))
        if published:
            row["published_gust_sigma_simulated_mps"], row["published_tension_top_mean_N"], row[
                "published_tension_top_std_N"] = published
    with open(out / "table3.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    _write_json(out / "table3.json", rows)
    plot_table3(rows, out / "table3.png")
    return {"rows": len(rows), "failed": sum(bool(r["error"]) for r in rows),
            "ground_strikes": sum(r.get("event") == "ground_strike" for r in rows), "out": str(out)}


def _spectral_summary(estimate: Any) -> dict[str, Any]:
    mode = estimate.least_damped
    return {
        "gust_sigma_simulated_mps": estimate.gust_sigma_mps,
        "tension_top_trim_N": estimate.tension_top_N,
        "tension_top_std_N": estimate.tension_top_std_N,
        "tension_ground_trim_N": estimate.tension_ground_N,
        "tension_ground_std_N": estimate.tension_ground_std_N,
        "variance_share_below_0p05_hz": estimate.variance_below(0.05),
        "least_damped_mode": {"growth_rate_per_s": mode.growth_rate_per_s, "frequency_hz": mode.frequency_hz},
    }


def _cmd_spectral(args: argparse.Namespace) -> dict[str, Any]:
    from .linear import spectral_tension
    from .plots import plot_spectral
    from .studies import spectral_table3

    if args.table3 and (args.wind is not None or args.sigma is not None):
        raise UsageError("--table3 runs the note's own winds and intensities: drop --wind and --sigma")
    base = _study_params(args, wind="wind.speed", sigma="turbulence.sigma", duration="turbulence.duration")
    if not args.table3 and base.turbulence.sigma <= 0.0:
        raise UsageError(f"--sigma {base.turbulence.sigma:g}: expected a gust intensity > 0 m/s")
    if not args.table3:
        estimate = spectral_tension(base)
        summary = {"wind_mps": base.wind.speed, "gust_sigma_target_mps": base.turbulence.sigma,
                   **_spectral_summary(estimate)}
        if args.out:
            out = _out_dir(args.out)
            with open(out / "transfer.csv", "w", newline="", encoding="utf-8") as stream:
                writer = csv.writer(stream)
                writer.writerow(["frequency_hz", "gust_psd_m2ps2_per_hz", "tension_top_gain_N_per_mps",
                                 "tension_top_phase_deg", "tension_ground_gain_N_per_mps", "tension_ground_phase_deg",
                                 "tension_top_psd_N2_per_hz"])
                for f, s, top, ground in zip(estimate.frequency_hz, estimate.gust_psd, estimate.response_top,
                                             estimate.response_ground, strict=True):
                    writer.writerow([f"{f:.6g}", f"{s:.6g}", f"{abs(top):.6g}", f"{math.degrees(np.angle(top)):.4f}",
                                     f"{abs(ground):.6g}", f"{math.degrees(np.angle(ground)):.4f}",
                                     f"{abs(top) ** 2 * s:.6g}"])
            _write_json(out / "summary.json", summary)
            plot_spectral(estimate, out / "spectral.png", f"U = {base.wind.speed:g} m/s, sigma_w = "
                          f"{base.turbulence.sigma:g} m/s")
        return summary
    if not args.out:
        raise UsageError("--table3 writes DIR/spectral_table3.csv: give --out DIR")
    out = _out_dir(args.out)
    rows = spectral_table3(base)
    with open(out / "spectral_table3.csv", "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    _write_json(out / "spectral_table3.json", rows)
    # against the published rows per m/s of *simulated* intensity (the note's scatter 0.82-0.90 for 0.9)
    from .note import note_data

    compared = [r for r in rows if r["published_tension_top_std_N"] is not None and not r["error"]]
    diffs = [note_data().spread_residual_percent(r["tension_top_std_N"], r["gust_sigma_simulated_mps"], r["wind_mps"],
                                                 r["gust_sigma_target_mps"]) for r in compared]
    return {"rows": len(rows), "failed": sum(bool(r["error"]) for r in rows), "out": str(out),
            "spread_per_sigma_diff_vs_published_pct_min": min(diffs, default=None),
            "spread_per_sigma_diff_vs_published_pct_max": max(diffs, default=None)}


def _cmd_figures(args: argparse.Namespace) -> dict[str, Any]:
    from .plots import plot_discrete, plot_peaks, plot_sweep
    from .studies import run_discrete_sweep

    params = _load(args)
    _check_jobs(args)
    out = _out_dir(args.out)
    hull_length = params.hull.length
    lengths = [f * hull_length for f in (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)]
    moduli = [1e9, 2e9, 4e9, 8e9, 16.3e9, 25e9]
    reference = run_discrete_sweep(params, "gust.length", [params.gust.length], args.duration, 1, progress=False)[0]
    _write_csv(out / "fig2_timeseries.csv", reference)
    plot_discrete(reference, out / "fig2.png")
    summary: dict[str, Any] = {"fig2": {k: reference.summary[k] for k in ("tension_top_trim_N", "tension_top_max_N",
                                                                          "tension_top_min_N", "time_of_max_s")}}
    for name, key, values, label, scale, unit, log_x in (
        ("fig3", "gust.length", lengths, "gust length H", 1.0, "m", False),
        ("fig4", "tether.elastic_modulus", moduli, "tether modulus E", 1e-9, "GPa", True),
    ):
        results = run_discrete_sweep(params, key, values, args.duration, args.jobs, scheduler=args.scheduler)
        labels = [f"{label} = {v * scale:g} {unit}" for v in values]
        plot_sweep(results, labels, out / f"{name}.png", f"Tether reaction, reference gust, {label} varied")
        peaks = [r.summary["tension_top_max_N"] for r in results]
        trims = [r.summary["tension_top_trim_N"] for r in results]
        plot_peaks([v * scale for v in values], peaks, trims, out / f"{name}_peaks.png", f"{label} ({unit})",
                   f"Peak tether reaction against {label}", log_x)
        with open(out / f"{name}.csv", "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(["t_s", *[f"tension_top_N[{key}={v:g}]" for v in values]])
            # the runs' lead-ins differ (the hull's trimmed position does): a common grid from the latest start
            first = max(float(r.columns["t_s"][0]) for r in results)
            grid = results[0].columns["t_s"][results[0].columns["t_s"] >= first - 1e-9]
            series = [np.interp(grid, r.columns["t_s"], r.columns["tension_top_N"]) for r in results]
            for i, t in enumerate(grid):
                writer.writerow([f"{t:.6g}", *[f"{column[i]:.8g}" for column in series]])
        with open(out / f"{name}_peaks.csv", "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow([key, "tension_top_trim_N", "tension_top_max_N", "tension_top_min_N", "time_of_max_s"])
            for v, r in zip(values, results, strict=True):
                s = r.summary
                writer.writerow([f"{v:g}", s["tension_top_trim_N"], s["tension_top_max_N"], s["tension_top_min_N"],
                                 s["time_of_max_s"]])
        summary[name] = [{key: v, "tension_top_max_N": p, "tension_top_trim_N": tr}
                         for v, p, tr in zip(values, peaks, trims, strict=True)]
    _write_json(out / "figures.json", summary)
    return summary


def _cmd_sweep(args: argparse.Namespace) -> dict[str, Any]:
    import time

    from .plots import plot_design_load
    from .sweep import DESIGN_QUANTILE, gumbel_fits, load_spec, run_sweep, summarise_conditions, write_rows

    base = _load(args)
    _check_jobs(args)
    conditions = load_spec(args.spec, base)
    out = _out_dir(args.out)
    started = time.perf_counter()
    rows = run_sweep(conditions, args.jobs, scheduler=args.scheduler)
    wall = time.perf_counter() - started
    per_condition = summarise_conditions(conditions, rows, DESIGN_QUANTILE)
    write_rows(out / "runs.csv", rows)
    write_rows(out / "conditions.csv", per_condition)
    plot_design_load(gumbel_fits(conditions, rows), out / "design_load.png", DESIGN_QUANTILE)
    summary = {
        "spec": str(args.spec),
        "runs": len(rows),
        "failed": sum(bool(r["error"]) for r in rows),
        "conditions": len(conditions),
        "engine": f"dask {args.scheduler}" if args.scheduler else f"local, {args.jobs or os.cpu_count() or 1} jobs",
        "wall_time_s": wall,
        "design_load_method": "Gumbel fit of the per-seed maxima of the top tension by maximum likelihood; "
                              f"most probable maximum (mode) and {DESIGN_QUANTILE:g} quantile",
        "out": str(out),
    }
    _write_json(out / "summary.json", {**summary, "per_condition": per_condition})
    return summary


def parameter_table(params: Params) -> str:
    """The parameter table in Markdown: name, unit, value in ``params``, allowed values, meaning."""
    values = flatten({name: getattr(params, name) for name in params.__dataclass_fields__})
    lines = ["| parameter | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    for spec in parameter_specs():
        value = values[spec.name]
        shown = f"{value:g}" if isinstance(value, float) else str(value).lower() if isinstance(value, bool) else value
        doc = spec.doc.replace("|", "\\|")
        lines.append(f"| `{spec.name}` | {spec.unit} | {shown} | {spec.allowed} | {doc} |")
    return "\n".join(lines) + "\n"


def _cmd_params(args: argparse.Namespace) -> None:
    print(parameter_table(_load(args)), end="")


def _add_bag_commands(commands: Any) -> None:
    repair = commands.add_parser(
        "bag-repair",
        help="rewrite a truncated MCAP bag (a recorder killed with SIGKILL) into a complete one",
        description=(
            "Read FILE as a stream up to its last complete chunk and write every message found, with its "
            "schemas, channels and QoS metadata, into a complete rosbag2-compatible MCAP file (summary, "
            "statistics, rosbag2 metadata). FILE is replaced unless --output is given. Prints the messages "
            "kept per topic and the time of the last one."
        ),
    )
    repair.add_argument("file", metavar="FILE", help="the MCAP file to repair")
    repair.add_argument("--output", metavar="OUT", help="write the repaired bag here instead of over FILE")
    repair.add_argument("--json", action="store_true", help="print JSON only")
    repair.set_defaults(handler=_cmd_bag_repair)


def _cmd_bag_repair(args: argparse.Namespace) -> dict[str, Any]:
    from pathlib import Path

    from .bag import BagError, repair_bag

    if not Path(args.file).is_file():
        raise UsageError(f"{args.file}: no such file")
    try:
        result = repair_bag(args.file, args.output)
    except BagError as exc:
        raise ValueError(str(exc)) from None
    return {
        "output": str(result.output),
        "was_complete": result.was_complete,
        "messages": result.messages,
        "topics": dict(sorted(result.topics.items())),
        "last_log_time_s": result.last_log_time_ns * 1e-9,
        "source_bytes": result.source_bytes,
        "output_bytes": result.output_bytes,
        "truncation": result.error,
    }


def _static_summary(shape: Any) -> dict[str, Any]:
    return {
        "tension_top_N": shape.tension_top,
        "tension_ground_N": shape.tension_ground,
        "tether_angle_top_deg": math.degrees(shape.angle_top),
        "tether_angle_ground_deg": math.degrees(shape.angle_ground),
        "grounded_length_m": shape.grounded_length,
    }


def _print_human(summary: dict[str, Any]) -> None:
    for key, value in summary.items():
        if isinstance(value, dict):
            inner = ", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in value.items())
            print(f"{key:28s} {inner}")
        elif isinstance(value, float):
            print(f"{key:28s} {value:.6g}")
        else:
            print(f"{key:28s} {value}")


def _warning_line(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  line: str | None = None) -> str:
    """A warning as the command line's one line on stderr (not Python's source-line form)."""
    del filename, lineno, line
    return f"{PROG}: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tether-sim``; returns the exit status."""
    shown = warnings.formatwarning
    warnings.formatwarning = _warning_line  # type: ignore[assignment]
    try:
        return _main(argv)
    finally:  # a caller in the same process (a test, a notebook) keeps its own warning format
        warnings.formatwarning = shown


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        summary = args.handler(args)
    except (UsageError, ParameterError, SpecError, DaskUnavailableError, SchedulerAddressError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except (StaticsError, CableSolverError, CoupledSolverError, TrimError, GroundClearanceError, RunEndedError,
            RunFailedError, ValueError, SchedulerError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 1
    if summary is not None:
        if getattr(args, "json", False):
            print(json.dumps(summary, indent=2))
        else:
            _print_human(summary)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
