"""tools/calibration.py: the calibration against the note's mean tether reactions (docs/hull_derivation.md §10).

Every number here is a real trim (system.solve_trim: hull trim, box-scheme static tether, density at
altitude), about 1-2 s each, so the tests use few winds. The documented tables are printed to 0.1 %;
the tolerances below (0.15 percentage points) allow that rounding and nothing more, so a change
anywhere in the trim's physics that moves a documented number shows up here and the doc must follow.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from tether_sim.atmosphere import air_density
from tether_sim.hull import HullModel, pitch_balance, trim, zero_wind_pitch
from tether_sim.note import note_data
from tether_sim.params import load_params, with_overrides

ROOT = Path(__file__).resolve().parent.parent
PRESET = ROOT / "config" / "kari_32m_note_trim.yaml"


def _load_tool(name: str):
    """A script of tools/ as a module (registered in sys.modules, so that its worker functions pickle)."""
    spec = importlib.util.spec_from_file_location(f"tools_{name}", ROOT / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


cal = _load_tool("calibration")

#: docs/hull_derivation.md section 10: residual (%) of the trimmed top tension per wind.
DEFAULT_RESIDUALS = {12.5: 24.7, 32.5: 142.3}
NOTE = note_data()
#: The note's premise: its vertical gust scale is the one "above 1000 ft", so its aerostat flies above 304.8 m.
NOTE_FLOOR_M = 304.8
#: The target on the means: within 5 % of the published mean reaction.
MEAN_TARGET = 0.05
ROUNDING = 0.15  # percentage points: the tables' 0.1 % print rounding plus margin


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def default_rows(params):
    return cal.calibration_study(params, winds=tuple(DEFAULT_RESIDUALS))


@pytest.fixture(scope="module")
def preset_study():
    # the preset's own trim, the start of its Table 3 runs: the policy those run with (contact)
    return cal.study_geometry(load_params(PRESET), "preset", below_anchor=cal.PRESET_FIT_BELOW_ANCHOR)


def test_default_geometry_overshoots_the_published_means_as_documented(default_rows):
    # The reason the preset exists (docs/model.md §7): a real bridle trims high and pulls far too hard.
    for r in default_rows:
        assert not r.failure
        assert r.residual_percent == pytest.approx(DEFAULT_RESIDUALS[r.wind_speed], abs=ROUNDING), r
        assert r.theta_deg > 3.0
        # the lift of a 4-7 deg trim keeps the hull high: 770-880 m, tether well clear of the ground
        assert 760.0 < r.height < 890.0 and r.anchor_angle_deg > 30.0


def test_note_trim_preset_flies_where_the_note_s_aerostat_flies(preset_study):
    """The note's own premise: its gust scale is that "above 1000 ft" (304.8 m), so its aerostat flies
    above 304.8 m. The preset trims there at every published wind, its tether clear of the ground, at the
    near-zero-lift pitch the published means imply (below 1.5 deg; the default trims at 4-7 deg)."""
    rows = preset_study.rows
    assert [r.wind_speed for r in rows] == list(cal.NOTE_WINDS)
    for r in rows:
        assert not r.failure, r
        assert r.height > NOTE_FLOOR_M and r.grounded_length == 0.0 and r.anchor_angle_deg > 0.0, r
        assert 0.0 < r.theta_deg < 1.5, r


def _pitch_flying_at(params, wind_speed: float, height: float) -> float:
    """The pitch (rad) at which the hull held at that pitch (:func:`held_pitch_trim`) trims at ``height``
    (m) in ``wind_speed``: bisection on the held-pitch trim's height, which rises with the pitch (more lift)."""
    p_u = cal._at_wind(params, wind_speed, "contact")
    lo, hi = math.radians(0.2), math.radians(3.0)
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cal.held_pitch_trim(p_u, mid).hull_state[1] < height else (lo, mid)
    return 0.5 * (lo + hi)


def test_note_trim_preset_against_the_published_means(preset_study):
    """The preset's trimmed tension against the note's published mean reactions (the mean of its two rows at
    each wind: turbulence moves a run's mean by a few percent, docs/results.md): within 5 % (the target) up to
    22.5 m/s. At 32.5 m/s the premise sets a floor: the least pitch that flies at 304.8 m already pulls more
    than 5 % above both published means there, so no geometry meets them under it; the preset sits within
    1 % of that floor (it flies 7 m above it, at about 5 N per m of height, plus the centimetre rounding)."""
    trims = {r.wind_speed: r for r in preset_study.rows}
    for u in (12.5, 17.5, 22.5):
        assert abs(trims[u].tension / NOTE.mean_reaction(u) - 1.0) < MEAN_TARGET, trims[u]
    preset = load_params(PRESET)
    floor_pitch = _pitch_flying_at(preset, 32.5, NOTE_FLOOR_M)
    floor = cal.held_pitch_trim(cal._at_wind(preset, 32.5, "contact"), floor_pitch).tension_top
    for row in NOTE.rows_at(32.5):
        assert floor / row.tension_top_mean_N - 1.0 > MEAN_TARGET, (floor, row)
    assert 0.0 < trims[32.5].tension / floor - 1.0 < 0.01, (trims[32.5].tension, floor)


def test_note_trim_preset_trim_survives_a_centimetre():
    """The configuration stores positions to the centimetre: moving the CT or the CG by 1 cm either way
    must leave every published wind trimmed above 304.8 m (contact policy), else the shipped trim is ill-conditioned
    (near the CB, 1 cm of CG station moves the calm-air pitch by 0.2 deg here and blew a free fit's
    32.5 m/s trim down, docs §10). The mass centre moves nothing in the trim (measured: < 0.005 %)."""
    preset = load_params(PRESET)
    h = preset.hull
    base = {f"hull.{k}": getattr(h, k) for k in ("ct_aft", "ct_below", "cg_aft", "cg_below", "cm_aft", "cm_below")}
    for key in ("hull.ct_aft", "hull.ct_below", "hull.cg_aft", "hull.cg_below"):
        for step in (-0.01, 0.01):
            fit = cal.given_row_fit(preset, {**base, key: base[key] + step})
            assert all(not r.failure and r.height > NOTE_FLOOR_M for r in fit.rows), (key, step, fit.rows)


def test_screening_density_is_where_the_default_really_flies(params, default_rows):
    # The plausible-box search screens with the hull-only trim at the density of SCREENING_HEIGHTS;
    # that is the same physics as the real trim only if the heights are right. At the default (the
    # search's winner) the screened tension must agree with the real trim's within 0.3 %.
    model = HullModel.from_params(params)
    for r in default_rows:
        assert cal.SCREENING_HEIGHTS[r.wind_speed] == pytest.approx(r.height, abs=12.0)
        rho = float(air_density(params.atmosphere, np.array(cal.SCREENING_HEIGHTS[r.wind_speed])))
        screened = trim(model, r.wind_speed, rho)
        assert screened.tension == pytest.approx(r.tension, rel=3e-3)
        assert math.degrees(screened.theta) == pytest.approx(r.theta_deg, abs=0.01)


def test_held_pitch_trim_is_the_force_balance_at_the_hulls_altitude(params):
    # The couple that holds the pitch moves no force: the held trim's tension and top angle are
    # pitch_balance at the held pitch and the trim's own density; the pitch is held to ~1e-4 deg.
    p = with_overrides(params, {"wind.speed": 22.5})
    st = cal.held_pitch_trim(p, math.radians(0.65))
    assert math.degrees(st.pitch) == pytest.approx(0.65, abs=1e-3)
    hb = pitch_balance(HullModel.from_params(params), st.pitch, 22.5, st.density_at_hull)
    assert st.tension_top == pytest.approx(hb.tension, rel=1e-9)
    assert st.tether.angle_top == pytest.approx(hb.phi_top, abs=1e-9)
    # ... and reproduces the published mean at 22.5 m/s (docs: best 0.65 deg, +0.1 %)
    assert st.tension_top / note_data().mean_reaction(22.5) - 1.0 == pytest.approx(0.001, abs=0.002)


def test_implied_pitch_window_in_strong_wind_is_cut_by_blow_down(params):
    # At 32.5 m/s the published mean needs a pitch of at most 0.35 deg, and below 0.25 deg the
    # tether runs below the anchor (no state of the model): the window is 0.25-0.35 deg.
    (w,) = cal.implied_pitch_windows(params, winds=(32.5,))
    assert (w.lowest, w.highest) == (0.25, 0.35)
    assert w.blown_down_below
    assert w.best == 0.25 and abs(w.best_residual) < 0.05


def test_band_is_the_highest_contiguous_run():
    assert cal._band([False, True, True, False, True, True, True, False]) == (4, 6)
    assert cal._band([True, True]) == (0, 1)
    assert cal._band([False, False]) is None


def test_tables_format_failed_rows(params):
    row = cal.CalibrationRow.failed(32.5, "blown down")
    study = cal.GeometryStudy("x", {"ct_aft": 10.0, "ct_below": -5.6}, 1.0, [row])
    assert math.isinf(study.max_abs_residual)
    assert "blown down" in cal.format_study(study)
    assert "| blown down |" in cal.format_sweep([study])


def test_calm_pitch_parametrisation_recovers_the_preset():
    """The spread search varies the calm-air pitch and solves the CG's station: the preset's comes back."""
    preset = load_params(PRESET)
    pitch = math.degrees(zero_wind_pitch(HullModel.from_params(preset)))
    h = preset.hull
    geometry = cal.geometry_for_calm_pitch(preset, h.ct_aft, h.ct_below, h.cg_below, pitch)
    assert geometry["hull.cg_aft"] == pytest.approx(h.cg_aft, abs=1e-5)
    # the preset's mass centre is printed to 0.01 m
    assert geometry["hull.cm_aft"] == pytest.approx(h.cm_aft, abs=0.005)
    assert geometry["hull.cm_below"] == pytest.approx(h.cm_below, abs=0.005)
