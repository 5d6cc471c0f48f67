"""The note's studies on the coupled model: discrete gusts, turbulence runs, Table 3, Figs. 2-4.

Each run starts at trim (:func:`tether_sim.system.solve_trim`) and records every step. Results are
plain objects (arrays and dicts) that :mod:`tether_sim.cli` writes as CSV, JSON and PNG.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .cable import node_positions
from .linear import spectral_tension
from .parallel import run_tasks
from .params import Params, with_overrides
from .statics import StaticsError
from .system import CoupledSolverError, CoupledSystem, TrimError
from .telemetry import Telemetry
from .wind import WindField

Array = NDArray[np.float64]

TIMESERIES_COLUMNS = (
    "t_s",
    "x_m",
    "z_m",
    "pitch_deg",
    "u_mps",
    "w_mps",
    "q_degps",
    "alpha_deg",
    "tension_top_N",
    "tension_ground_N",
    "gust_w_mps",
    "vx_mps",
    "vz_mps",
    "confluence_x_m",
    "confluence_z_m",
    "tether_angle_top_deg",
    "tether_angle_ground_deg",
    "top_gap_m",
)
"""Columns of ``timeseries.csv``: time; mass-centre position (ground frame); pitch (nose-up +);
body velocities u (forward), w (down); pitch rate; angle of attack; tensions at the hull and at the
anchor; the vertical gust at the hull's reference position; mass-centre velocity (ground frame);
confluence point; tether tangent angles above the horizontal at both ends; and the distance
between the tether's integrated top node and the hull's confluence point."""

# Table 3 of the note: 24 conditions (4.1 m/s is not run at 12.5 m/s).
TABLE3_SIGMAS = (0.9, 1.7, 2.5, 3.3, 4.1)
TABLE3_WINDS = (12.5, 17.5, 22.5, 27.5, 32.5)
TABLE3_PUBLISHED = {
    # (sigma target, wind): (simulated sigma, mean reaction N, std of reaction N)
    (0.9, 12.5): (0.845, 4591.7, 436.0),
    (0.9, 17.5): (0.899, 5065.6, 477.9),
    (0.9, 22.5): (0.818, 5733.3, 407.8),
    (0.9, 27.5): (0.860, 6760.5, 341.2),
    (0.9, 32.5): (0.901, 7989.3, 363.2),
    (2.5, 12.5): (2.557, 4520.6, 1163.2),
    (2.5, 17.5): (2.356, 4993.7, 1147.6),
    (2.5, 22.5): (2.385, 5409.3, 1143.9),
    (2.5, 27.5): (2.302, 6433.0, 1066.6),
    (2.5, 32.5): (2.327, 7783.8, 966.5),
}


def table3_conditions() -> list[tuple[float, float]]:
    """The note's 24 (sigma_w, U) conditions."""
    return [(s, u) for s in TABLE3_SIGMAS for u in TABLE3_WINDS if not (s == 4.1 and u == 12.5)]


class GroundClearanceError(RuntimeError):
    """The moving tether passed below the anchor: the note's model has no ground."""


@dataclass
class RunResult:
    """Every step of one coupled run, and its summary."""

    columns: dict[str, Array]
    summary: dict[str, Any]
    node_positions_final: Array = field(default_factory=lambda: np.zeros((0, 2)))

    def rows(self) -> Iterable[list[float]]:
        keys = list(self.columns)
        for i in range(len(self.columns["t_s"])):
            yield [float(self.columns[k][i]) for k in keys]


def _record(system: CoupledSystem, wind: WindField, duration: float,
            progress: Callable[[float], None] | None = None,
            telemetry_sink: Callable[[Telemetry], None] | None = None,
            start_time: float = 0.0) -> tuple[dict[str, Array], dict[str, Any]]:
    """Step ``system`` from trim at ``start_time`` (s, a multiple of the step, <= 0) to ``duration``,
    recording every step; also returns the ground report (how often, when first and how deep the
    tether went below the anchor, with ``sim.below_anchor: warn``)."""
    dt = system.sim.dt
    system.reset(start_time)
    n_steps = max(1, math.ceil((duration - start_time) / dt - 1e-9))
    out = {name: np.empty(n_steps + 1) for name in TIMESERIES_COLUMNS}

    def store(i: int) -> None:
        tel = system.telemetry()
        if telemetry_sink is not None:
            telemetry_sink(tel)
        u, w = tel.body_velocity_mps
        Y = system.Y
        values = (
            tel.time_s,
            tel.hull_position_m[0],
            tel.hull_position_m[1],
            math.degrees(tel.pitch_rad),
            u,
            w,
            math.degrees(tel.pitch_rate_radps),
            tel.alpha_deg,
            tel.tension_top_N,
            tel.tension_ground_N,
            float(wind.vertical_gust_at_reference(tel.time_s)),
            tel.hull_velocity_mps[0],
            tel.hull_velocity_mps[1],
            tel.confluence_point_m[0],
            tel.confluence_point_m[1],
            math.degrees(Y[-1, 2]),
            math.degrees(Y[0, 2]),
            float(np.hypot(tel.confluence_point_m[0] - tel.node_positions_m[-1, 0],
                           tel.confluence_point_m[1] - tel.node_positions_m[-1, 1])),
        )
        for name, value in zip(TIMESERIES_COLUMNS, values, strict=True):
            out[name][i] = value
        lowest = float(np.min(tel.node_positions_m[1:, 1]))
        if lowest < 0.0:
            message = (
                f"at t = {tel.time_s:.2f} s the tether runs {-lowest:.2f} m below the anchor "
                "(blown down; the model has no ground)"
            )
            if system.sim.below_anchor == "fail":
                raise GroundClearanceError(message)
            if not ground["events"]:
                warnings.warn(message + "; carrying on (sim.below_anchor: warn)", stacklevel=2)
            ground["events"] += 1
            ground["first_s"] = min(ground["first_s"], tel.time_s)
            ground["deepest_m"] = max(ground["deepest_m"], -lowest)

    ground = {"events": 0, "first_s": math.inf, "deepest_m": 0.0}
    store(0)
    for k in range(1, n_steps + 1):
        system.step(min(start_time + k * dt, duration) - system.time)
        store(k)
        if progress is not None and (k % 200 == 0 or k == n_steps):
            progress(k / n_steps)
    return out, {
        "below_anchor_steps": ground["events"],
        "below_anchor_first_s": ground["first_s"] if ground["events"] else None,
        "below_anchor_deepest_m": ground["deepest_m"],
    }


def _trim_summary(system: CoupledSystem) -> dict[str, float]:
    trim = system.trim
    return {
        "tension_top_trim_N": trim.tension_top,
        "tension_ground_trim_N": trim.tension_ground,
        "pitch_trim_deg": math.degrees(trim.pitch),
        "alpha_trim_deg": math.degrees(trim.alpha),
        "altitude_trim_m": float(trim.hull_state[1]),
        "downwind_offset_trim_m": float(trim.hull_state[0]),
    }


def trim_summary(params: Params) -> dict[str, float]:
    """``tether-sim trim``: the trimmed state in the mean wind of ``params``."""
    system = CoupledSystem.at_trim(params)
    trim = system.trim
    return {
        "wind_mps": params.wind.speed,
        "pitch_deg": math.degrees(trim.pitch),
        "alpha_deg": math.degrees(trim.alpha),
        "tension_top_N": trim.tension_top,
        "tension_ground_N": trim.tension_ground,
        "tether_angle_top_deg": math.degrees(trim.tether.angle_top),
        "tether_angle_ground_deg": math.degrees(trim.tether.angle_ground),
        "altitude_m": float(trim.hull_state[1]),
        "downwind_offset_m": float(trim.hull_state[0]),
        "confluence_point_m": [float(trim.tether.x[-1]), float(trim.tether.z[-1])],
        "density_at_hull_kgpm3": trim.density_at_hull,
    }


def run_discrete(
    params: Params,
    duration: float,
    progress: Callable[[float], None] | None = None,
    telemetry_sink: Callable[[Telemetry], None] | None = None,
) -> RunResult:
    """The one-cosine gust of ``params.gust`` (onset at the hull at ``gust.start``) from trim.

    The gust is a frozen pattern carried downwind: with ``wind.gusts_on_tether`` it passes the
    anchor ``x_hull / U`` (about 27 s at 20 m/s) before the hull. When ``gust.start`` is shorter than
    that, the run starts at trim before t = 0 (a lead-in, at a negative time: a whole number of steps,
    1 s before the front reaches the anchor), so that the whole tether meets the whole gust; the
    records include the lead-in. Otherwise it starts at t = 0.
    """
    system = CoupledSystem.at_trim(params, kind="discrete")
    wind = system.wind
    assert isinstance(wind, WindField) and wind.gust is not None
    start_time = 0.0
    if wind.gusts_on_tether:
        front_at_anchor = wind.gust.onset_time - wind.gust.reference_x / wind.gust.convection_speed
        if front_at_anchor < 1.0:
            start_time = -math.ceil((1.0 - front_at_anchor) / params.sim.dt) * params.sim.dt
    started = time.perf_counter()
    columns, ground_report = _record(system, wind, duration, progress, telemetry_sink, start_time)
    tension = columns["tension_top_N"]
    i_max, i_min = int(np.argmax(tension)), int(np.argmin(tension))
    summary = {
        **_trim_summary(system),
        "wind_mps": params.wind.speed,
        "gust_speed_mps": params.gust.speed,
        "gust_length_m": params.gust.length,
        "gust_start_s": params.gust.start,
        "gust_passage_s": wind.gust.passage_time,
        "lead_in_start_s": start_time,
        "duration_s": duration,
        "tension_top_max_N": float(tension[i_max]),
        "tension_top_min_N": float(tension[i_min]),
        "time_of_max_s": float(columns["t_s"][i_max]),
        "time_of_min_s": float(columns["t_s"][i_min]),
        "tension_ground_max_N": float(np.max(columns["tension_ground_N"])),
        "tension_ground_min_N": float(np.min(columns["tension_ground_N"])),
        "alpha_max_deg": float(np.max(columns["alpha_deg"])),
        "top_gap_max_m": float(np.max(columns["top_gap_m"])),
        **ground_report,
        **_solver_summary(system, started),
    }
    x, z = node_positions(system.Y, system.props)
    return RunResult(columns, summary, np.column_stack((x, z)))


def _solver_summary(system: CoupledSystem, started: float) -> dict[str, float]:
    return {
        "dt_s": system.sim.dt,
        "nodes": system.props.nodes,
        "steps": system.stats.steps,
        "newton_iterations": system.stats.newton_iterations,
        "step_subdivisions": system.stats.subdivisions,
        "wall_time_s": time.perf_counter() - started,
    }


def turbulence_params(params: Params, wind: float, sigma: float, duration: float, seed: int) -> Params:
    """``params`` for one turbulence run: the record spans the run (harmonics of the run length)."""
    return with_overrides(
        params,
        {"wind.speed": wind, "turbulence.sigma": sigma, "turbulence.duration": duration, "turbulence.seed": seed},
    )


def run_turbulence(
    params: Params,
    progress: Callable[[float], None] | None = None,
    telemetry_sink: Callable[[Telemetry], None] | None = None,
) -> RunResult:
    """Von Karman turbulence of ``params.turbulence`` for ``turbulence.duration`` seconds, from trim."""
    duration = params.turbulence.duration
    system = CoupledSystem.at_trim(params, kind="turbulence")
    wind = system.wind
    assert isinstance(wind, WindField) and wind.turbulence is not None
    started = time.perf_counter()
    columns, ground_report = _record(system, wind, duration, progress, telemetry_sink)
    top, ground = columns["tension_top_N"], columns["tension_ground_N"]
    series = wind.turbulence.vertical
    summary = {
        **_trim_summary(system),
        "wind_mps": params.wind.speed,
        "gust_sigma_target_mps": params.turbulence.sigma,
        "gust_sigma_simulated_mps": float(series.simulated_intensity),
        "gust_sigma_band_target_mps": float(math.sqrt(series.target_variance)),
        "band_hz": list(series.band_edges_hz),
        "seed": params.turbulence.seed,
        "duration_s": duration,
        "tension_top_mean_N": float(np.mean(top)),
        "tension_top_std_N": float(np.std(top)),
        "tension_top_max_N": float(np.max(top)),
        "tension_top_min_N": float(np.min(top)),
        "tension_ground_mean_N": float(np.mean(ground)),
        "tension_ground_std_N": float(np.std(ground)),
        "tension_ground_max_N": float(np.max(ground)),
        "tension_ground_min_N": float(np.min(ground)),
        "top_gap_max_m": float(np.max(columns["top_gap_m"])),
        **ground_report,
        **_solver_summary(system, started),
    }
    x, z = node_positions(system.Y, system.props)
    return RunResult(columns, summary, np.column_stack((x, z)))


ENSEMBLE_KEYS = (
    "gust_sigma_simulated_mps",
    "tension_top_mean_N",
    "tension_top_std_N",
    "tension_top_max_N",
    "tension_top_min_N",
    "tension_ground_mean_N",
    "tension_ground_std_N",
)


def ensemble_summary(summaries: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean and spread (sample std, min, max) across seeds of each statistic."""
    out: dict[str, Any] = {"seeds": [s["seed"] for s in summaries]}
    for key in ENSEMBLE_KEYS:
        values = np.array([s[key] for s in summaries], dtype=float)
        out[key] = {
            "mean": float(values.mean()),
            "std_across_seeds": float(values.std(ddof=1)) if len(values) > 1 else 0.0,
            "min": float(values.min()),
            "max": float(values.max()),
        }
    return out


# --------------------------------------------------------------------------------------------
# Table 3, in parallel
# --------------------------------------------------------------------------------------------


def _table3_worker(args: tuple[Params, float, float, float, int]) -> dict[str, Any]:
    params, sigma, wind, duration, seed = args
    run_params = turbulence_params(params, wind, sigma, duration, seed)
    try:
        result = run_turbulence(run_params)
    except (TrimError, CoupledSolverError, GroundClearanceError) as exc:
        return {"gust_sigma_target_mps": sigma, "wind_mps": wind, "error": str(exc)}
    keep = ("gust_sigma_target_mps", "wind_mps", "gust_sigma_simulated_mps", "tension_top_mean_N",
            "tension_top_std_N", "tension_top_max_N", "tension_top_min_N", "tension_ground_mean_N",
            "tension_ground_std_N", "tension_top_trim_N", "pitch_trim_deg", "altitude_trim_m", "wall_time_s",
            "top_gap_max_m", "below_anchor_steps", "below_anchor_first_s", "below_anchor_deepest_m")
    return {key: result.summary[key] for key in keep}


def run_table3(
    params: Params,
    duration: float,
    jobs: int | None = None,
    conditions: Sequence[tuple[float, float]] | None = None,
    *,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """All of the note's turbulence conditions (sigma_w, U), one process per core (``jobs``), or on
    the Dask cluster at ``scheduler`` (:func:`tether_sim.parallel.run_tasks`).

    Every run uses ``turbulence.seed``; rows come back in the order of the conditions. A run that
    cannot be done (no trim, blown down, solver failure) gives a row with an ``error``.
    """
    conditions = list(conditions or table3_conditions())
    tasks = [(params, s, u, duration, params.turbulence.seed) for s, u in conditions]
    return run_tasks(_table3_worker, tasks, jobs=jobs, scheduler=scheduler, desc="table3", progress=progress)


def run_turbulence_seeds(
    params: Params,
    seeds: Sequence[int],
    jobs: int | None = None,
    *,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[RunResult]:
    """:func:`run_turbulence` of ``params`` once per seed, in parallel; results in seed order.

    A failed run (no trim, solver failure, blown down) raises, as a single run does.
    """
    tasks = [with_overrides(params, {"turbulence.seed": seed}) for seed in seeds]
    return run_tasks(_turbulence_worker, tasks, jobs=jobs, scheduler=scheduler, desc="turbulence seeds",
                     progress=progress)


def _turbulence_worker(params: Params) -> RunResult:
    return run_turbulence(params)


# --------------------------------------------------------------------------------------------
# Figures 3 and 4: sweeps of the discrete gust
# --------------------------------------------------------------------------------------------


def spectral_table3(params: Params) -> list[dict[str, Any]]:
    """The 24 Table 3 conditions by the linearised response (:func:`tether_sim.linear.spectral_tension`).

    The linear response is proportional to sigma: one linearisation per wind at unit intensity,
    scaled for each condition. A wind without an estimate (dynamically unstable trim, no trim,
    solver failure) gives its rows ``None`` numbers and the reason in ``error``. Rows sorted by
    (sigma, wind), with the published values where the note gives them (else ``None``).
    """
    rows = []
    conditions = table3_conditions()
    for wind in sorted({w for _, w in conditions}):
        try:
            unit = spectral_tension(with_overrides(params, {"wind.speed": wind, "turbulence.sigma": 1.0}))
            error = ""
        except (TrimError, StaticsError, CoupledSolverError, ValueError) as exc:
            unit, error = None, str(exc)
        for sigma in sorted(s for s, w in conditions if w == wind):
            published = TABLE3_PUBLISHED.get((sigma, wind), (None, None, None))
            row: dict[str, Any] = {"gust_sigma_target_mps": sigma, "wind_mps": wind}
            if unit is None:
                row.update(gust_sigma_simulated_mps=None, tension_top_trim_N=None,
                           tension_top_std_N=None, tension_ground_std_N=None)
            else:
                row.update(gust_sigma_simulated_mps=sigma * unit.gust_sigma_mps, tension_top_trim_N=unit.tension_top_N,
                           tension_top_std_N=sigma * unit.tension_top_std_N,
                           tension_ground_std_N=sigma * unit.tension_ground_std_N)
            row.update(published_gust_sigma_simulated_mps=published[0], published_tension_top_mean_N=published[1],
                       published_tension_top_std_N=published[2], error=error)
            rows.append(row)
    rows.sort(key=lambda r: (r["gust_sigma_target_mps"], r["wind_mps"]))
    return rows


def _discrete_worker(args: tuple[Params, float]) -> RunResult:
    return run_discrete(*args)


def run_discrete_sweep(
    params: Params,
    key: str,
    values: Sequence[float],
    duration: float,
    jobs: int | None = 1,
    *,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[RunResult]:
    """The reference gust with one parameter swept (Fig. 3: ``gust.length``; Fig. 4:
    ``tether.elastic_modulus``), one process per core (``jobs``) or on the Dask cluster at
    ``scheduler``; results in the order of ``values``."""
    tasks = [(with_overrides(params, {key: v}), duration) for v in values]
    return run_tasks(_discrete_worker, tasks, jobs=jobs, scheduler=scheduler, desc=f"sweep of {key}",
                     progress=progress)
