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
PRESET_RESIDUALS = {12.5: 1.4, 17.5: -4.5, 22.5: -3.5, 27.5: -1.3, 32.5: 4.3}
ROUNDING = 0.15  # percentage points: the tables' 0.1 % print rounding plus margin


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def default_rows(params):
    return cal.calibration_study(params, winds=tuple(DEFAULT_RESIDUALS))


@pytest.fixture(scope="module")
def preset_study():
    return cal.study_geometry(load_params(PRESET), "preset")


def test_default_geometry_overshoots_the_published_means_as_documented(default_rows):
    # The reason the preset exists (docs/model.md §7): a real bridle trims high and pulls far too hard.
    for r in default_rows:
        assert not r.failure
        assert r.residual_percent == pytest.approx(DEFAULT_RESIDUALS[r.wind_speed], abs=ROUNDING), r
        assert r.theta_deg > 3.0
        # the lift of a 4-7 deg trim keeps the hull high: 770-880 m, tether well clear of the ground
        assert 760.0 < r.height < 890.0 and r.anchor_angle_deg > 30.0


def test_note_trim_preset_reproduces_the_published_means(preset_study):
    rows = preset_study.rows
    assert [r.wind_speed for r in rows] == list(cal.NOTE_WINDS)
    for r in rows:
        # tuned to within 5 % of the mean of the note's two rows, at trims below 1 deg
        assert not r.failure and abs(r.residual) < 0.05, r
        assert -1.0 < r.theta_deg < 1.0
        assert r.residual_percent == pytest.approx(PRESET_RESIDUALS[r.wind_speed], abs=ROUNDING), r
        # solve_trim refuses a tether that runs below the anchor: every row is a flying state
        assert r.anchor_angle_deg > 0.0
    assert preset_study.zero_wind_pitch_deg == pytest.approx(3.14, abs=0.005)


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
