"""``tether-sim``: the simulator's physics from the command line, without ROS.

Every command reads the parameter file (``--config``, default ``config/kari_32m.yaml``) and
``--set section.key=value`` overrides, validated the same way the ROS nodes validate theirs.
A bad argument or parameter exits with status 2 and one line saying why; a run that fails
(no static shape, solver failure) exits with status 1 and one line.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from .cable import CableSolverError
from .params import ParameterError, Params, load_params
from .scenarios import PrescribedMotion, run_prescribed_motion, static_cable
from .statics import StaticsError

PROG = "tether-sim"


class UsageError(Exception):
    """A command-line argument is invalid (exit status 2)."""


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
        "--wind", type=_finite, metavar="U", help="uniform horizontal wind speed (m/s); default: the config's wind.speed"
    )
    motion = cable.add_mutually_exclusive_group()
    motion.add_argument("--heave", nargs=2, type=_finite, metavar=("AMP", "PERIOD"), help="vertical motion (m, s)")
    motion.add_argument("--surge", nargs=2, type=_finite, metavar=("AMP", "PERIOD"), help="horizontal motion (m, s)")
    cable.add_argument("--duration", type=_finite, metavar="SECONDS", help="length of the motion run (s)")
    cable.add_argument("--json", action="store_true", help="print JSON only")
    _add_common(cable)
    cable.set_defaults(handler=_cmd_cable)
    return parser


def _load(args: argparse.Namespace) -> Params:
    return load_params(args.config, args.set)


def _progress_printer(label: str) -> Any:
    """A progress callback writing a percentage to stderr (only when stderr is a terminal)."""
    if not sys.stderr.isatty():
        return None
    last = [-1]

    def show(fraction: float) -> None:
        percent = int(100 * min(max(fraction, 0.0), 1.0))
        if percent != last[0]:
            last[0] = percent
            end = "\n" if percent == 100 else ""
            print(f"\r{label}: {percent:3d}%", end=end, file=sys.stderr, flush=True)

    return show


def _cmd_cable(args: argparse.Namespace) -> dict[str, Any]:
    params = _load(args)
    X, Z = args.top
    if Z <= 0.0:
        raise UsageError(f"--top Z = {Z:g}: the top must be above the anchor (Z > 0 m)")
    wind = params.wind.speed if args.wind is None else args.wind
    if not 0.0 <= wind <= 80.0:
        raise UsageError(f"--wind {wind:g}: expected a wind speed in [0, 80] m/s")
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
    result = run_prescribed_motion(
        params, (X, Z), wind, motion, args.duration, progress=None if args.json else _progress_printer("cable")
    )
    summary = _static_summary(result.static)
    summary.update(
        {
            "tension_top": _stats(result.tension_top_N),
            "tension_ground": _stats(result.tension_ground_N),
            "top_position_error_max_m": result.top_position_error_max_m,
            "duration_s": args.duration,
            "dt_s": params.sim.dt,
            "nodes": params.tether.nodes,
            "steps": result.steps,
            "newton_iterations": result.newton_iterations,
            "step_subdivisions": result.subdivisions,
        }
    )
    return summary


def _stats(samples: Any) -> dict[str, float]:
    return {
        "mean": float(samples.mean()),
        "std": float(samples.std()),
        "min": float(samples.min()),
        "max": float(samples.max()),
    }


def _static_summary(shape: Any) -> dict[str, Any]:
    return {
        "tension_top_N": shape.tension_top,
        "tension_ground_N": shape.tension_ground,
        "tether_angle_top_deg": math.degrees(shape.angle_top),
        "tether_angle_ground_deg": math.degrees(shape.angle_ground),
    }


def _print_human(summary: dict[str, Any]) -> None:
    for key, value in summary.items():
        if isinstance(value, dict):
            inner = ", ".join(f"{k} {v:.6g}" for k, v in value.items())
            print(f"{key:28s} {inner}")
        elif isinstance(value, float):
            print(f"{key:28s} {value:.6g}")
        else:
            print(f"{key:28s} {value}")


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``tether-sim``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        summary = args.handler(args)
    except (UsageError, ParameterError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except (StaticsError, CableSolverError, ValueError) as exc:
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
