"""The note's studies on the coupled model: discrete gusts, turbulence runs, Table 3, Figs. 2-4.

Each run starts at trim (:func:`tether_sim.system.solve_trim`) and records every step. Results are
plain objects (arrays and dicts) that :mod:`tether_sim.cli` writes as CSV, JSON and PNG.
"""

from __future__ import annotations

import math
import shlex
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .linear import spectral_tension
from .note import note_data
from .parallel import run_tasks
from .params import Params, differences, override_text, with_overrides
from .simulation import RUN_ENDING_ERRORS, Simulation
from .statics import StaticsError
from .system import CoupledSolverError, CoupledSystem, TrimError
from .telemetry import Telemetry
from .winch import WinchProfile
from .wind import WindField

Array = NDArray[np.float64]

# Table 3 of the note (its one home: tether_sim/data/note_kari_32m.json, read by tether_sim.note):
# 24 conditions (4.1 m/s is not run at 12.5 m/s), and the published rows
# (sigma target, wind): (simulated sigma, mean reaction N, std of reaction N).
_NOTE = note_data()
TABLE3_SIGMAS = _NOTE.table3_sigmas
TABLE3_WINDS = _NOTE.table3_winds
TABLE3_PUBLISHED = {key: _NOTE.published_tuple(*key) for key in _NOTE.published}


def table3_conditions() -> list[tuple[float, float]]:
    """The note's 24 (sigma_w, U) conditions."""
    return _NOTE.table3_conditions


@dataclass
class RunResult:
    """One coupled run: its recorded levels (``columns``), its summary and the final tether shape.

    ``success`` is False for a run that ended part-way (:class:`RunFailedError`): ``event`` names what ended
    it (``ground_strike``, ``solver_failure``, ``below_anchor``), ``message`` says when and why, and the
    columns and summary hold what was computed up to then.
    """

    columns: dict[str, Array]
    summary: dict[str, Any]
    node_positions_final: Array = field(default_factory=lambda: np.zeros((0, 2)))
    success: bool = True
    message: str = ""
    event: str = ""

    def rows(self) -> Iterable[list[float]]:
        keys = list(self.columns)
        for i in range(len(self.columns["t_s"])):
            yield [float(self.columns[k][i]) for k in keys]


class RunFailedError(RuntimeError):
    """A run that ended part-way (one of :data:`~tether_sim.simulation.RUN_ENDING_ERRORS`, its ``__cause__``):
    :attr:`result` is what it computed up to then (``success`` False, the event and the message)."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(result.message)
        self.result = result

    def __reduce__(self) -> tuple[type, tuple[RunResult]]:  # across processes (the parallel studies)
        return type(self), (self.result,)


def _recorded(simulation: Simulation, run: Callable[[], dict[str, Array]],
              summarise: Callable[[], dict[str, Any]]) -> RunResult:
    """``run()`` (a :meth:`Simulation.run`) and its ``summarise()``d statistics as a :class:`RunResult`; a run
    that ends part-way raises :class:`RunFailedError` with the levels and statistics up to the end."""
    try:
        columns = run()
    except RUN_ENDING_ERRORS as exc:
        summary = summarise()
        summary.update(success=False, event=exc.event, message=str(exc), ended_at_s=simulation.time)
        x, z = simulation.system.node_positions()
        result = RunResult(exc.partial_columns, summary, np.column_stack((x, z)), success=False,  # type: ignore[union-attr]
                           message=str(exc), event=exc.event)
        raise RunFailedError(result) from exc
    summary = summarise()
    summary.update(success=True, event="", message="")
    x, z = simulation.system.node_positions()
    return RunResult(columns, summary, np.column_stack((x, z)))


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
    record_every: int = 1,
) -> RunResult:
    """The one-cosine gust of ``params.gust`` (onset at the hull at ``gust.start``) from trim.

    The gust is a frozen pattern carried downwind: with ``wind.gusts_on_tether`` it passes the
    anchor ``x_hull / U`` (about 27 s at 20 m/s) before the hull. When ``gust.start`` is shorter than
    that, the run starts at trim before t = 0 (a lead-in, at a negative time: a whole number of steps,
    1 s before the front reaches the anchor), so that the whole tether meets the whole gust; the
    records include the lead-in. Otherwise it starts at t = 0. ``record_every``: keep every n-th
    level in the columns (the summary's figures are over every step).
    """
    simulation = Simulation(params, kind="gust")
    system = simulation.system
    wind = system.wind
    assert isinstance(wind, WindField) and wind.gust is not None
    start_time = 0.0
    if wind.gusts_on_tether:
        front_at_anchor = wind.gust.onset_time - wind.gust.reference_x / wind.gust.convection_speed
        if front_at_anchor < 1.0:
            start_time = -math.ceil((1.0 - front_at_anchor) / params.sim.dt) * params.sim.dt
    started = time.perf_counter()

    def summarise() -> dict[str, Any]:
        stats = simulation.statistics
        top = stats["tension_top_N"]
        return {
            **_trim_summary(system),
            "wind_mps": params.wind.speed,
            "gust_speed_mps": params.gust.speed,
            "gust_length_m": params.gust.length,
            "gust_start_s": params.gust.start,
            "gust_passage_s": wind.gust.passage_time,
            "lead_in_start_s": start_time,
            "duration_s": duration,
            "tension_top_max_N": top.max,
            "tension_top_min_N": top.min,
            "time_of_max_s": top.time_of_max,
            "time_of_min_s": top.time_of_min,
            "tension_ground_max_N": stats["tension_ground_N"].max,
            "tension_ground_min_N": stats["tension_ground_N"].min,
            "alpha_max_deg": stats["alpha_deg"].max,
            **_extremes(simulation),
            **_solver_summary(system, started),
        }

    return _recorded(simulation, lambda: simulation.run(duration, start_time, progress, telemetry_sink,
                                                        record_every), summarise)


def _extremes(simulation: Simulation) -> dict[str, Any]:
    """Extremes over every step of a run (its statistics), and the ground report."""
    stats = simulation.statistics
    return {
        "pitch_min_deg": stats["pitch_deg"].min,
        "pitch_max_deg": stats["pitch_deg"].max,
        "hull_altitude_min_m": stats["z_m"].min,
        "top_gap_max_m": stats["top_gap_m"].max,
        **simulation.ground.as_dict(),
    }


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
    record_every: int = 1,
) -> RunResult:
    """Von Karman turbulence of ``params.turbulence`` for ``turbulence.duration`` seconds, from trim.

    ``record_every``: keep every n-th level in the columns (the summary's figures are over every step).
    """
    duration = params.turbulence.duration
    simulation = Simulation(params, kind="turbulence")
    system = simulation.system
    wind = system.wind
    assert isinstance(wind, WindField) and wind.turbulence is not None
    started = time.perf_counter()
    series = wind.turbulence.vertical

    def summarise() -> dict[str, Any]:
        top, ground = simulation.statistics["tension_top_N"], simulation.statistics["tension_ground_N"]
        return {
            **_trim_summary(system),
            "wind_mps": params.wind.speed,
            "gust_sigma_target_mps": params.turbulence.sigma,
            "gust_sigma_simulated_mps": float(series.simulated_intensity),
            "gust_sigma_band_target_mps": float(math.sqrt(series.target_variance)),
            "band_hz": list(series.band_edges_hz),
            "seed": params.turbulence.seed,
            "duration_s": duration,
            "tension_top_mean_N": top.mean,
            "tension_top_std_N": top.std,
            "tension_top_max_N": top.max,
            "tension_top_min_N": top.min,
            "time_of_tension_top_max_s": top.time_of_max,
            "tension_ground_mean_N": ground.mean,
            "tension_ground_std_N": ground.std,
            "tension_ground_max_N": ground.max,
            "tension_ground_min_N": ground.min,
            **_extremes(simulation),
            **_solver_summary(system, started),
        }

    return _recorded(simulation, lambda: simulation.run(duration, 0.0, progress, telemetry_sink, record_every),
                     summarise)


def run_winch(
    params: Params,
    profile: WinchProfile,
    duration: float,
    kind: str = "steady",
    progress: Callable[[float], None] | None = None,
    telemetry_sink: Callable[[Telemetry], None] | None = None,
    record_every: int = 1,
) -> RunResult:
    """A scripted winch run from trim: the reel-speed ``profile`` (m/s against s) drives the winch (limits,
    drive and brake of ``params.winch``) in the wind of ``kind`` ('steady' or 'turbulence'), for ``duration`` s.

    The summary adds to the usual extremes the deployed length at the start, end and its range, the reel
    speed's range, the length paid out (negative: hauled in) and the winch's state at the end.
    """
    simulation = Simulation(params, kind=kind)
    system = simulation.system
    started = time.perf_counter()

    def summarise() -> dict[str, Any]:
        stats = simulation.statistics
        top, ground = stats["tension_top_N"], stats["tension_ground_N"]
        winch = simulation.winch.state
        return {
            **_trim_summary(system),
            "wind_mps": params.wind.speed,
            "wind_kind": kind,
            "duration_s": duration,
            "tether_length_start_m": params.tether.length,
            "tether_length_end_m": winch.length_m,
            "tether_length_min_m": stats["tether_length_m"].min,
            "tether_length_max_m": stats["tether_length_m"].max,
            "paid_out_m": winch.length_m - params.tether.length,
            "reel_speed_min_mps": stats["reel_speed_mps"].min,
            "reel_speed_max_mps": stats["reel_speed_mps"].max,
            "winch_brake_at_end": winch.brake,
            "winch_limit_at_end": winch.limit or "none",
            "tension_top_max_N": top.max,
            "time_of_tension_top_max_s": top.time_of_max,
            "tension_top_min_N": top.min,
            "tension_ground_max_N": ground.max,
            "tension_ground_min_N": ground.min,
            **_extremes(simulation),
            **_solver_summary(system, started),
        }

    return _recorded(simulation, lambda: simulation.run(duration, 0.0, progress, telemetry_sink, record_every,
                                                        winch_profile=profile), summarise)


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


def reproduce_command(params: Params, command: str = "turbulence") -> str:
    """The ``tether-sim`` command that runs ``params`` again exactly (``--out`` for the reader to choose): every
    parameter that differs from the shipped defaults as a ``--set``, so no config file is needed."""
    sets = " ".join(f"--set {shlex.quote(override_text(k, v))}" for k, v in sorted(differences(params).items()))
    return f"tether-sim {command} --out OUT {sets}".rstrip()


def failed_run_row(exc: Exception, params: Params, command: str = "turbulence") -> dict[str, Any]:
    """What a study keeps of a run that could not be done or ended part-way: its statistics up to the end (if
    it started), the event and the message, and the ``tether-sim command`` that reproduces it."""
    row: dict[str, Any] = dict(exc.result.summary) if isinstance(exc, RunFailedError) else {}
    row.update(error=str(exc), event=getattr(exc, "event", "") or row.get("event", ""),
               reproduce=reproduce_command(params, command))
    return row


TABLE3_ROW_KEYS = (
    "gust_sigma_target_mps", "wind_mps", "gust_sigma_simulated_mps", "tension_top_mean_N",
    "tension_top_std_N", "tension_top_max_N", "tension_top_min_N", "tension_ground_mean_N",
    "tension_ground_std_N", "tension_top_trim_N", "pitch_trim_deg", "altitude_trim_m", "wall_time_s",
    "top_gap_max_m", "below_anchor_steps", "below_anchor_first_s", "below_anchor_deepest_m",
    "ground_contact_s", "grounded_length_max_m", "hull_altitude_min_m", "hull_clearance_min_m",
    "hull_near_ground_first_s", "newton_iterations", "step_subdivisions", "event", "error", "reproduce",
)
"""What a Table 3 row keeps of its run's summary (a failed run: what it reached, the event, the error and the
command that reproduces it)."""


def _table3_worker(args: tuple[Params, float, float, float, int]) -> dict[str, Any]:
    params, sigma, wind, duration, seed = args
    run_params = turbulence_params(params, wind, sigma, duration, seed)
    try:
        summary = run_turbulence(run_params).summary
        summary.update(error="", reproduce="")
    except (TrimError, RunFailedError) as exc:
        summary = failed_run_row(exc, run_params)
    summary.update(gust_sigma_target_mps=sigma, wind_mps=wind)
    return {key: summary[key] for key in TABLE3_ROW_KEYS if key in summary}


def run_table3(
    params: Params,
    duration: float,
    jobs: int | None = None,
    conditions: Sequence[tuple[float, float]] | None = None,
    *,
    scheduler: str | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    r"""All of the note's turbulence conditions (sigma_w, U), one process per core (``jobs``), or on
    the Dask cluster at ``scheduler`` (:func:`tether_sim.parallel.run_tasks`).

    Every run uses ``turbulence.seed``; rows come back in the order of the conditions. A run that
    cannot be done (no trim) or ends part-way (a ground strike, a solver failure) gives a row with its
    ``event``, ``error`` and the command that ``reproduce``\ s it, and the figures it reached.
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
