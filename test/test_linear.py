"""The linearised coupled step: its transfer function and the spectral prediction of turbulence statistics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tether_sim.hull import HullModel, trim
from tether_sim.linear import linearise, spectral_tension
from tether_sim.params import load_params, with_overrides
from tether_sim.studies import run_turbulence


def test_spectral_std_predicts_the_time_domain_run() -> None:
    """sum |H|^2 S df on the run's harmonic grid gives the std of a nonlinear turbulence run.

    Default geometry, 17.5 m/s (stable trim), sigma_w 0.3 m/s, 600 s, gusts on the tether's nodes
    (the default). What separates the two numbers: the response's nonlinearity (gust angles of a
    few hundredths of a radian), the run's start from trim instead of on the periodic response, and
    the linear interpolation of the synthesised gust samples; together measured at 0.1 % here. The
    bound, 1 %, sits well under the smallest modelled effect the estimate must carry: the gust load
    on the tether's nodes, which raises the std by about 5 % at this wind (asserted below: the
    hull-only estimate must miss the run by more than 2.5 %). It also catches a factor error in the
    estimate's own spectral sum (per Hz against per rad/s: 2 pi; the harmonic spacing) or a Veers
    amplitude that does not carry S d_omega (the simulated intensity must equal the estimate's). The
    spectrum itself, shared by both sides, is checked against its definition in test_wind.py.
    """
    params = load_params(
        overrides={"wind.speed": 17.5, "turbulence.sigma": 0.3, "turbulence.duration": 600.0, "turbulence.seed": 5}
    )
    estimate = spectral_tension(params)
    run = run_turbulence(params).summary
    assert run["gust_sigma_simulated_mps"] == pytest.approx(estimate.gust_sigma_mps, rel=1e-9)
    assert run["tension_top_std_N"] == pytest.approx(estimate.tension_top_std_N, rel=0.01)
    assert run["tension_ground_std_N"] == pytest.approx(estimate.tension_ground_std_N, rel=0.01)
    assert run["tension_top_mean_N"] == pytest.approx(estimate.tension_top_N, rel=0.01)
    hull_only = spectral_tension(with_overrides(params, {"wind.gusts_on_tether": False}))
    assert abs(hull_only.tension_top_std_N / run["tension_top_std_N"] - 1.0) > 0.025


@pytest.mark.parametrize("config", ["kari_32m.yaml", "kari_32m_note_trim.yaml"])
def test_zero_frequency_gain_is_the_hull_retrimmed_in_a_tilted_wind(config: str) -> None:
    """H(0) is the quasi-static answer: the hull alone re-trimmed in the steady wind (U, w), |F| its tension.

    The oracle uses only the hull's force and moment balance (hull.trim with a vertical wind), no
    time stepping and no tether: at zero frequency the tether just carries the hull's resultant to
    wherever the hull settles. Fixed density, so that settling (the tether stretches and swings;
    measured: 1.2 % of the gain at 12.5 m/s with the ISA density for the default) does not change
    the air; gusts on the hull only. Both sides are then exact for the same equations; what is left
    is differencing error (relative steps 1e-6 of the state, 1e-4 m/s and 1e-3 m/s of gust, against
    a state converged to ~1e-12): measured 3e-6 (default) and 4.5e-5 (preset); the bound, 5e-4, is
    ten times the larger and far below any physical term (the pitch's share alone is 20-30 %).
    """
    path = Path(__file__).resolve().parent.parent / "config" / config
    params = load_params(
        path, {"wind.speed": 12.5, "wind.gusts_on_tether": False, "atmosphere.model": "fixed", "tether.nodes": 21}
    )
    lin = linearise(params)
    gain = lin.response([0.0])[0]
    assert abs(gain.imag) < 1e-9 * abs(gain.real)
    model = HullModel.from_params(params)
    rho, wind = lin.trim.density_at_hull, lin.trim.wind_speed_at_hull
    dw = 1e-3
    up, down = (trim(model, wind, rho, vertical_wind=w) for w in (dw, -dw))
    assert up.success and down.success
    retrim = (up.tension - down.tension) / (2.0 * dw)
    assert gain.real == pytest.approx(retrim, rel=5e-4)
    # the hull weathervanes: it pitches nose-down into an up-gust (by 70 % / 81 % of the wind's tilt,
    # default / preset), but by less than the tilt, so the angle of attack still rises and the tether
    # pulls harder
    assert -dw / wind < up.theta - lin.trim.pitch < 0.0 and up.alpha > lin.trim.alpha and retrim > 0.0


def test_transfer_function_equals_the_direct_solve(monkeypatch: pytest.MonkeyPatch) -> None:
    """The modal evaluation of H equals c (E I - A)^{-1} sum_i (B_old + E B_new) e^{-i omega tau} (to 1e-8).

    Also the fallback for a badly conditioned eigenbasis (forced here), which solves per frequency.
    """
    lin = linearise(load_params(overrides={"wind.speed": 12.5, "tether.nodes": 11}))
    n = lin.transition.shape[0]
    frequencies = np.array([0.0, 0.003, 0.07, 0.45, 1.3])
    modal = lin.response(frequencies)
    monkeypatch.setattr("tether_sim.linear.MAX_MODAL_CONDITION", 0.0)
    solved = lin.response(frequencies)
    assert np.max(np.abs(solved - modal)) <= 1e-8 * np.max(np.abs(modal))
    for f, h in zip(frequencies, modal, strict=True):
        shift = np.exp(2j * math.pi * f * lin.dt)
        forcing = (lin.gust_old + shift * lin.gust_new) @ np.exp(-2j * math.pi * f * lin.delays_s)
        direct = lin.outputs["tension_top"] @ np.linalg.solve(shift * np.eye(n) - lin.transition, forcing)
        assert abs(h - direct) <= 1e-8 * abs(direct)
    # node inputs are delayed by their downwind distance from the hull, over the mean wind
    assert lin.delays_s[0] == 0.0 and lin.delays_s[1] < 0.0  # the anchor is upwind of the hull
    assert lin.delays_s.size == 1 + 11


def test_unstable_trim_has_no_spectral_estimate() -> None:
    """Default geometry at 27.5 m/s with the note's static aerodynamics alone (``aero.rate_terms: none``):
    the trim is dynamically unstable (docs/results.md); the estimate says so."""
    params = load_params(overrides={"wind.speed": 27.5, "turbulence.duration": 600.0, "aero.rate_terms": "none"})
    with pytest.raises(ValueError, match="dynamically unstable"):
        spectral_tension(params)


def test_longitudinal_turbulence_is_refused() -> None:
    params = load_params(overrides={"turbulence.longitudinal": True})
    with pytest.raises(ValueError, match="vertical turbulence only"):
        spectral_tension(params)
