"""``tether-sim sweep``: turbulence runs over a list of conditions and seeds, and their design load.

A *spec* file (YAML or CSV, :func:`load_spec`) lists conditions: mean wind, gust intensity, run
length, any parameter (``section.key``, as ``--set`` takes it) and the seeds (a base and a count).
Every (condition, seed) is one :func:`tether_sim.studies.run_turbulence` from trim, run on the local
pool or a Dask cluster (:func:`tether_sim.parallel.run_tasks`). Per run (:func:`run_sweep`): the
statistics of both tensions (:class:`tether_sim.scenarios.Statistics`), the extreme pitch, the
lowest hull altitude, the lowest tether clearance and the ground report of the run summary; a run
that fails (no trim, solver failure, tether through the ground with ``sim.below_anchor: fail``) is
a row with its error, never a gap. Per condition (:func:`summarise_conditions`): the spread across
seeds and the **design load**, from a Gumbel fit of the per-seed maxima of the top tension
(:mod:`tether_sim.extremes`): the most probable one-run maximum and its 90 % quantile.
"""

from __future__ import annotations

import csv
import io
import math
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .cable import CableSolverError
from .extremes import GumbelFit, fit_gumbel_mle, fit_gumbel_moments
from .parallel import run_tasks
from .params import ParameterError, Params, flatten, with_overrides, yaml_load
from .simulation import HullNearGroundWarning
from .statics import StaticsError
from .studies import RunFailedError, failed_run_row, run_discrete, run_turbulence, run_winch
from .system import TrimError
from .winch import WinchProfile

__all__ = [
    "DESIGN_QUANTILE",
    "RUN_COLUMNS",
    "SpecError",
    "SweepCondition",
    "load_spec",
    "run_sweep",
    "summarise_conditions",
]

DESIGN_QUANTILE = 0.9
"""Non-exceedance probability of the reported design quantile of the one-run maximum."""

MAX_SEEDS = 10_000
"""Largest number of seeds of one condition."""

PHYSICS_ERRORS = (TrimError, RunFailedError, StaticsError, CableSolverError)
"""A run that raises one of these is reported as a row with the error (it could not start, or it ended part-way:
then with what it reached, the event and the command that reproduces it)."""

# spec key -> parameter key (None: not a parameter); "seeds" is the count
SPEC_KEYS: dict[str, str | None] = {
    "name": None,
    "wind": "wind.speed",
    "sigma": "turbulence.sigma",
    "duration": "turbulence.duration",
    "seed_base": "turbulence.seed",
    "seeds": None,
    "study": None,
    "winch_profile": None,
}
"""The keys a condition may have besides a parameter key ``section.key``. ``study``: ``turbulence`` (the
default: von Karman turbulence from trim) or ``gust`` (the one-cosine gust of the ``gust.*`` keys,
:func:`tether_sim.studies.run_discrete`; one run, no seeds); ``winch_profile``: a reel-speed profile CSV
(``t_s, speed_mps``, as ``tether-sim winch --profile`` takes; a path relative to the spec file) that drives
the winch through a turbulence run (:func:`tether_sim.studies.run_winch`)."""

STUDIES = ("turbulence", "gust")
"""The runs a sweep condition may be (its ``study`` key)."""


class SpecError(ValueError):
    """A sweep spec is invalid; the message names the file, the condition, the key and the allowed values."""


@dataclass(frozen=True)
class SweepCondition:
    """One condition of a sweep: its name, parameters (seed = the base seed) and seeds."""

    index: int  # 1-based, in the order of the spec
    name: str
    params: Params
    seeds: tuple[int, ...]
    overrides: dict[str, Any] = field(default_factory=dict)  # the parameter keys the spec set, not the four above
    study: str = "turbulence"  # STUDIES
    winch_profile: WinchProfile | None = None  # drives the winch through the run (turbulence only)

    def labels(self, keys: Sequence[str] = ()) -> dict[str, Any]:
        """The columns that identify the condition in the output files: name, wind (m/s), target
        intensity (m/s), run length (s), then the parameters ``keys`` (their values in this condition)."""
        p = self.params
        values = flatten({section: getattr(p, section) for section in p.__dataclass_fields__})
        return {
            "condition": self.name,
            "wind_mps": p.wind.speed,
            "gust_sigma_target_mps": p.turbulence.sigma,
            "duration_s": p.turbulence.duration,
            **{key: values[key] for key in keys},
        }


def parameter_columns(conditions: Sequence[SweepCondition]) -> list[str]:
    """The parameter keys that any condition of the sweep sets (besides wind, sigma, duration, seed)."""
    keys: list[str] = []
    for condition in conditions:
        keys.extend(k for k in condition.overrides if k not in keys)
    return keys


# --------------------------------------------------------------------------------------------
# The spec
# --------------------------------------------------------------------------------------------


def _read_spec(path: Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """(defaults, conditions) as raw mappings, from YAML or CSV (by the file's suffix)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"{path}: cannot read the sweep spec ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path}: the sweep spec is not UTF-8 text") from None
    if path.suffix.lower() == ".csv":
        lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
        reader = csv.DictReader(io.StringIO("\n".join(lines)))
        if not reader.fieldnames:
            raise SpecError(f"{path}: empty CSV sweep spec (expected a header row, e.g. wind,sigma,duration,seeds)")
        conditions = []
        for number, row in enumerate(reader, start=1):
            if None in row:
                raise SpecError(f"{path}: condition {number}: more cells than the header has columns")
            conditions.append({k.strip(): _csv_value(v) for k, v in row.items() if v is not None and v.strip()})
        return {}, conditions
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise SpecError(f"{path}: expected a sweep spec ending in .yaml, .yml or .csv")
    try:
        document = yaml_load(text)
    except yaml.YAMLError as exc:
        raise SpecError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(document, Mapping):
        raise SpecError(f"{path}: expected a mapping with 'conditions:' (a list) and optionally 'defaults:'")
    unknown = sorted(set(document) - {"defaults", "conditions"})
    if unknown:
        raise SpecError(f"{path}: unknown top-level key {unknown[0]!r}; allowed: defaults, conditions")
    defaults = document.get("defaults") or {}
    conditions = document.get("conditions")
    if not isinstance(defaults, Mapping):
        raise SpecError(f"{path}: 'defaults' must be a mapping of condition keys")
    if not isinstance(conditions, list) or not all(isinstance(c, Mapping) for c in conditions):
        raise SpecError(f"{path}: 'conditions' must be a list of mappings, e.g. - {{wind: 17.5, sigma: 0.9}}")
    return dict(defaults), [dict(c) for c in conditions]


def _csv_value(text: str) -> Any:
    """A CSV cell read as ``--set`` reads a value (YAML 1.2 scalars: 5e9, true, warn)."""
    try:
        return yaml_load(text.strip())
    except yaml.YAMLError:
        return text.strip()


def _allowed_keys_text() -> str:
    return ", ".join(SPEC_KEYS) + ", or a parameter key section.key (tether-sim params lists them)"


def _build_condition(path: Path, index: int, raw: Mapping[str, Any], base: Params,
                     names: set[str]) -> SweepCondition:
    where = f"{path}: condition {index}"
    overrides: dict[str, Any] = {}
    given_as: dict[str, str] = {}
    for key, value in raw.items():
        key = str(key).strip()
        if key in ("name", "seeds", "study", "winch_profile"):
            continue
        target = SPEC_KEYS.get(key, key if "." in key else None)
        if target is None:
            raise SpecError(f"{where}: unknown key {key!r}; allowed: {_allowed_keys_text()}")
        if target in given_as:
            raise SpecError(f"{where}: {target} given twice (as {given_as[target]!r} and {key!r})")
        given_as[target] = key
        overrides[target] = value
    try:
        params = with_overrides(base, overrides)
    except ParameterError as exc:
        message = str(exc)
        for target, key in given_as.items():  # name the spec's key where it is a short one
            if key != target and message.startswith(target):
                message = f"{key}: {message}"
                break
        raise SpecError(f"{where}: {message}") from None

    count = raw.get("seeds", 1)
    if isinstance(count, bool) or not isinstance(count, (int, float)) or float(count) != int(count) \
            or not 1 <= int(count) <= MAX_SEEDS:
        raise SpecError(f"{where}: seeds = {count!r}: expected an integer in [1, {MAX_SEEDS}] (the number of runs)")
    seed_base = params.turbulence.seed
    seeds = tuple(range(seed_base, seed_base + int(count)))
    try:
        with_overrides(params, {"turbulence.seed": seeds[-1]})
    except ParameterError as exc:
        raise SpecError(f"{where}: seed_base + seeds - 1 = {seeds[-1]}: {exc}") from None
    study = raw.get("study", "turbulence")
    if study not in STUDIES:
        raise SpecError(f"{where}: study = {study!r}: expected one of {', '.join(STUDIES)}")
    profile = None
    if raw.get("winch_profile") is not None:
        if study != "turbulence":
            raise SpecError(f"{where}: winch_profile drives a turbulence run: not with study = {study!r}")
        profile_path = path.parent / str(raw["winch_profile"])
        try:
            profile = WinchProfile.from_csv(profile_path)
        except OSError as exc:
            raise SpecError(f"{where}: winch_profile = {str(raw['winch_profile'])!r}: cannot read {profile_path} "
                            f"({exc.strerror})") from None
        except ValueError as exc:
            raise SpecError(f"{where}: winch_profile = {str(raw['winch_profile'])!r}: {exc}") from None
    if study == "gust" and len(seeds) != 1:
        raise SpecError(f"{where}: seeds = {len(seeds)}: a gust run has no random input (expected 1)")
    if study == "turbulence" and params.turbulence.sigma <= 0.0:
        raise SpecError(f"{where}: sigma = {params.turbulence.sigma:g}: expected a gust intensity in (0, 20] m/s "
                        "(a sweep of calm runs has no spread to fit)")

    name = raw.get("name")
    if name is None:
        name = f"U{params.wind.speed:g}_s{params.turbulence.sigma:g}"
        if name in names:
            name = f"{name}_{index}"
    elif not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.+-]{1,64}", name):
        raise SpecError(f"{where}: name = {name!r}: expected 1-64 letters, digits or _.+-")
    if name in names:
        raise SpecError(f"{where}: name {name!r} is used by another condition")
    names.add(name)
    values = flatten({section: getattr(params, section) for section in params.__dataclass_fields__})
    extra = {k: values[k] for k in overrides if k not in SPEC_KEYS.values()}  # as validated (5e9 -> float)
    return SweepCondition(index, name, params, seeds, extra, study, profile)


def load_spec(path: str | Path, base: Params) -> list[SweepCondition]:
    """The conditions of the sweep spec at ``path`` (YAML or CSV), validated against ``base``.

    YAML::

        defaults:            # optional: every condition's keys unless it sets its own
          duration: 600      # s (turbulence.duration)
          seed_base: 1       # first seed (turbulence.seed)
          seeds: 20          # number of seeds: seed_base .. seed_base + seeds - 1
        conditions:
          - {wind: 17.5, sigma: 0.9}                               # m/s (wind.speed, turbulence.sigma)
          - {name: stiff, wind: 17.5, sigma: 2.5, tether.elastic_modulus: 25e9}

    CSV: a header of the same keys and one row per condition (an empty cell: not set; ``#`` lines
    are comments). Keys not set come from ``base`` (``--config``/``--set``). Raises
    :class:`SpecError` naming the file, the condition, the key, the value and the allowed range.
    """
    path = Path(path)
    defaults, raw_conditions = _read_spec(path)
    if not raw_conditions:
        raise SpecError(f"{path}: no conditions (expected at least one)")
    conditions: list[SweepCondition] = []
    names: set[str] = set()
    for index, raw in enumerate(raw_conditions, start=1):
        merged = {**defaults, **raw}
        conditions.append(_build_condition(path, index, merged, base, names))
    return conditions


# --------------------------------------------------------------------------------------------
# The runs
# --------------------------------------------------------------------------------------------

RUN_COLUMNS = (
    "gust_sigma_simulated_mps",
    "tension_top_mean_N",
    "tension_top_std_N",
    "tension_top_min_N",
    "tension_top_max_N",
    "time_of_tension_top_max_s",
    "tension_ground_mean_N",
    "tension_ground_std_N",
    "tension_ground_min_N",
    "tension_ground_max_N",
    "pitch_min_deg",
    "pitch_max_deg",
    "hull_altitude_min_m",
    "tether_clearance_min_m",
    "below_anchor_steps",
    "below_anchor_first_s",
    "below_anchor_deepest_m",
    "ground_contact_s",
    "grounded_length_max_m",
    "top_gap_max_m",
    "tension_top_trim_N",
    "steps",
    "newton_iterations",
    "step_subdivisions",
    "hull_clearance_min_m",
    "hull_near_ground_first_s",
    "tether_length_min_m",
    "tether_length_max_m",
    "ended_at_s",
    "event",
    "error",
    "reproduce",
)
"""Per-run columns of ``runs.csv`` after the condition's labels and the seed: tensions at the hull
and at the anchor (N; mean, std, min, max over every step), time of the largest top tension (s),
extreme pitch (deg, nose-up +), lowest mass-centre altitude above the anchor (m), lowest height of
any tether node above the anchor (m; negative: below it), the run summary's ground report (with
``sim.below_anchor: contact`` also the time in contact, s, and the largest grounded length, m), the
largest gap between the tether's top node and the confluence point (m), the trimmed top tension,
solver counts, the lowest point of the hull above the ground (m) and when it first came within its radius of
it (s), the deployed tether length's range (m; runs with a ``winch_profile`` only), and for a run that failed:
where it ended (s), the event (``no_trim``, ``ground_strike``,
``solver_failure``, ``below_anchor``), the error and the ``tether-sim`` command that reproduces it (empty
otherwise). No wall-clock time: the file is the same wherever the runs ran."""


def _sweep_worker(task: tuple[Params, str, WinchProfile | None]) -> dict[str, Any]:
    """One run of a sweep (``(params, study, winch profile)``), reduced to its statistics over every step (a
    row with ``error`` if it fails).

    Only every 10 s of the record is kept (``record_every``): the figures come from the run's
    statistics, accumulated over every step.
    """
    params, study, profile = task
    every = max(1, round(10.0 / params.sim.dt))
    duration = params.turbulence.duration
    try:
        with warnings.catch_warnings():
            # with sim.below_anchor: warn the ground report below says it, per run
            warnings.filterwarnings("ignore", message=r".*carrying on \(sim\.below_anchor: warn\)")
            warnings.simplefilter("ignore", HullNearGroundWarning)  # the row's hull_near_ground_first_s says it
            if study == "gust":
                s = run_discrete(params, duration, record_every=every).summary
            elif profile is not None:
                s = run_winch(params, profile, duration, "turbulence", record_every=every).summary
            else:
                s = run_turbulence(params, record_every=every).summary
    except PHYSICS_ERRORS as exc:
        command = {"gust": "discrete"}.get(study, "turbulence" if profile is None else "winch")
        s = failed_run_row(exc, params, command)
        cause = exc.__cause__ if isinstance(exc, RunFailedError) and exc.__cause__ is not None else exc
        s["error"] = f"{type(cause).__name__}: {exc}"
    row = {name: s[name] for name in RUN_COLUMNS if name in s}
    row.setdefault("error", "")
    row.setdefault("reproduce", "")
    return row


def run_sweep(
    conditions: Sequence[SweepCondition],
    jobs: int | None = None,
    *,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Every (condition, seed) run, on ``jobs`` local processes or the Dask cluster at ``scheduler``.

    One row per run, in spec order then seed order: the condition's labels, ``seed``, then
    :data:`RUN_COLUMNS` (``None`` where a failed run has no number).
    """
    keys = [(c, seed) for c in conditions for seed in c.seeds]
    extra = parameter_columns(conditions)
    tasks = [(with_overrides(c.params, {"turbulence.seed": seed}), c.study, c.winch_profile) for c, seed in keys]
    results = run_tasks(_sweep_worker, tasks, jobs=jobs, scheduler=scheduler, desc="sweep", progress=progress)
    rows = []
    for (condition, seed), result in zip(keys, results, strict=True):
        rows.append({**condition.labels(extra), "seed": seed, **{k: result.get(k) for k in RUN_COLUMNS}})
    return rows


# --------------------------------------------------------------------------------------------
# Per condition: spread across seeds and the design load
# --------------------------------------------------------------------------------------------


def _values(rows: Sequence[Mapping[str, Any]], key: str) -> np.ndarray:
    return np.array([r[key] for r in rows], dtype=float)


def summarise_conditions(conditions: Sequence[SweepCondition], rows: Sequence[Mapping[str, Any]],
                         quantile: float = DESIGN_QUANTILE) -> list[dict[str, Any]]:
    """One row per condition: runs done and failed, the mean across seeds of the run statistics,
    the extremes across seeds, and the design load of the top tension (N) from a Gumbel fit of the
    per-seed maxima: by maximum likelihood (``gumbel_*``, ``design_tension_*``: the most probable
    maximum and the ``quantile`` value, with asymptotic standard errors) and, for comparison, by
    the method of moments (``gumbel_moments_*``). Fewer than two finished runs (or maxima without
    spread): no fit, the reason in ``fit_note``. Failed runs are left out of the fit and said so."""
    out = []
    q_label = f"p{round(100 * quantile):d}"
    extra = parameter_columns(conditions)
    for condition in conditions:
        mine = [r for r in rows if r["condition"] == condition.name]
        ok = [r for r in mine if not r["error"]]
        failed = [r for r in mine if r["error"]]
        row: dict[str, Any] = {**condition.labels(extra), "seed_base": condition.seeds[0],
                               "seeds": len(condition.seeds), "runs_ok": len(ok), "runs_failed": len(failed)}
        if ok:
            maxima = _values(ok, "tension_top_max_N")
            row.update(
                tension_top_mean_N=float(np.mean(_values(ok, "tension_top_mean_N"))),
                tension_top_std_N=float(np.mean(_values(ok, "tension_top_std_N"))),
                tension_top_max_N_mean=float(np.mean(maxima)),
                tension_top_max_N_std=float(np.std(maxima, ddof=1)) if len(ok) > 1 else None,
                tension_top_max_N_largest=float(np.max(maxima)),
                tension_ground_max_N_largest=float(np.max(_values(ok, "tension_ground_max_N"))),
                pitch_min_deg=float(np.min(_values(ok, "pitch_min_deg"))),
                pitch_max_deg=float(np.max(_values(ok, "pitch_max_deg"))),
                hull_altitude_min_m=float(np.min(_values(ok, "hull_altitude_min_m"))),
                tether_clearance_min_m=float(np.min(_values(ok, "tether_clearance_min_m"))),
                runs_below_anchor=sum(1 for r in ok if r["below_anchor_steps"]),
            )
        fit: GumbelFit | None = None
        moments: GumbelFit | None = None
        note = ""
        try:
            fit = fit_gumbel_mle(_values(ok, "tension_top_max_N"))
            moments = fit_gumbel_moments(_values(ok, "tension_top_max_N"))
        except ValueError as exc:
            note = f"no Gumbel fit: {exc}"
        if fit is not None and moments is not None:
            var_a = fit.covariance()[0]
            row.update({
                "gumbel_location_N": fit.location,
                "gumbel_scale_N": fit.scale,
                "design_tension_mpm_N": fit.most_probable,
                "design_tension_mpm_se_N": math.sqrt(var_a),
                f"design_tension_{q_label}_N": fit.quantile(quantile),
                f"design_tension_{q_label}_se_N": fit.quantile_standard_error(quantile),
                "gumbel_moments_location_N": moments.location,
                "gumbel_moments_scale_N": moments.scale,
                f"design_tension_{q_label}_moments_N": moments.quantile(quantile),
                "breaking_load_N": condition.params.tether.breaking_load,
                f"design_tension_{q_label}_over_breaking_load": fit.quantile(quantile)
                / condition.params.tether.breaking_load,
            })
            if failed:
                note = (f"{len(failed)} of {len(mine)} runs failed and are not in the fit: the design load is of the "
                        "runs that finished (low if the failures are the violent seeds)")
        row["fit_note"] = note
        row["errors"] = " | ".join(f"seed {r['seed']}: {r['error']}" for r in failed)
        out.append(row)
    return out


def gumbel_fits(conditions: Sequence[SweepCondition], rows: Sequence[Mapping[str, Any]]) \
        -> list[tuple[str, np.ndarray, GumbelFit | None]]:
    """(condition name, per-seed maxima of the top tension (N), maximum-likelihood fit or None) for the plot."""
    out = []
    for condition in conditions:
        maxima = np.array([r["tension_top_max_N"] for r in rows if r["condition"] == condition.name
                           and not r["error"]], dtype=float)
        try:
            fit: GumbelFit | None = fit_gumbel_mle(maxima)
        except ValueError:
            fit = None
        out.append((condition.name, maxima, fit))
    return out


def write_rows(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows as CSV: the union of the keys in first-seen order; ``None`` as an empty cell; floats
    in full (shortest round-trip) precision, so that equal results give equal files."""
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    with open(path, "w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
