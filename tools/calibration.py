#!/usr/bin/env python3
"""Calibration of the hull geometry against the note's mean tether reactions (Table 3).

Research code, not part of the product: it found the shipped default geometry and the note-trim
preset (config/) and shows why no geometry meets the published spreads. Its results are recorded
in docs/hull_derivation.md section 10 and tools/results_calibration.md. The published numbers come
from the package's one home for them, :func:`tether_sim.note.note_data` (docs/model.md §7).

The study of docs/hull_derivation.md section 10. Every tension, height and density it reports is a
real trim, :func:`tether_sim.system.solve_trim`: the hull trim (:func:`tether_sim.hull.trim`), the
box scheme's static tether (:func:`tether_sim.statics.static_from_top`) and the ISA density at the
hull's altitude, iterated to a fixed point. This module adds no physics of its own; it only varies
the parameters (``wind.speed``, ``hull.*`` through :func:`~tether_sim.params.with_overrides`) and
compares the results with the published means.

Two cheap devices, both the same physics:

* the plausible-box grid search screens its 8,160 geometries with the hull-only trim at a fixed
  density per wind (the hull model itself; the heights are those the plausible geometries fly at
  in the real trim), then re-checks the best with the real trim;
* the "held pitch" of :func:`implied_pitch_windows` is a trim of a hull whose pitching moment
  carries an extra stiff couple centred on the wanted pitch (``aero.cm0_*`` overrides). A couple
  changes no force, so the tension is that of the hull held at that pitch, and the tether and the
  density are ``solve_trim``'s.

Command line: ``python tools/calibration.py [--search] [--windows] [--sweep] [--spread] [--fit-given [--gaps
TABLE3]] [preset.yaml ...]``
(with the package installed: ``make test`` or ``pip install -e .``).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from dataclasses import replace as dataclasses_replace
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from tether_sim.atmosphere import air_density
from tether_sim.hull import HullModel, mass_centre, pitch_balance, trim, zero_wind_pitch
from tether_sim.note import note_data
from tether_sim.params import Params, default_config_path, load_params, with_overrides
from tether_sim.statics import StaticsError
from tether_sim.system import CoupledSolverError, TrimError, TrimState, solve_trim

__all__ = [
    "FIT_KEYS",
    "GIVEN_ROWS",
    "NOTE_MODEL_BELOW_ANCHOR",
    "NOTE_WINDS",
    "PLAUSIBLE_BOX",
    "PRESET_FIT_BELOW_ANCHOR",
    "SCREENING_HEIGHTS",
    "SWEEP_BELOW",
    "SWEEP_FORWARD",
    "CalibrationRow",
    "GeometryStudy",
    "GivenRowFit",
    "GivenRowResidual",
    "PitchWindow",
    "SpreadCandidate",
    "SpreadRow",
    "blow_down_floor",
    "calibration_row",
    "calibration_study",
    "confirm_search",
    "confluence_sweep",
    "fit_given_rows",
    "format_given_rows",
    "format_spread",
    "format_study",
    "format_sweep",
    "geometry_for_calm_pitch",
    "given_row_fit",
    "given_row_residuals",
    "held_pitch_trim",
    "implied_pitch_windows",
    "load_table3_rows",
    "main",
    "plausible_geometry_search",
    "rounded_geometry",
    "spread_candidate",
    "spread_search",
    "study_geometry",
    "turbulent_gaps",
]

# ---------------------------------------------------------------------------------------------
# The published numbers
# ---------------------------------------------------------------------------------------------

_NOTE = note_data()
#: The mean winds of the published Table 3 rows; the published mean at each is
#: ``note_data().mean_reaction(u)`` (the average of the 0.9 and 2.5 m/s rows).
NOTE_WINDS: tuple[float, ...] = _NOTE.published_winds


# ---------------------------------------------------------------------------------------------
# One geometry against the published means
# ---------------------------------------------------------------------------------------------


#: The ground policy (``sim.below_anchor``) of the studies against the note's model: it has no ground,
#: so a tether below the anchor is no state of it ("blown down"). The search, the sweep, the pitch
#: windows, the blow-down floor and :func:`calibration_study` by default.
NOTE_MODEL_BELOW_ANCHOR = "fail"
#: The ground policy of the preset's fit on the given rows (:func:`given_row_fit`,
#: :func:`fit_given_rows`): the target is each row's 60-minute mean, which ``tether-sim table3`` runs
#: with the default policy, ``contact``; a trim with the lower tether lying on the ground from the
#: anchor to its touchdown point is then the run's start, a legitimate state (docs/model.md §1.4).
PRESET_FIT_BELOW_ANCHOR = "contact"


def _at_wind(params: Params, wind_speed: float, below_anchor: str = NOTE_MODEL_BELOW_ANCHOR) -> Params:
    """``params`` with the mean wind ``wind.speed = wind_speed`` (the configured profile is kept) and the
    ground policy ``sim.below_anchor = below_anchor`` (default: the note's model, no ground)."""
    return with_overrides(params, {"wind.speed": float(wind_speed), "sim.below_anchor": below_anchor})


def _failure_label(error: Exception) -> str:
    return "blown down" if "blown down" in str(error) else "no trim"


@dataclass(frozen=True)
class CalibrationRow:
    """One mean wind of the calibration study: the real trim (angles in deg, forces in N, heights in m).

    A wind with no trimmed state (no stable pitch, or the tether blown below the anchor) has NaN
    numbers and ``failure`` set to ``'no trim'`` or ``'blown down'``.
    """

    wind_speed: float
    height: float  #: mass-centre height above the anchor
    density: float  #: kg/m^3 at the hull
    theta_deg: float
    tension: float  #: top tension T_top
    phi_top_deg: float
    anchor_angle_deg: float  #: tether angle above the horizontal at the anchor
    published: float
    residual: float  #: tension / published - 1
    alpha_held: bool = False  #: the trim lies outside the trusted alpha range (coefficients held)
    failure: str = ""  #: '' for a trimmed state, else 'no trim' or 'blown down'
    grounded_length: float = 0.0  #: m of tether lying on the ground (``contact`` policy only)

    @property
    def residual_percent(self) -> float:
        return 100.0 * self.residual

    @classmethod
    def failed(cls, wind_speed: float, failure: str) -> CalibrationRow:
        nan = math.nan
        return cls(wind_speed, nan, nan, nan, nan, nan, nan, _NOTE.mean_reaction(wind_speed), nan, False, failure,
                   nan)


def calibration_row(
    params: Params, wind_speed: float, below_anchor: str = NOTE_MODEL_BELOW_ANCHOR
) -> CalibrationRow:
    """The real trim (:func:`~tether_sim.system.solve_trim`) of ``params`` in the mean wind ``wind_speed``
    under the ground policy ``below_anchor``."""
    pub = _NOTE.mean_reaction(wind_speed)
    try:
        st = solve_trim(_at_wind(params, wind_speed, below_anchor))
    except (TrimError, StaticsError) as error:
        return CalibrationRow.failed(wind_speed, _failure_label(error))
    alpha = math.degrees(st.alpha)
    return CalibrationRow(
        wind_speed,
        float(st.hull_state[1]),
        st.density_at_hull,
        math.degrees(st.pitch),
        st.tension_top,
        math.degrees(st.tether.angle_top),
        math.degrees(st.tether.angle_ground),
        pub,
        st.tension_top / pub - 1.0,
        alpha < params.aero.alpha_min or alpha > params.aero.alpha_max,
        grounded_length=st.tether.grounded_length,
    )


def calibration_study(
    params: Params, winds: Sequence[float] = NOTE_WINDS, below_anchor: str = NOTE_MODEL_BELOW_ANCHOR
) -> list[CalibrationRow]:
    """Trimmed top tension against the note's mean reactions, one row per mean wind (1-2 s each)."""
    return [calibration_row(params, u, below_anchor) for u in winds]


@dataclass(frozen=True)
class GeometryStudy:
    """A hull geometry (the ``hull.*`` keys that differ from the base) and its calibration rows."""

    label: str
    overrides: Mapping[str, float]
    zero_wind_pitch_deg: float
    rows: list[CalibrationRow] = field(default_factory=list)

    @property
    def max_abs_residual(self) -> float:
        """The largest ``|residual|``; infinite if some wind has no trimmed state."""
        return max((abs(r.residual) if not r.failure else math.inf) for r in self.rows)


def _geometry_params(params: Params, overrides: Mapping[str, float]) -> Params:
    """``params`` with ``hull.*`` overrides; the mass centre follows a moved CG or CB."""
    p = with_overrides(params, {f"hull.{k}": v for k, v in overrides.items()}) if overrides else params
    moves_mass = any(k.startswith(("cg_", "cb_")) or k in ("weight", "mass") for k in overrides)
    if moves_mass and "cm_aft" not in overrides and "cm_below" not in overrides:
        cm_aft, cm_below = mass_centre(p.hull)
        p = with_overrides(p, {"hull.cm_aft": cm_aft, "hull.cm_below": cm_below})
    return p


def study_geometry(
    params: Params,
    label: str,
    overrides: Mapping[str, float] | None = None,
    winds: Sequence[float] = NOTE_WINDS,
    below_anchor: str = NOTE_MODEL_BELOW_ANCHOR,
) -> GeometryStudy:
    """Calibration rows of ``params`` with ``hull.*`` overrides; the mass centre follows CG and CB.
    ``below_anchor``: the ground policy of the trims (default the note's model; a preset's own
    trim, the start of its Table 3 runs, with :data:`PRESET_FIT_BELOW_ANCHOR`).

    Overrides name the keys without the section (``{'ct_below': 7.0}``). If they move the CG or CB
    and do not give ``cm_aft``/``cm_below``, the mass centre is recomputed with
    :func:`~tether_sim.hull.mass_centre`.
    """
    overrides = dict(overrides or {})
    p = _geometry_params(params, overrides)
    pitch = math.degrees(zero_wind_pitch(HullModel.from_params(p)))
    return GeometryStudy(label, overrides, pitch, calibration_study(p, winds, below_anchor))


# ---------------------------------------------------------------------------------------------
# The plausible box
# ---------------------------------------------------------------------------------------------

#: The plausible box of docs/hull_derivation.md section 10 (m from the nose; L = 32.8 m, R = 5.45 m).
PLAUSIBLE_BOX: dict[str, tuple[float, ...]] = {
    "cb_aft": (13.78, 14.10, 14.43, 14.76),  # 0.42, 0.43, 0.44, 0.45 L: volume centroid
    "cg_offset_aft": (-1.5, -0.75, 0.0, 0.75, 1.5),  # CG axially within +-1.5 m of the CB
    "cg_below": (0.5, 1.0, 1.5, 2.0),  # slightly below the CB (on the axis)
    "ct_offset_forward": tuple(0.25 * k for k in range(17)),  # CT 0-4 m forward of the CB
    "ct_below": (6.0, 7.0, 8.0, 9.0, 10.0, 11.0),  # 0.55-5.55 m below the envelope bottom
}

#: Screening heights (m above the anchor) per wind: where the best plausible geometries fly in the
#: real trim (the default: 876 / 824 / 796 / 780 / 771 m; test_calibration checks the screen against it).
SCREENING_HEIGHTS: dict[float, float] = {12.5: 880.0, 17.5: 830.0, 22.5: 805.0, 27.5: 790.0, 32.5: 780.0}


def plausible_geometry_search(
    params: Params,
    *,
    box: Mapping[str, Sequence[float]] = PLAUSIBLE_BOX,
    max_zero_wind_pitch_deg: float = 3.0,
    heights: Mapping[float, float] | None = None,
    keep: int = 10,
) -> list[tuple[float, dict[str, float], float]]:
    """Screen the plausible box for the smallest max |residual| against the note's means (about 2 s).

    Screening only: the hull-only trim (:func:`~tether_sim.hull.trim`) with the density fixed per
    wind at ``heights`` (m above the anchor; default :data:`SCREENING_HEIGHTS`), no tether. Re-check
    the winners with :func:`confirm_search` (the real trim). Geometries whose calm-air pitch exceeds
    ``max_zero_wind_pitch_deg`` (or that have no stable calm-air trim) are rejected. Returns the
    best ``keep`` as ``(screened max |residual|, hull overrides, zero-wind pitch in deg)``; a
    geometry with no trim in some wind scores ``inf``.
    """
    heights = dict(heights or SCREENING_HEIGHTS)
    rho = {u: float(air_density(params.atmosphere, np.array(h))) for u, h in heights.items()}
    found = []
    for cb in box["cb_aft"]:
        for dg in box["cg_offset_aft"]:
            for bg in box["cg_below"]:
                for dt in box["ct_offset_forward"]:
                    for bt in box["ct_below"]:
                        geo = {"cb_aft": cb, "cb_below": 0.0, "cg_aft": cb + dg, "cg_below": bg, "ct_aft": cb - dt,
                               "ct_below": bt}
                        hp = dataclasses_replace(params.hull, **geo)
                        cm_aft, cm_below = mass_centre(hp)
                        hp = dataclasses_replace(hp, cm_aft=cm_aft, cm_below=cm_below)
                        model = HullModel.from_sections(hp, params.aero, params.environment.gravity)
                        pitch = math.degrees(zero_wind_pitch(model))
                        if abs(pitch) > max_zero_wind_pitch_deg:
                            continue
                        worst = 0.0
                        for u, r in rho.items():
                            tr = trim(model, u, r)
                            miss = abs(tr.tension / _NOTE.mean_reaction(u) - 1.0) if tr.success else math.inf
                            worst = max(worst, miss)
                        found.append((worst, {k: round(v, 4) for k, v in geo.items()}, pitch))
    found.sort(key=lambda item: item[0])
    return found[:keep]


def confirm_search(params: Params, found: Sequence[tuple[float, dict[str, float], float]]) -> list[GeometryStudy]:
    """The real trim of each screened geometry of :func:`plausible_geometry_search` (about 5 s each)."""
    return [study_geometry(params, f"screened {100 * worst:.1f} %", geo) for worst, geo, _ in found]


# ---------------------------------------------------------------------------------------------
# Which pitch the published means imply
# ---------------------------------------------------------------------------------------------

#: Stiffness of the couple that holds the pitch in :func:`held_pitch_trim`, per deg, in units of
#: ``q0 S C`` (the hull's own moment slope is about 0.01 per deg: the pitch is held to ~1e-4 deg).
PITCH_HOLD_STIFFNESS = 3.0


def held_pitch_trim(params: Params, pitch: float, *, density_guess: float = 1.15) -> TrimState:
    """The real trim of the hull HELD at ``pitch`` (rad) in the mean wind of ``params``.

    The hull's pitching moment gets an extra couple ``K (pitch - alpha) + C_0`` (``aero.cm0_0``,
    ``aero.cm0_alpha`` overrides; ``K`` = :data:`PITCH_HOLD_STIFFNESS`), with ``C_0`` cancelling the
    moment about the confluence point at ``pitch`` at ``density_guess`` (kg/m^3). A couple moves no
    force, so :func:`~tether_sim.system.solve_trim` then returns the tether, the density and the
    tension of the hull held at ``pitch``: :func:`~tether_sim.hull.pitch_balance` at the hull's
    altitude. The pitch is held to about 1e-4 deg (the couple's share of the residual moment
    changes with the density in the iteration); ``TrimState.pitch`` is the exact one. Raises
    :class:`~tether_sim.system.TrimError` (e.g. blown down) like ``solve_trim``.
    """
    model = HullModel.from_params(params)
    u = params.wind.speed
    if not u > 0.0:
        raise ValueError("held_pitch_trim needs a mean wind (wind.speed > 0): the couple scales with q0")
    deg = math.degrees(pitch)
    q_sc = 0.5 * density_guess * u * u * model.area * model.length
    c0 = -pitch_balance(model, pitch, u, density_guess).moment / q_sc
    k = PITCH_HOLD_STIFFNESS
    held = with_overrides(
        params, {"aero.cm0_0": params.aero.cm0_0 + k * deg + c0, "aero.cm0_alpha": params.aero.cm0_alpha - k}
    )
    return solve_trim(held)


class PitchWindow(NamedTuple):
    """The pitch band (deg) in which the hull, held there, reproduces a published mean."""

    wind_speed: float
    lowest: float
    highest: float
    best: float  #: least |T / T_pub - 1| in the band
    blown_down_below: bool  #: the band's lower end is where the tether starts to run below the anchor
    best_residual: float  #: T / T_pub - 1 at ``best``


def _default_pitch_grid() -> list[float]:
    return [round(0.05 * k, 2) for k in range(-60, 61)]


def implied_pitch_windows(
    params: Params,
    winds: Sequence[float] = NOTE_WINDS,
    *,
    tolerance: float = 0.05,
    pitch_deg: Sequence[float] | None = None,
) -> list[PitchWindow]:
    """Which pitch reproduces each published mean: one :class:`PitchWindow` per wind (about 10 s each).

    The hull is held at the pitches of ``pitch_deg`` (ascending; default -3 to 3 deg in steps of
    0.05) by :func:`held_pitch_trim` (force balance at that pitch; tether, height and density of the
    real trim). The window is the highest contiguous band of pitch where ``|T/T_pub - 1| < tolerance``
    and the hull has a trimmed state (a second band at negative pitch, where down-force presses the
    hull towards the ground, is left out; at the low pitches of strong wind the tether runs below
    the anchor, "blown down": no state of the model). Independent of the geometry except through
    the small CT offset in the height: what ANY geometry must trim at.

    Cost: :func:`~tether_sim.hull.pitch_balance` at one density screens the grid; held trims then
    decide each end (an inside and an outside neighbour) and the best: about six real trims per wind.
    """
    grid = list(_default_pitch_grid() if pitch_deg is None else pitch_deg)
    model = HullModel.from_params(params)
    return [_window(params, model, u, grid, tolerance) for u in winds]


def _band(ok: Sequence[bool]) -> tuple[int, int] | None:
    """The highest contiguous run of True: (first, last) indices."""
    idx = [k for k, flag in enumerate(ok) if flag]
    if not idx:
        return None
    hi = lo = idx[-1]
    while lo > 0 and ok[lo - 1]:
        lo -= 1
    return lo, hi


def _window(params: Params, model: HullModel, u: float, grid: Sequence[float], tolerance: float) -> PitchWindow:
    """One wind of :func:`implied_pitch_windows`.

    The screen (:func:`~tether_sim.hull.pitch_balance` on the whole grid at one density, a few ms)
    predicts; held trims decide. Each end is bracketed by two adjacent grid pitches, one inside
    and one outside by the real trim (bisection if the prediction was off); the best is the
    screen's least miss at the density of its own held trim (a fixed point, usually one trim).
    """
    pub = _NOTE.mean_reaction(u)
    p_u = _at_wind(params, u)
    n = len(grid)
    nan = math.nan
    none = PitchWindow(u, nan, nan, nan, False, nan)

    def screen(rho: float) -> NDArray[np.float64]:
        return np.array([pitch_balance(model, math.radians(a), u, rho).tension / pub - 1.0 for a in grid])

    cache: dict[int, tuple[float, bool, float]] = {}  # index -> (miss, blown down, density); NaN: no state

    def real(k: int) -> tuple[float, bool, float]:
        if k not in cache:
            try:
                st = held_pitch_trim(p_u, math.radians(grid[k]), density_guess=rho0)
                cache[k] = (st.tension_top / pub - 1.0, False, st.density_at_hull)
            except (TrimError, StaticsError) as error:
                cache[k] = (nan, _failure_label(error) == "blown down", nan)
        return cache[k]

    def ok(k: int) -> bool:
        miss = real(k)[0]
        return math.isfinite(miss) and abs(miss) < tolerance

    # 1. a pitch inside the window by the real trim: the screen's best (or top), re-screened at the
    #    density of each held trim until one is inside
    rho0 = rho = float(air_density(params.atmosphere, np.array(0.9 * params.tether.length)))
    inside = None
    tried: set[int] = set()
    for _ in range(6):
        miss = screen(rho)
        band = _band(list(np.abs(miss) < tolerance))
        if band is None:
            break
        candidates = [band[0] + int(np.argmin(np.abs(miss[band[0] : band[1] + 1]))), band[1]]
        k = next((c for c in candidates if c not in tried), None)
        if k is None:
            break
        tried.add(k)
        if ok(k):
            inside = k
            break
        if math.isfinite(real(k)[2]):
            rho = real(k)[2]
    if inside is None:
        return none

    # 2. each end: predicted at the density of the inside point, then bracketed
    def end(good: int, d: int) -> tuple[int, int | None]:
        predicted = np.abs(screen(real(good)[2])) < tolerance
        k = good
        bad: int | None = None
        while 0 <= k + d < n and predicted[k + d]:
            if k + d in cache and not ok(k + d):  # a known miss or blow-down (the screen has no ground)
                bad = k + d
                break
            k += d
        if bad is None and k != good:
            if ok(k):
                good = k
            else:  # a miss, or no state (blow-down, which the screen cannot see): bisect towards good
                bad = k
        step = 1
        while bad is None:
            c = good + d * step
            if not 0 <= c < n:
                c = n - 1 if d > 0 else 0
                if c == good or ok(c):
                    return c, None  # the window reaches the end of the grid
                bad = c
            elif ok(c):
                good, step = c, 2 * step
            else:
                bad = c
        while abs(bad - good) > 1:
            mid = (good + bad) // 2
            if ok(mid):
                good = mid
            else:
                bad = mid
        return good, bad

    hi, _ = end(inside, +1)
    lo, below = end(inside, -1)
    blown = below is not None and real(below)[1]

    # 3. the best: the least miss of the screen at the density of its own held trim
    best = inside
    for _ in range(4):
        miss = np.abs(screen(real(best)[2])[lo : hi + 1])
        k = lo + int(np.argmin(miss))
        if k == best or not math.isfinite(real(k)[0]):
            break
        best = k
    return PitchWindow(u, grid[lo], grid[hi], grid[best], blown, real(best)[0])


# ---------------------------------------------------------------------------------------------
# The confluence-point sweep and the tables
# ---------------------------------------------------------------------------------------------

#: The confluence-point positions of the sweep in docs/hull_derivation.md (m forward of the CB; m below the axis).
SWEEP_FORWARD: tuple[float, ...] = (0.0, 2.0, 3.75)
SWEEP_BELOW: tuple[float, ...] = (11.0, 8.0, 6.0, 3.0, 0.0, -3.0, -5.6)


def confluence_sweep(
    params: Params, ct_forward_of_cb: Sequence[float], ct_below: Sequence[float]
) -> list[GeometryStudy]:
    """Calibration rows as the confluence point moves (the other positions as in ``params``; ~5 s each).

    ``ct_forward_of_cb``: m forward of the CB; ``ct_below``: m below the axis (negative: above).
    """
    return [
        study_geometry(params, f"CT {f:g} m fwd of CB, {b:g} m below axis", {"ct_aft": params.hull.cb_aft - f,
                                                                           "ct_below": b})
        for f in ct_forward_of_cb
        for b in ct_below
    ]


# ---------------------------------------------------------------------------------------------
# The spread: can any geometry give the published standard deviations too?
# ---------------------------------------------------------------------------------------------

# The published spread is the std of the tether reaction per m/s of *simulated* gust intensity
# (note_data().spread_per_sigma: the mean of the 0.9 and 2.5 m/s rows). The response is close to
# linear in the gust (our 2.5/0.9 std ratio is 2.75 for a 2.78 intensity ratio), so per unit
# intensity the two rows measure the same gain.


@dataclass(frozen=True)
class SpreadRow:
    """One mean wind of a spread study: trim residual and spread residual (percent; NaN if no estimate)."""

    wind_speed: float
    mean_residual_percent: float  #: trimmed top tension against the published mean
    spread_residual_percent: float  #: predicted std per unit gust intensity against the published one
    theta_deg: float  #: trim pitch
    failure: str = ""


@dataclass(frozen=True)
class SpreadCandidate:
    """A hull geometry (``hull.*`` keys, full names) and its spread rows."""

    geometry: dict[str, float]
    zero_wind_pitch_deg: float
    rows: list[SpreadRow]

    @property
    def worst_mean_percent(self) -> float:
        return max((abs(r.mean_residual_percent) if not r.failure else math.inf) for r in self.rows)

    @property
    def worst_spread_percent(self) -> float:
        """The most negative spread residual (the stds fall short everywhere); -inf if a wind failed."""
        return min((r.spread_residual_percent if not r.failure else -math.inf) for r in self.rows)


def geometry_for_calm_pitch(
    params: Params, ct_aft: float, ct_below: float, cg_below: float, calm_pitch_deg: float
) -> dict[str, float]:
    """``hull.*`` overrides: the CT and the CG's depth given, the CG's axial station solved for ``calm_pitch_deg``.

    The calm-air pitch is very sensitive to the CG's axial station (degrees per 0.1 m when the CT is
    near the CB), so the search varies the pitch and solves for the station (Brent on
    :func:`~tether_sim.hull.zero_wind_pitch`, CG between 12 and 17 m aft); the mass centre follows.
    """

    def params_for(cg_aft: float) -> Params:
        keys = {"ct_aft": ct_aft, "ct_below": ct_below, "cg_aft": cg_aft, "cg_below": cg_below}
        return _geometry_params(params, keys)

    def pitch_error(cg_aft: float) -> float:
        return math.degrees(zero_wind_pitch(HullModel.from_params(params_for(cg_aft)))) - calm_pitch_deg

    cg_aft = float(brentq(pitch_error, 12.0, 17.0, xtol=1e-6))
    hull = params_for(cg_aft).hull
    return {
        "hull.ct_aft": ct_aft,
        "hull.ct_below": ct_below,
        "hull.cg_aft": cg_aft,
        "hull.cg_below": cg_below,
        "hull.cm_aft": hull.cm_aft,
        "hull.cm_below": hull.cm_below,
    }


def _spread_row(task: tuple[Params, float]) -> SpreadRow:
    from tether_sim.linear import spectral_tension  # the coupled linearisation (a few seconds per wind)

    params, wind = task
    p = with_overrides(params, {"wind.speed": wind, "turbulence.sigma": 1.0, "turbulence.duration": 3600.0})
    try:
        estimate = spectral_tension(p)
    except (TrimError, StaticsError, CoupledSolverError, ValueError) as error:
        nan = math.nan
        return SpreadRow(wind, nan, nan, nan, str(error).split(":")[0][:60])
    return SpreadRow(
        wind,
        100.0 * (estimate.tension_top_N / _NOTE.mean_reaction(wind) - 1.0),
        _NOTE.spread_residual_percent(estimate.tension_top_std_N, estimate.gust_sigma_mps, wind),
        math.degrees(estimate.pitch_trim_rad),
    )


def spread_candidate(params: Params, geometry: Mapping[str, float], jobs: int = 1) -> SpreadCandidate:
    """Trim residuals and spectral spread residuals (:mod:`tether_sim.linear`) of ``params`` + ``geometry``.

    One linearisation per published wind (about 5 s each at 51 nodes); ``jobs`` processes.
    """
    p = with_overrides(params, dict(geometry)) if geometry else params
    tasks = [(p, u) for u in NOTE_WINDS]
    if jobs > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=jobs) as pool:
            rows = list(pool.map(_spread_row, tasks))
    else:
        rows = [_spread_row(t) for t in tasks]
    pitch = math.degrees(zero_wind_pitch(HullModel.from_params(p)))
    return SpreadCandidate(dict(geometry), pitch, rows)


def spread_search(
    params: Params,
    start: Sequence[float],
    *,
    evaluations: int = 80,
    mean_tolerance_percent: float = 4.5,
    cg_below_max: float = 5.45,
    jobs: int = 2,
    report: Callable[[SpreadCandidate], None] | None = None,
) -> list[SpreadCandidate]:
    """Search for the geometry whose worst spread residual is least negative, means held.

    Variables ``(ct_aft, ct_below, cg_below, calm_pitch_deg)`` (:func:`geometry_for_calm_pitch`),
    from ``start``; objective: minus the worst spread residual (percent), plus a penalty of
    ``10 (|mean residual| - mean_tolerance_percent)^2`` per wind outside the tolerance. A CG below the
    envelope (``cg_below > cg_below_max``, the radius) is refused outright (not evaluated). One local
    Nelder-Mead run of ``evaluations`` geometries (about 11 s each on two cores): it maps the
    frontier near ``start``, it does not prove a global optimum. Returns every candidate evaluated.
    """
    from scipy.optimize import minimize

    seen: list[SpreadCandidate] = []

    def cost(x: NDArray[np.float64]) -> float:
        if x[2] > cg_below_max:
            return 1.0e6
        try:
            geometry = geometry_for_calm_pitch(params, *map(float, x))
        except ValueError:
            return 1.0e6
        candidate = spread_candidate(params, geometry, jobs)
        seen.append(candidate)
        if report is not None:
            report(candidate)
        if not math.isfinite(candidate.worst_spread_percent):
            return 1.0e4
        penalty = sum(max(0.0, abs(r.mean_residual_percent) - mean_tolerance_percent) ** 2 for r in candidate.rows)
        return -candidate.worst_spread_percent + 10.0 * penalty

    x0 = np.asarray(start, dtype=float)
    steps = np.diag([0.3, 0.1, -0.5, 0.3])
    options = {"maxfev": evaluations, "xatol": 0.01, "fatol": 0.1, "initial_simplex": np.vstack([x0, x0 + steps])}
    minimize(cost, x0, method="Nelder-Mead", options=options)
    return seen


def format_spread(candidates: Sequence[SpreadCandidate]) -> str:
    """A Markdown table: geometry, then per wind 'mean residual / spread residual'."""
    lines = [
        "| CT aft / below (m) | CG aft / below (m) | calm pitch | "
        + " | ".join(f"{u:g} m/s: mean / std" for u in NOTE_WINDS)
        + " |",
        "|---|---|---|" + "---|" * len(NOTE_WINDS),
    ]
    for c in candidates:
        g = c.geometry
        cells = [
            r.failure or f"{r.mean_residual_percent:+.1f} / {r.spread_residual_percent:+.1f} %" for r in c.rows
        ]
        lines.append(
            f"| {g.get('hull.ct_aft', math.nan):.2f} / {g.get('hull.ct_below', math.nan):+.2f} "
            f"| {g.get('hull.cg_aft', math.nan):.2f} / {g.get('hull.cg_below', math.nan):.2f} "
            f"| {c.zero_wind_pitch_deg:+.2f} deg | " + " | ".join(cells) + " |"
        )
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The given rows: the preset re-tuned on each published row (issue 10)
# ---------------------------------------------------------------------------------------------

#: The given rows of Table 3: the (sigma_w target, U) pairs the note publishes a mean reaction for
#: (its 0.9 and 2.5 m/s rows), by sigma then wind.
GIVEN_ROWS: tuple[tuple[float, float], ...] = tuple(sorted(_NOTE.published))

#: The hull keys the given-row fit varies (through :func:`geometry_for_calm_pitch`; the CB stays at
#: the envelope's volume centroid, the mass centre follows the CG).
FIT_KEYS: tuple[str, ...] = ("hull.ct_aft", "hull.ct_below", "hull.cg_aft", "hull.cg_below", "hull.cm_aft",
                             "hull.cm_below")


@dataclass(frozen=True)
class GivenRowResidual:
    """One given row: the published mean against the trimmed tension carried to the run's mean (N)."""

    sigma_target: float
    wind_speed: float
    published: float  #: the row's own published mean reaction
    trim_tension: float  #: the real trim at the row's wind (NaN if none)
    gap: float = 0.0  #: the 60-minute mean over the trim, minus 1, as measured (0: the trim alone)

    @property
    def predicted(self) -> float:
        """The run's mean this predicts: ``trim_tension (1 + gap)``."""
        return self.trim_tension * (1.0 + self.gap)

    @property
    def residual_percent(self) -> float:
        return 100.0 * (self.predicted / self.published - 1.0)


def turbulent_gaps(table3_rows: Sequence[Mapping[str, object]]) -> dict[tuple[float, float], float]:
    """``mean / trim - 1`` of each finished run of a ``tether-sim table3`` result (its ``table3.json``).

    The run's trimmed tension is its own start, so the gap is what turbulence adds to (or takes from)
    the mean of that geometry; :func:`fit_given_rows` carries it to a nearby geometry.
    """
    gaps = {}
    for row in table3_rows:
        if row.get("error"):
            continue
        mean, trim_tension = float(row["tension_top_mean_N"]), float(row["tension_top_trim_N"])  # type: ignore[arg-type]
        gaps[(float(row["gust_sigma_target_mps"]), float(row["wind_mps"]))] = mean / trim_tension - 1.0  # type: ignore[arg-type]
    return gaps


def given_row_residuals(
    rows: Sequence[CalibrationRow], gaps: Mapping[tuple[float, float], float] | None = None
) -> list[GivenRowResidual]:
    """Each given row against the trim at its wind (``rows``: a :func:`calibration_study`), carried by ``gaps``."""
    trims = {r.wind_speed: r.tension for r in rows}
    gaps = gaps or {}
    return [
        GivenRowResidual(s, u, _NOTE.published[(s, u)].tension_top_mean_N, trims.get(u, math.nan),
                         gaps.get((s, u), 0.0))
        for s, u in GIVEN_ROWS
    ]


def load_table3_rows(path: str) -> list[dict[str, object]]:
    """The rows of a ``tether-sim table3`` result: its ``table3.json``, or a ``table3.csv`` (such as
    ``docs/figures/table3_preset.csv``; a row with a non-empty ``error`` keeps only that)."""
    import csv
    import json

    if path.endswith(".json"):
        with open(path, encoding="utf-8") as f:
            return list(json.load(f))
    rows: list[dict[str, object]] = []
    with open(path, encoding="utf-8", newline="") as f:
        for raw in csv.DictReader(f):
            if raw.get("error"):
                rows.append({"gust_sigma_target_mps": float(raw["gust_sigma_target_mps"]),
                             "wind_mps": float(raw["wind_mps"]), "error": raw["error"]})
            else:
                rows.append({k: float(v) for k, v in raw.items() if k != "error" and v != ""})
    return rows


def blow_down_floor(
    params: Params, wind_speed: float, *, pitch_flying_deg: float = 0.5, tol_deg: float = 1e-3
) -> tuple[float, float]:
    """The least trimmed top tension at ``wind_speed`` in the note's model (no ground,
    :data:`NOTE_MODEL_BELOW_ANCHOR`): ``(pitch deg, tension N)`` at the blow-down edge.

    The tension at a given pitch is the force balance there (:func:`held_pitch_trim`) and hardly
    depends on the geometry (only through the CT offset in the height); it falls with the pitch, and
    below the edge the tether leaves the anchor downwards (no state of that model). With the ground
    (``contact``, the policy of the Table 3 runs and of :func:`fit_given_rows`) there is no such floor:
    below the edge the lower tether lies on the ground and the tension keeps falling with the pitch
    (about 650 N/deg at 32.5 m/s, docs/hull_derivation.md §10). Bisection between
    ``pitch_flying_deg`` (must fly) and the pitch 1 deg lower, to ``tol_deg``; about ten real trims.
    """
    p_u = _at_wind(params, wind_speed)

    def flies(deg: float) -> TrimState | None:
        try:
            return held_pitch_trim(p_u, math.radians(deg))
        except (TrimError, StaticsError) as error:
            if _failure_label(error) != "blown down":
                raise
            return None

    hi, lo = pitch_flying_deg, pitch_flying_deg - 1.0
    state = flies(hi)
    if state is None:
        raise ValueError(f"blow_down_floor: the hull held at {hi} deg is blown down at {wind_speed} m/s")
    if flies(lo) is not None:
        raise ValueError(f"blow_down_floor: no blow-down edge between {lo} and {hi} deg at {wind_speed} m/s")
    while hi - lo > tol_deg:
        mid = 0.5 * (hi + lo)
        found = flies(mid)
        if found is None:
            lo = mid
        else:
            hi, state = mid, found
    return math.degrees(state.pitch), state.tension_top


@dataclass(frozen=True)
class GivenRowFit:
    """A geometry (``hull.*`` overrides, full names) and its trims and given-row residuals."""

    geometry: dict[str, float]
    zero_wind_pitch_deg: float
    rows: list[CalibrationRow]
    residuals: list[GivenRowResidual]

    @property
    def worst_percent(self) -> float:
        """The largest ``|residual|`` over the given rows (infinite if a wind has no trim)."""
        return max((abs(r.residual_percent) if math.isfinite(r.residual_percent) else math.inf) for r in self.residuals)

    @property
    def least_anchor_angle_deg(self) -> float:
        return min((r.anchor_angle_deg if not r.failure else -math.inf) for r in self.rows)


def given_row_fit(
    params: Params,
    geometry: Mapping[str, float],
    gaps: Mapping[tuple[float, float], float] | None = None,
    below_anchor: str = PRESET_FIT_BELOW_ANCHOR,
) -> GivenRowFit:
    """The real trims of ``params`` + ``geometry`` at the published winds and the given-row residuals,
    under the ground policy ``below_anchor`` (default that of the Table 3 runs, :data:`PRESET_FIT_BELOW_ANCHOR`)."""
    p = with_overrides(params, dict(geometry)) if geometry else params
    rows = calibration_study(p, below_anchor=below_anchor)
    pitch = math.degrees(zero_wind_pitch(HullModel.from_params(p)))
    return GivenRowFit(dict(geometry), pitch, rows, given_row_residuals(rows, gaps))


def rounded_geometry(params: Params, geometry: Mapping[str, float]) -> dict[str, float]:
    """``geometry`` as the configuration stores it: positions to the centimetre, the mass centre
    recomputed from the rounded CG (:func:`~tether_sim.hull.mass_centre`) and rounded too."""
    keys = ("ct_aft", "ct_below", "cg_aft", "cg_below")
    rounded = {k: round(float(geometry[f"hull.{k}"]), 2) for k in keys}
    hull = _geometry_params(params, rounded).hull
    return {**{f"hull.{k}": v for k, v in rounded.items()},
            "hull.cm_aft": round(hull.cm_aft, 2), "hull.cm_below": round(hull.cm_below, 2)}


def fit_given_rows(
    params: Params,
    start: Sequence[float],
    gaps: Mapping[tuple[float, float], float] | None = None,
    *,
    goal_percent: float = 4.0,
    below_anchor: str = PRESET_FIT_BELOW_ANCHOR,
    anchor_margin_deg: float = 0.3,
    calm_pitch_limit_deg: float = 4.5,
    cg_below_max: float | None = None,
    ct_forward_min: float = 1.5,
    evaluations: int = 300,
    min_altitude_m: float = 0.0,
) -> GivenRowFit:
    """Re-tune the geometry so that every given row's predicted mean comes within ``goal_percent``.

    Variables ``(ct_aft, ct_below, cg_below, calm-air pitch deg)`` from ``start``, the CG's station
    solved from the calm-air pitch (:func:`geometry_for_calm_pitch`; the mass centre follows, the CB
    stays). The prediction is the real trim at the row's wind times ``1 + gap`` (:func:`turbulent_gaps`
    of a previous ``table3`` run; none: the trim alone). Objective: the sum over the ten rows of
    ``max(0, |residual| - goal)^2`` (percent^2; a row that cannot reach the goal is still pulled as
    close as it goes, without stopping the others' improvement, as a plain maximum would), plus
    ``10 (margin - angle)^2`` (deg^2) where a wind's tether leaves the anchor at less than
    ``anchor_margin_deg`` (so that rounding to the centimetre cannot blow it down; only under a policy
    that refuses a grounded tether: under ``contact``, the default ``below_anchor``, a trim with the
    lower tether on the ground is a state like any other and no margin applies), plus 1e-3 of the
    worst residual to break ties. A calm-air pitch beyond ``calm_pitch_limit_deg`` and a CG outside
    the envelope (``cg_below`` beyond ``cg_below_max``, default the hull's radius) are refused (not
    evaluated). ``min_altitude_m``: the note's premise that the hull flies above a height (its gust scale
    is that "above 1000 ft", 304.8 m): a trim whose mass centre is lower, or that has tether lying on the
    ground, adds ``(shortfall / 1 m)^2`` (and ``(grounded / 1 m)^2``), so the fit trades the residuals
    against the height rather than buy them with a blown-down hull. Nelder-Mead over ``evaluations``
    geometries of five real trims each (about 0.2 s each): a local search, so try more than one start.
    Returns the best, rounded as the configuration stores it (:func:`rounded_geometry`) and re-trimmed.
    """
    from scipy.optimize import minimize

    cg_limit = 0.5 * params.hull.diameter if cg_below_max is None else cg_below_max

    def cost(x: NDArray[np.float64]) -> float:
        if abs(x[3]) > calm_pitch_limit_deg or x[2] > cg_limit or x[0] > params.hull.cb_aft - ct_forward_min:
            return 1.0e6
        try:
            geometry = geometry_for_calm_pitch(params, *map(float, x))
        except ValueError:
            return 1.0e6
        fit = given_row_fit(params, geometry, gaps, below_anchor)
        if not math.isfinite(fit.worst_percent):
            return 1.0e4
        over = sum(max(0.0, abs(r.residual_percent) - goal_percent) ** 2 for r in fit.residuals)
        short = 0.0 if below_anchor == "contact" else max(0.0, anchor_margin_deg - fit.least_anchor_angle_deg)
        low = sum(max(0.0, min_altitude_m - r.height) ** 2 + r.grounded_length**2 for r in fit.rows) \
            if min_altitude_m > 0.0 else 0.0
        return over + 10.0 * short**2 + low + 1.0e-3 * fit.worst_percent

    x0 = np.asarray(start, dtype=float)
    steps = np.diag([0.2, 0.05, 0.3, 0.3])
    options = {"maxfev": evaluations, "xatol": 1e-3, "fatol": 1e-4, "initial_simplex": np.vstack([x0, x0 + steps])}
    best = minimize(cost, x0, method="Nelder-Mead", options=options)
    geometry = rounded_geometry(params, geometry_for_calm_pitch(params, *map(float, best.x)))
    return given_row_fit(params, geometry, gaps, below_anchor)


def format_given_rows(fit: GivenRowFit) -> str:
    """A Markdown table of a :class:`GivenRowFit`: per given row, trim, gap, predicted mean, residual."""
    g = fit.geometry
    head = (
        f"CT {g.get('hull.ct_aft', math.nan):.2f} aft / {g.get('hull.ct_below', math.nan):+.2f} below, "
        f"CG {g.get('hull.cg_aft', math.nan):.2f} / {g.get('hull.cg_below', math.nan):.2f}, "
        f"CM {g.get('hull.cm_aft', math.nan):.2f} / {g.get('hull.cm_below', math.nan):.2f} (m); "
        f"calm-air pitch {fit.zero_wind_pitch_deg:+.2f} deg; worst {fit.worst_percent:.2f} %; "
        f"least anchor angle {fit.least_anchor_angle_deg:.2f} deg\n\n"
        "| sigma_w | U (m/s) | trim pitch (deg) | trim grounded (m) | trim T_top (N) | gap (%) | predicted mean (N) "
        "| published (N) | residual (%) |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    theta = {r.wind_speed: r.theta_deg for r in fit.rows}
    grounded = {r.wind_speed: r.grounded_length for r in fit.rows}
    lines = [
        f"| {r.sigma_target:g} | {r.wind_speed:g} | {theta[r.wind_speed]:.3f} | {grounded[r.wind_speed]:.0f} "
        f"| {r.trim_tension:.0f} "
        f"| {100 * r.gap:+.2f} | {r.predicted:.0f} | {r.published:.0f} | {r.residual_percent:+.2f} |"
        for r in fit.residuals
    ]
    return head + "\n".join(lines) + "\n"


def _max_residual_text(study: GeometryStudy) -> str:
    worst = study.max_abs_residual
    return f"{100 * worst:.1f} %" if math.isfinite(worst) else "n/a (no trimmed state at some wind)"


def format_study(study: GeometryStudy) -> str:
    """A Markdown table of one geometry's calibration rows."""
    head = (
        f"**{study.label}** — zero-wind pitch {study.zero_wind_pitch_deg:+.2f} deg, "
        f"max |residual| {_max_residual_text(study)}\n\n"
        "| U (m/s) | h_CM (m) | rho (kg/m^3) | theta = alpha (deg) | phi_top (deg) | phi_anchor (deg) "
        "| T_top (N) | published (N) | residual (%) |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in study.rows:
        if r.failure:
            lines.append(f"| {r.wind_speed:g} | {r.failure} | | | | | | {r.published:.0f} | |")
            continue
        lines.append(
            f"| {r.wind_speed:g} | {r.height:.0f} | {r.density:.4f} | {r.theta_deg:.2f}{'*' if r.alpha_held else ''} "
            f"| {r.phi_top_deg:.1f} | {r.anchor_angle_deg:.1f} | {r.tension:.0f} | {r.published:.0f} "
            f"| {r.residual_percent:+.1f} |"
        )
    return head + "\n".join(lines) + "\n"


def format_sweep(studies: Sequence[GeometryStudy]) -> str:
    """A compact Markdown table of a :func:`confluence_sweep`: trim angle and residual per wind."""
    winds = [r.wind_speed for r in studies[0].rows]
    head = (
        "| ct_aft (m) | ct_below (m) | calm-air pitch (deg) | "
        + " | ".join(f"theta @{u:g}" for u in winds)
        + " | "
        + " | ".join(f"T/T_pub-1 @{u:g} (%)" for u in winds)
        + " |\n|"
        + "---|" * (3 + 2 * len(winds))
        + "\n"
    )
    lines = []
    for st in studies:
        pitch = st.zero_wind_pitch_deg
        pitch_text = f"{pitch:+.1f}" if abs(pitch) < 90.0 else f"{pitch:+.0f} (capsizes)"
        lines.append(
            f"| {st.overrides['ct_aft']:.2f} | {st.overrides['ct_below']:.2f} | {pitch_text} | "
            + " | ".join(r.failure or (f"{r.theta_deg:.2f}" + ("*" if r.alpha_held else "")) for r in st.rows)
            + " | "
            + " | ".join("-" if r.failure else f"{r.residual_percent:+.0f}" for r in st.rows)
            + " |"
        )
    note = "\n\\* trim outside the trusted alpha range: coefficients held at their end values\n"
    return head + "\n".join(lines) + "\n" + (note if any(r.alpha_held for st in studies for r in st.rows) else "")


def format_windows(windows: Sequence[PitchWindow]) -> str:
    """A Markdown table of :func:`implied_pitch_windows`."""
    head = "| U (m/s) | lowest (deg) | highest (deg) | best (deg) | residual at best (%) |\n|---|---|---|---|---|\n"
    lines = [
        f"| {w.wind_speed:g} | {w.lowest:.2f}{' (blown down below)' if w.blown_down_below else ''} "
        f"| {w.highest:.2f} | {w.best:.2f} | {100 * w.best_residual:+.1f} |"
        for w in windows
    ]
    return head + "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Print the calibration study of docs/hull_derivation.md section 10.

    ``python tools/calibration.py [--search] [--windows] [--sweep] [--spread] [--fit-given [--gaps TABLE3]]
    [preset.yaml ...]``: the
    shipped default, then each preset (about 5-10 s each); ``--search`` adds the plausible-box
    search (screen, then the best five re-checked with the real trim: about 30 s), ``--windows`` the
    pitch each published mean implies (about 45 s), ``--sweep`` the confluence-point sweep
    (21 geometries: about two minutes). Times on one core; all four together about 4 minutes.
    ``--spread``: the spread study (:func:`spread_search` from each preset given, else from the
    shipped preset): can a geometry that keeps the means also give the published standard
    deviations? About 20 minutes on two cores.
    ``--fit-given``: :func:`fit_given_rows` from each preset given (else the shipped preset), each
    given row's trim carried by the gaps of the ``table3`` result ``--gaps TABLE3`` (``table3.json``
    or ``.csv`` of a run of a nearby geometry; without it the trim alone), then the blow-down floor
    at 32.5 m/s (:func:`blow_down_floor`). About 3 minutes per preset on one core.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    gaps_path = None
    if "--gaps" in args:
        k = args.index("--gaps")
        gaps_path = args[k + 1]
        del args[k : k + 2]
    base = load_params()

    def timed(label: str, start: float) -> None:
        print(f"({label}: {time.perf_counter() - start:.0f} s)\n", file=sys.stderr)

    if "--search" in args:
        start = time.perf_counter()
        found = plausible_geometry_search(base, keep=5)
        print("Plausible-box search: screened (hull-only trim, fixed density per wind), then the real trim:\n")
        print("| screened max |residual| | real max |residual| | calm-air pitch (deg) | geometry |\n|---|---|---|---|")
        for (worst, geo, pitch), study in zip(found, confirm_search(base, found), strict=True):
            print(f"| {100 * worst:.1f} % | {_max_residual_text(study)} | {pitch:+.2f} | {geo} |")
        print()
        timed("search", start)
    if "--windows" in args:
        start = time.perf_counter()
        print("Pitch that reproduces each published mean within 5 % (hull held at that pitch, real trim):\n")
        print(format_windows(implied_pitch_windows(base)))
        timed("windows", start)
    if "--sweep" in args:
        start = time.perf_counter()
        print("Confluence-point sweep (CG, CB as shipped):\n")
        print(format_sweep(confluence_sweep(base, SWEEP_FORWARD, SWEEP_BELOW)))
        timed("sweep", start)
    if "--spread" in args:
        start = time.perf_counter()
        note_trim = default_config_path().parent / "kari_32m_note_trim.yaml"
        presets = [a for a in args if not a.startswith("--")] or [str(note_trim)]
        for path in presets:
            preset = load_params(path)
            hull = preset.hull
            calm = math.degrees(zero_wind_pitch(HullModel.from_params(preset)))
            keys = ("ct_aft", "ct_below", "cg_aft", "cg_below", "cm_aft", "cm_below")
            shipped = spread_candidate(preset, {f"hull.{k}": getattr(hull, k) for k in keys}, jobs=2)
            print(f"Spread study from {path} (penalty on means outside 4.5 %, CG inside the envelope):\n")
            found = spread_search(
                preset,
                (hull.ct_aft, hull.ct_below, hull.cg_below, calm),
                report=lambda c: print(format_spread([c]).splitlines()[-1], file=sys.stderr, flush=True),
            )
            feasible = sorted((c for c in found if c.worst_mean_percent <= 5.0), key=lambda c: -c.worst_spread_percent)
            print(format_spread([shipped, *feasible[:5]]))
            best = f"best worst-row std residual {feasible[0].worst_spread_percent:+.1f} %" if feasible else "none"
            print(f"\n{len(found)} geometries evaluated, {len(feasible)} with every mean within 5 %; {best}\n")
        timed("spread", start)
    if "--fit-given" in args:
        start = time.perf_counter()
        gaps = turbulent_gaps(load_table3_rows(gaps_path)) if gaps_path else None
        note_trim = default_config_path().parent / "kari_32m_note_trim.yaml"
        for path in [a for a in args if not a.startswith("--")] or [str(note_trim)]:
            preset = load_params(path)
            hull = preset.hull
            calm = math.degrees(zero_wind_pitch(HullModel.from_params(preset)))
            keys = ("ct_aft", "ct_below", "cg_aft", "cg_below", "cm_aft", "cm_below")
            print(f"Given rows of {path} (gaps: {gaps_path or 'none, the trim alone'}):\n")
            print(format_given_rows(given_row_fit(preset, {f"hull.{k}": getattr(hull, k) for k in keys}, gaps)))
            print("Re-tuned from it (fit_given_rows, goal 4 %):\n")
            print(format_given_rows(fit_given_rows(preset, (hull.ct_aft, hull.ct_below, hull.cg_below, calm), gaps)))
            pitch, tension = blow_down_floor(preset, 32.5)
            worst = max(_NOTE.rows_at(32.5), key=lambda r: tension / r.tension_top_mean_N)
            print(f"Blow-down floor at 32.5 m/s in the note's model (no ground; with the ground, the fit's "
                  f"policy, no floor): pitch {pitch:.3f} deg, T_top {tension:.0f} N, "
                  f"{100 * (tension / worst.tension_top_mean_N - 1):+.2f} % against the "
                  f"{worst.gust_sigma_target_mps:g} m/s row ({worst.tension_top_mean_N:.0f} N)\n")
        timed("fit-given", start)
    print(format_study(study_geometry(base, "shipped default (config/kari_32m.yaml)", {})))
    for path in (a for a in args if not a.startswith("--")):
        print(format_study(study_geometry(load_params(path), f"preset {path} (ground: {PRESET_FIT_BELOW_ANCHOR})", {},
                                          below_anchor=PRESET_FIT_BELOW_ANCHOR)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
