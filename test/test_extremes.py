"""The Gumbel fit behind the sweep's design load, against analytic oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from tether_sim.extremes import EULER_GAMMA, GumbelFit, fit_gumbel_mle, fit_gumbel_moments, gringorten_positions

LOCATION, SCALE = 5000.0, 300.0  # N: a plausible one-run maximum of the top tension and its spread


def test_quantile_and_mode_are_the_closed_forms() -> None:
    fit = GumbelFit(LOCATION, SCALE, "mle", 20)
    for p in (0.05, 1.0 / math.e, 0.5, 0.9, 0.99):
        x = fit.quantile(p)
        assert x == pytest.approx(LOCATION - SCALE * math.log(-math.log(p)), rel=1e-15)
        assert float(fit.cdf(x)) == pytest.approx(p, rel=1e-12)
        assert x == pytest.approx(stats.gumbel_r.ppf(p, LOCATION, SCALE), rel=1e-13)
    # the most probable maximum is the mode: F = 1/e there, and the density peaks there
    assert fit.most_probable == LOCATION == pytest.approx(fit.quantile(1.0 / math.e), rel=1e-15)
    grid = np.linspace(LOCATION - 3 * SCALE, LOCATION + 3 * SCALE, 6001)
    assert grid[np.argmax(stats.gumbel_r.pdf(grid, LOCATION, SCALE))] == pytest.approx(LOCATION, abs=SCALE * 1e-3)
    # the 90 % quantile is 2.2504 scales above the mode
    assert fit.quantile(0.9) - fit.most_probable == pytest.approx(2.250367 * SCALE, rel=1e-6)
    with pytest.raises(ValueError, match="probability"):
        fit.quantile(1.0)


@pytest.mark.parametrize("fitter", [fit_gumbel_mle, fit_gumbel_moments])
def test_fit_recovers_the_parameters_of_a_known_gumbel(fitter) -> None:
    """n = 400 draws of Gumbel(5000 N, 300 N) (fixed seed): each estimate within 4 of its asymptotic
    standard errors (for the maximum-likelihood fit 1.053 b / sqrt(n) for the location and
    0.780 b / sqrt(n) for the scale, i.e. 15.8 N and 11.7 N; for the moments 16.2 N and 15.7 N) of
    the truth, as is the 90 % quantile. (A false failure at 4 standard errors: 6e-5 per number.)"""
    n = 400
    sample = np.random.default_rng(20260815).gumbel(LOCATION, SCALE, size=n)
    fit = fitter(sample)
    truth = GumbelFit(LOCATION, SCALE, fit.method, n)  # standard errors at the true parameters
    var_a, var_b, _ = truth.covariance()
    assert abs(fit.location - LOCATION) < 4.0 * math.sqrt(var_a)
    assert abs(fit.scale - SCALE) < 4.0 * math.sqrt(var_b)
    assert abs(fit.quantile(0.9) - truth.quantile(0.9)) < 4.0 * truth.quantile_standard_error(0.9)
    if fit.method == "mle":
        assert math.sqrt(var_a) == pytest.approx(1.0529 * SCALE / math.sqrt(n), rel=1e-4)
        assert math.sqrt(var_b) == pytest.approx(0.7797 * SCALE / math.sqrt(n), rel=1e-4)


def test_mle_solves_the_likelihood_equations() -> None:
    """The maximum-likelihood fit zeroes both score equations, and agrees with scipy's optimiser."""
    x = np.random.default_rng(3).gumbel(LOCATION, SCALE, size=20)
    fit = fit_gumbel_mle(x)
    z = (x - fit.location) / fit.scale
    # d logL / d a = (n - sum e^{-z}) / b ;  d logL / d b = (-n + sum z - sum z e^{-z}) / b
    assert abs(len(x) - np.sum(np.exp(-z))) < 1e-9 * len(x)
    assert abs(-len(x) + np.sum(z) - np.sum(z * np.exp(-z))) < 1e-9 * len(x)
    loc, scale = stats.gumbel_r.fit(x)
    assert fit.location == pytest.approx(loc, rel=1e-9) and fit.scale == pytest.approx(scale, rel=1e-7)


def test_moments_fit_is_the_closed_form() -> None:
    x = np.array([5210.0, 4930.0, 5480.0, 5050.0, 5720.0, 5110.0])
    fit = fit_gumbel_moments(x)
    scale = math.sqrt(6.0) * np.std(x, ddof=1) / math.pi
    assert fit.scale == pytest.approx(scale, rel=1e-15)
    assert fit.location == pytest.approx(np.mean(x) - EULER_GAMMA * scale, rel=1e-15)


def test_standard_errors_describe_the_scatter_of_the_fits() -> None:
    """Over 600 samples of 40 maxima, the scatter of the estimates matches the asymptotic standard
    errors to within 15 % (the sampling error of a std from 600 values is 3 %; n = 40 adds a
    small-sample bias of a few per cent)."""
    rng = np.random.default_rng(11)
    n = 40
    for fitter in (fit_gumbel_mle, fit_gumbel_moments):
        fits = [fitter(rng.gumbel(LOCATION, SCALE, size=n)) for _ in range(600)]
        var_a, var_b, _ = GumbelFit(LOCATION, SCALE, fits[0].method, n).covariance()
        assert np.std([f.location for f in fits]) == pytest.approx(math.sqrt(var_a), rel=0.15)
        assert np.std([f.scale for f in fits]) == pytest.approx(math.sqrt(var_b), rel=0.15)
        p90 = GumbelFit(LOCATION, SCALE, fits[0].method, n).quantile_standard_error(0.9)
        assert np.std([f.quantile(0.9) for f in fits]) == pytest.approx(p90, rel=0.15)


def test_degenerate_samples_are_refused() -> None:
    for fitter in (fit_gumbel_mle, fit_gumbel_moments):
        with pytest.raises(ValueError, match="at least 2"):
            fitter([5000.0])
        with pytest.raises(ValueError, match="all equal"):
            fitter([5000.0, 5000.0, 5000.0])
        with pytest.raises(ValueError, match="finite"):
            fitter([5000.0, math.nan])


def test_gringorten_positions() -> None:
    p = gringorten_positions(10)
    assert p[0] == pytest.approx(0.56 / 10.12) and p[-1] == pytest.approx(9.56 / 10.12)
    assert np.all(np.diff(p) > 0.0)
