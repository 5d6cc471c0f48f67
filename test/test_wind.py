"""Tests of tether_sim.wind: mean wind, one-cosine gust, von Karman turbulence by Veers' method.

Every tolerance is derived in a comment next to it (round-off, quadrature error, chi-square
quantiles of a spectral estimate, interpolation bounds); none was adjusted to make a test pass.
The reference spectra below are typed again from docs/model.md §3, independently of the module, so a
wrong formula in the module cannot agree with itself.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import integrate, signal, special, stats

from tether_sim import wind
from tether_sim.params import ParameterError, load_params, parameter_spec, with_overrides

EPS = np.finfo(float).eps

# ---------------------------------------------------------------------------------------------
# Reference formulas, written from docs/model.md §3 (not imported from the module under test)
# ---------------------------------------------------------------------------------------------


def reference_vertical_spectrum(omega_spatial, sigma, scale):
    """Phi_w(Omega) = sigma^2 (L/pi) [1 + 8/3 (1.339 L Omega)^2] / [1 + (1.339 L Omega)^2]^(11/6)."""
    x2 = (1.339 * scale * np.asarray(omega_spatial, dtype=float)) ** 2
    return sigma**2 * scale / np.pi * (1.0 + 8.0 / 3.0 * x2) / (1.0 + x2) ** (11.0 / 6.0)


def reference_longitudinal_spectrum(omega_spatial, sigma, scale):
    """Phi_u(Omega) = sigma^2 (2L/pi) / [1 + (1.339 L Omega)^2]^(5/6) (MIL-HDBK-1797)."""
    x2 = (1.339 * scale * np.asarray(omega_spatial, dtype=float)) ** 2
    return sigma**2 * 2.0 * scale / np.pi / (1.0 + x2) ** (5.0 / 6.0)


REFERENCE_SPECTRA = {"vertical": reference_vertical_spectrum, "longitudinal": reference_longitudinal_spectrum}


def reference_temporal_per_hertz(component, frequency_hz, sigma, scale, speed):
    """One-sided S_f(f) = 2 pi S(omega = 2 pi f), S(omega) = Phi(omega / U) / U: (m/s)^2 per Hz."""
    omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=float)
    return 2.0 * np.pi * REFERENCE_SPECTRA[component](omega / speed, sigma, scale) / speed


def closed_form_variance(component, sigma):
    """Integral of the reference spectrum over Omega in (0, inf), by Beta functions (a = 1.339 L).

    int_0^inf (1 + x^2)^-p dx = B(1/2, p - 1/2) / 2 and int_0^inf x^2 (1 + x^2)^-p dx = B(3/2, p - 3/2) / 2.
    """
    if component == "vertical":
        shape_integral = 0.5 * special.beta(0.5, 4.0 / 3.0) + (8.0 / 3.0) * 0.5 * special.beta(1.5, 1.0 / 3.0)
        return sigma**2 / (np.pi * 1.339) * shape_integral
    return sigma**2 * 2.0 / (np.pi * 1.339) * 0.5 * special.beta(0.5, 1.0 / 3.0)


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module")
def default_turbulence(params):
    """The shipped case: sigma 0.9 m/s, L 762 m, U 20 m/s, T 3600 s, band (0, 1] Hz, both components."""
    tree = with_overrides(params, {"turbulence.longitudinal": True})
    return wind.FrozenTurbulence.from_params(tree.turbulence, tree.wind.speed, reference_x=300.0)


# ---------------------------------------------------------------------------------------------
# Spectra: normalisation
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("component", ["vertical", "longitudinal"])
def test_spectrum_matches_model_formula(component):
    # Same formula, same operations up to reordering: a few ulp. 1e-14 relative is ~50 ulp.
    omega_spatial = np.geomspace(1e-7, 10.0, 60)
    got = wind.VonKarmanSpectrum(component, 1.3, 550.0).spatial(omega_spatial)
    np.testing.assert_allclose(got, REFERENCE_SPECTRA[component](omega_spatial, 1.3, 550.0), rtol=1e-14, atol=0)


@pytest.mark.parametrize("component", ["vertical", "longitudinal"])
def test_spectrum_integrates_to_sigma_squared(component):
    sigma, scale, speed = 0.9, 762.0, 20.0
    spectrum = wind.VonKarmanSpectrum(component, sigma, scale)
    # Split at Omega = 1/L, the knee, so each quad piece is smooth; the tail decays as Omega^(-5/3).
    knee = 1.0 / scale
    pieces = [
        integrate.quad(spectrum.spatial, 0.0, knee, epsabs=0.0, epsrel=1e-13, limit=200),
        integrate.quad(spectrum.spatial, knee, np.inf, epsabs=0.0, epsrel=1e-13, limit=200),
    ]
    variance = sum(value for value, _ in pieces)
    quadrature_error = sum(error for _, error in pieces)
    assert quadrature_error < 1e-12 * sigma**2

    # 1) The quadrature equals the Beta-function closed form (1e-10: 100x quad's own error estimate).
    exact = closed_form_variance(component, sigma)
    assert variance == pytest.approx(exact, rel=1e-10, abs=0)
    # 2) The closed form is sigma^2 c / 1.339 with c = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) for both
    #    components (Gamma(11/6) = 5/6 Gamma(5/6)): the forms are normalised, up to the rounding of c.
    c = math.gamma(1.0 / 3.0) / (math.sqrt(math.pi) * math.gamma(5.0 / 6.0))
    assert exact / sigma**2 == pytest.approx(c / 1.339, rel=1e-13)
    assert wind.EXACT_VON_KARMAN_CONSTANT == pytest.approx(c, rel=1e-15)
    # 3) Four printed digits: |c - 1.339| <= 5e-4, so |variance/sigma^2 - 1| <= 5e-4/1.339 = 3.7e-4 a priori.
    #    (It is 1.1e-5.) A factor 2 in the prefactor (2L/pi vs L/pi) or in the scale (2.678 L) fails.
    assert abs(variance / sigma**2 - 1.0) <= 5e-4 / 1.339

    # The temporal forms carry the same variance: S(omega) = Phi(omega/U)/U is a change of variables,
    # and S_f(f) = 2 pi S(2 pi f) another. Same quadrature tolerance as above.
    for function, knee_t in [
        (lambda w: spectrum.temporal(w, speed), speed / scale),
        (lambda f: spectrum.temporal_per_hertz(f, speed), speed / (2.0 * np.pi * scale)),
    ]:
        low = integrate.quad(function, 0.0, knee_t, epsabs=0.0, epsrel=1e-13, limit=200)[0]
        high = integrate.quad(function, knee_t, np.inf, epsabs=0.0, epsrel=1e-13, limit=200)[0]
        assert low + high == pytest.approx(exact, rel=1e-10, abs=0)


# ---------------------------------------------------------------------------------------------
# Veers' series: variance, intensity, samples, interpolation
# ---------------------------------------------------------------------------------------------


def test_sample_variance_equals_discrete_target(default_turbulence, params):
    series = default_turbulence.vertical
    turbulence = params.turbulence
    speed = params.wind.speed

    # The reported intensity is the std of the samples of one period (population form).
    assert series.simulated_intensity == float(np.std(series.samples))

    # Harmonic grid: frequencies k/T with 0 < k < N/2 on N samples of one period are orthogonal, so by the
    # discrete Parseval identity mean(w_n^2) = sum_k A_k^2/2 exactly and mean(w_n) = 0 exactly (no k = 0).
    # What is left is round-off: the FFT's relative error is ~eps log2(N) ~ 4e-15 and the summation of N
    # squares adds ~eps log2(N); 1e-12 leaves a factor ~250. Dropping one harmonic anywhere in the band
    # changes the variance by >= A_kmax^2/2 / variance ~ 1e-7: it would fail.
    assert series.simulated_intensity**2 == pytest.approx(series.target_variance, rel=1e-12, abs=0)
    assert abs(np.mean(series.samples)) < 1e-12 * series.simulated_intensity

    # The target is the sum of S(omega_k) d_omega over the band's harmonics, k = 1 .. f_max T (f_min = 0),
    # computed here from the model's formula: same sum, different order of operations -> 1e-12.
    period = turbulence.duration
    harmonics = np.arange(1, round(turbulence.frequency_max * period) + 1)
    np.testing.assert_array_equal(series.harmonics, harmonics)
    d_omega = 2.0 * np.pi / period
    omega = harmonics * d_omega
    target = np.sum(REFERENCE_SPECTRA["vertical"](omega / speed, turbulence.sigma, turbulence.scale) / speed) * d_omega
    assert series.target_variance == pytest.approx(target, rel=1e-12)

    # The discrete sum is the midpoint rule for the integral of S over the cells [(k - 1/2), (k + 1/2)] d_omega;
    # its error is bounded by d_omega^2/8 * int |S''| d omega (Peano kernel of the midpoint rule, max (h/2)^2/2).
    # int |S''| = total variation of S', from S' on a fine log grid (its own error is < 1e-3 of it).
    lower, upper = (harmonics[0] - 0.5) * d_omega, (harmonics[-1] + 0.5) * d_omega
    grid = np.geomspace(lower, upper, 400_001)
    s_values = REFERENCE_SPECTRA["vertical"](grid / speed, turbulence.sigma, turbulence.scale) / speed
    slope = np.gradient(s_values, grid)
    midpoint_bound = d_omega**2 / 8.0 * np.sum(np.abs(np.diff(slope))) * 1.001
    assert abs(series.band_variance - series.target_variance) <= midpoint_bound
    assert series.band_edges_hz == pytest.approx((0.5 / period, (harmonics[-1] + 0.5) / period), rel=1e-14)


def test_samples_are_the_sum_of_cosines_and_interpolation_is_within_its_bound(default_turbulence):
    series = default_turbulence.vertical
    omega = series.angular_frequencies

    def direct_sum(times):
        return np.sum(series.amplitudes * np.cos(np.outer(times, omega) + series.phases), axis=1)

    # At the synthesis samples the FFT is the sum of cosines. Round-off of the direct sum: the argument
    # omega_k t (<= 2.3e4 rad) carries ~eps * 2.3e4 = 5e-12 rad, times sum A_k (~2 m/s): 1e-11; 1e-10 m/s.
    indices = np.arange(0, series.samples.size, 997)
    np.testing.assert_allclose(series.samples[indices], direct_sum(series.times[indices]), rtol=0, atol=1e-10)

    # Sample spacing: at most 1/(64 f_max), well below the Nyquist spacing 1/(2 f_max).
    assert series.sample_spacing <= 1.0 / (64 * 1.0)
    # Between samples: linear interpolation errs by at most h^2/8 max|w''| <= h^2/8 sum A_k omega_k^2.
    h = series.sample_spacing
    assert series.interpolation_error_bound == pytest.approx(h**2 / 8 * np.sum(series.amplitudes * omega**2))
    times = np.random.default_rng(11).uniform(-4000.0, 8000.0, 400)  # any sign, more than one period
    error = np.abs(series(times) - direct_sum(times))
    assert error.max() <= series.interpolation_error_bound + 1e-10
    # Periodicity: w(t + T) = w(t) up to the rounding of t mod T (~eps T = 1e-12 s) times |w'| (<= sum A omega).
    slope_bound = np.sum(series.amplitudes * omega)
    np.testing.assert_allclose(series(times + series.period), series(times), rtol=0, atol=1e-10 * slope_bound)


def _bin_degrees_of_freedom(expected, segments, correlation_by_lag):
    """Satterthwaite dof of a sum of Welch estimates P_j over one bin.

    Each P_j is a mean over ``segments`` disjoint segments: approximately chi-square with 2K dof,
    mean expected_j. Estimates m frequencies apart are correlated (same data, overlapping spectral
    windows), with squared-magnitude correlation correlation_by_lag[m] (exact for a locally flat Gaussian
    spectrum). Var(sum P) = 2/(2K) sum_ij E_i E_j rho_|i-j|; dof = 2 E[sum]^2 / Var(sum).
    """
    n = expected.size
    lags = np.abs(np.subtract.outer(np.arange(n), np.arange(n)))
    known = lags < correlation_by_lag.size
    rho = np.where(known, correlation_by_lag[np.where(known, lags, 0)], 0.0)
    return 2.0 * segments * expected.sum() ** 2 / (expected @ rho @ expected)


@pytest.mark.parametrize("component", ["vertical", "longitudinal"])
def test_welch_spectrum_follows_von_karman(params, component):
    # A 20-hour record (so 36 disjoint 2000 s segments) up to 0.6 Hz, both components from the params path.
    tree = with_overrides(
        params,
        {"turbulence.longitudinal": True, "turbulence.duration": 72_000.0, "turbulence.frequency_max": 0.6,
         "turbulence.seed": 20240607},
    )
    turbulence = wind.FrozenTurbulence.from_params(tree.turbulence, tree.wind.speed, reference_x=0.0)
    series = turbulence.vertical if component == "vertical" else turbulence.longitudinal
    sigma, scale = (
        (tree.turbulence.sigma, tree.turbulence.scale)
        if component == "vertical"
        else (tree.turbulence.longitudinal_sigma, tree.turbulence.longitudinal_scale)
    )
    # Every 16th sample: spacing 0.25 s, Nyquist 2 Hz > 0.6 Hz, so this subsampling aliases nothing.
    decimation = 16
    samples = series.samples[::decimation]
    rate = 1.0 / (series.sample_spacing * decimation)
    segment_seconds = 2000.0
    per_segment = round(segment_seconds * rate)
    segments = samples.size // per_segment
    assert segments == 36
    # Disjoint (noverlap = 0) Hann segments: the segment estimates are (nearly) independent; no detrending,
    # which would distort the lowest bins. One-sided density in (m/s)^2/Hz.
    frequency, estimate = signal.welch(
        samples, fs=rate, window="hann", nperseg=per_segment, noverlap=0, detrend=False, scaling="density"
    )
    expected = reference_temporal_per_hertz(component, frequency, sigma, scale, tree.wind.speed)

    # Correlation of the estimates of frequencies m bins apart, from the window itself:
    # |sum h^2 e^{-2 pi i m n/M}|^2 / (sum h^2)^2 -> 4/9 (m = 1), 1/36 (m = 2), 0 beyond, for Hann.
    window_squared = signal.get_window("hann", per_segment) ** 2
    n = np.arange(per_segment)
    correlation_by_lag = np.array(
        [abs(np.sum(window_squared * np.exp(-2j * np.pi * m * n / per_segment))) ** 2 / window_squared.sum() ** 2
         for m in range(4)]
    )
    assert correlation_by_lag[1] == pytest.approx(4.0 / 9.0) and correlation_by_lag[2] == pytest.approx(1.0 / 36.0)

    # Bias of a Hann-window estimate of a smooth spectrum: (1/2) S''/S times the window's second moment
    # mu2 = 1/(3 T_s^2) (from int w'^2 / int w^2 for w = sin^2(pi t/T_s)); S'' by central differences.
    def hann_bias(f):
        step = 1e-3 * f
        curvature = (
            reference_temporal_per_hertz(component, f + step, sigma, scale, tree.wind.speed)
            - 2.0 * reference_temporal_per_hertz(component, f, sigma, scale, tree.wind.speed)
            + reference_temporal_per_hertz(component, f - step, sigma, scale, tree.wind.speed)
        ) / step**2
        return 0.5 * np.abs(curvature) / reference_temporal_per_hertz(component, f, sigma, scale, tree.wind.speed) / (
            3.0 * segment_seconds**2
        )

    # 20 log-spaced bins over 0.005-0.5 Hz (>= 3 Welch frequencies each). Family-wise false-alarm
    # probability 1e-3, split over the bins (Bonferroni): each bin two-sided at 5e-5. The series has
    # fixed amplitudes and random phases; each segment's DFT sums ~140 random-phase lines (36 per bin,
    # over the Hann main lobe), close to Gaussian, and without the Rayleigh scatter of amplitudes the
    # chi-square bound is conservative.
    edges = np.geomspace(0.005, 0.5, 21)
    per_bin_alpha = 1e-3 / (edges.size - 1)
    for low, high in itertools.pairwise(edges):
        in_bin = (frequency >= low) & (frequency < high)
        assert in_bin.sum() >= 3
        dof = _bin_degrees_of_freedom(expected[in_bin], segments, correlation_by_lag)
        ratio = estimate[in_bin].sum() / expected[in_bin].sum()
        bias = hann_bias(frequency[in_bin]).max()
        lower = stats.chi2.ppf(per_bin_alpha / 2.0, dof) / dof * (1.0 - bias)
        upper = stats.chi2.ppf(1.0 - per_bin_alpha / 2.0, dof) / dof * (1.0 + bias)
        assert lower <= ratio <= upper, f"{component} {low:.4f}-{high:.4f} Hz: ratio {ratio:.3f}, dof {dof:.0f}"


# ---------------------------------------------------------------------------------------------
# Phases, reproducibility
# ---------------------------------------------------------------------------------------------


def test_phases_are_uniform_and_the_two_streams_independent(params):
    # The generator is tested over a fixed set of 100 seeds, not on one draw: a single KS test at
    # significance 0.01 rejects a correct generator for 1 seed in 100 by construction (the shipped seed 1
    # happens to give p = 3.2e-4 for its along-wind stream, a 1-in-3000 draw; its vertical stream p = 0.94).
    tree = with_overrides(params, {"turbulence.longitudinal": True})
    first_level_p, scaled_correlations = [], []
    for seed in range(100):
        turbulence = with_overrides(tree, {"turbulence.seed": seed}).turbulence
        field = wind.FrozenTurbulence.from_params(turbulence, 20.0, 0.0)
        vertical, longitudinal = field.vertical.phases, field.longitudinal.phases
        for phases in (vertical, longitudinal):
            assert phases.size == 3600
            assert np.all(phases > -np.pi) and np.all(phases <= np.pi)
            first_level_p.append(stats.kstest(phases, "uniform", args=(-np.pi, 2.0 * np.pi)).pvalue)
        # For independent uniform phases the sample correlation is ~N(0, 1/n): sqrt(n) r ~ N(0, 1).
        scaled_correlations.append(math.sqrt(vertical.size) * np.corrcoef(vertical, longitudinal)[0, 1])
    first_level_p = np.array(first_level_p)
    # Uniform phases make each KS p-value uniform on (0, 1): test the 200 p-values for uniformity (KS,
    # significance 0.001). With 3600 phases per draw a CDF deviation of 0.03 (e.g. phases normal with sd
    # pi/2: D ~ 0.09) drives every p-value to ~0 and fails this at once.
    assert stats.kstest(first_level_p, "uniform").pvalue > 1e-3
    # Rejections at 0.01 follow Binomial(200, 0.01): at most 8 with probability > 0.999.
    assert np.sum(first_level_p < 0.01) <= stats.binom.ppf(0.999, 200, 0.01)
    # Independent streams: the 100 scaled correlations are standard normal (KS, 0.001); the same stream
    # for both components would give sqrt(3600) * 1 = 60 every time.
    assert stats.kstest(scaled_correlations, "norm").pvalue > 1e-3
    assert max(abs(c) for c in scaled_correlations) < 4.5  # P(|N(0,1)| > 4.5) * 100 = 7e-4


def test_phase_of_a_harmonic_depends_only_on_seed_and_harmonic():
    spectrum = wind.VonKarmanSpectrum("vertical", 0.9, 762.0)
    narrow = wind.synthesize_veers(spectrum, 20.0, 600.0, 0.0, 0.5, np.random.default_rng(3))
    wide = wind.synthesize_veers(spectrum, 20.0, 600.0, 0.0, 1.0, np.random.default_rng(3))
    high = wind.synthesize_veers(spectrum, 20.0, 600.0, 0.1, 1.0, np.random.default_rng(3))
    np.testing.assert_array_equal(wide.phases[: narrow.phases.size], narrow.phases)
    np.testing.assert_array_equal(wide.phases[wide.harmonics >= 60], high.phases)


def test_same_seed_is_bit_identical_and_another_seed_differs(params):
    tree = with_overrides(params, {"turbulence.longitudinal": True, "turbulence.duration": 600.0})
    first = wind.FrozenTurbulence.from_params(tree.turbulence, 20.0, 0.0)
    again = wind.FrozenTurbulence.from_params(tree.turbulence, 20.0, 0.0)
    other_tree = with_overrides(tree, {"turbulence.seed": tree.turbulence.seed + 1})
    other = wind.FrozenTurbulence.from_params(other_tree.turbulence, 20.0, 0.0)
    for name in ("vertical", "longitudinal"):
        np.testing.assert_array_equal(getattr(first, name).samples, getattr(again, name).samples)
        # Two independent series of std ~0.85 m/s: the difference of one sample exceeds 0.1 sigma with
        # probability ~0.93; for all 38 400 samples to stay below it is impossible in practice.
        difference = np.abs(getattr(first, name).samples - getattr(other, name).samples)
        assert difference.max() > 0.1 * tree.turbulence.sigma


# ---------------------------------------------------------------------------------------------
# Frozen convection of the turbulence
# ---------------------------------------------------------------------------------------------


def test_turbulence_is_a_frozen_pattern_carried_at_the_mean_wind(default_turbulence):
    field = default_turbulence
    speed, x0 = field.convection_speed, field.reference_x
    times = np.linspace(0.0, 200.0, 801)
    at_hull = np.array([field.vertical_velocity(x0, t) for t in times])
    # The hull's reference position sees the series itself (same retarded time: bit-identical).
    np.testing.assert_array_equal(at_hull, field.vertical(times))
    # A point dx downwind sees it dx/U later; the anchor (x = 0) x0/U earlier. The retarded times agree
    # to ~eps * 200 s = 5e-14 s; times |w'| <= sum A_k omega_k that is < 1e-12 m/s; 1e-9 m/s is generous.
    slope_bound = np.sum(field.vertical.amplitudes * field.vertical.angular_frequencies)
    tolerance = 1e-12 * slope_bound + 1e-12
    for dx in (150.0, -x0):
        later = np.array([field.vertical_velocity(x0 + dx, t + dx / speed) for t in times])
        np.testing.assert_allclose(later, at_hull, rtol=0, atol=max(tolerance, 1e-9))
    along = np.array([field.longitudinal_velocity(x0 + 150.0, t + 150.0 / speed) for t in times])
    np.testing.assert_allclose(along, field.longitudinal(times), rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------------------------
# One-cosine gust
# ---------------------------------------------------------------------------------------------

U_WIND, H_GUST, U_DE, T0, X0 = 20.0, 131.2, 4.11, 5.0, 300.0  # the note's reference case


@pytest.fixture
def gust():
    return wind.OneCosineGust(peak_speed=U_DE, length=H_GUST, onset_time=T0, reference_x=X0, convection_speed=U_WIND)


def _support(times, values):
    """First and last time at which the gust is non-zero."""
    nonzero = np.flatnonzero(values > 0.0)
    return times[nonzero[0]], times[nonzero[-1]]


def test_gust_passes_a_fixed_point_in_h_over_u(gust):
    times = np.arange(0.0, 20.0, 1e-3)
    values = np.array([gust.vertical(X0, t) for t in times])
    start, end = _support(times, values)
    # W > 0 on the open interval (t0, t0 + H/U); sampled every 1e-3 s, the first non-zero sample lies in
    # (t0, t0 + 1e-3] and the measured support is short of H/U by less than two samples (plus the
    # ~1e-12 s rounding of np.arange).
    assert T0 < start <= T0 + 1e-3 + 1e-9
    assert H_GUST / U_WIND - 2e-3 < end - start <= H_GUST / U_WIND
    assert gust.passage_time == pytest.approx(H_GUST / U_WIND, rel=1e-15)
    # Shape (Eq. 24) at the hull: U_de/2 (1 - cos(2 pi U (t - t0)/H)); s carries round-off ~eps*U*t ~ 1e-13 m,
    # i.e. 1e-14 m/s in W: 1e-12 m/s.
    tau = np.clip((times - T0) * U_WIND / H_GUST, 0.0, 1.0)
    np.testing.assert_allclose(values, 0.5 * U_DE * (1.0 - np.cos(2.0 * np.pi * tau)), rtol=0, atol=1e-12)


def test_gust_peak_is_u_de_at_mid_gust(gust):
    mid = T0 + 0.5 * H_GUST / U_WIND
    # At s = H/2 the cosine is -1: W = U_de to round-off (s within ~1e-13 m of H/2).
    assert float(gust.vertical(X0, mid)) == pytest.approx(U_DE, rel=1e-13)
    times = np.linspace(T0, T0 + H_GUST / U_WIND, 10_001)
    values = np.array([gust.vertical(X0, t) for t in times])
    assert values.max() <= U_DE * (1.0 + 1e-15)
    assert times[np.argmax(values)] == pytest.approx(mid, abs=times[1] - times[0])
    np.testing.assert_allclose(gust.penetration([X0], mid), [0.5 * H_GUST], rtol=1e-14)


def test_gust_is_penetrated_at_u_minus_xdot_by_a_point_moving_downwind(gust):
    xdot = 5.0  # m/s downwind, starting at x0 at t0
    times = np.arange(0.0, 25.0, 1e-3)
    values = np.array([gust.vertical(X0 + xdot * (t - T0), t) for t in times])
    start, end = _support(times, values)
    # Support within two samples of H/(U - xdot) = 8.75 s (as above); the fixed-point H/U = 6.56 s is 2.2 s off.
    assert H_GUST / (U_WIND - xdot) - 2e-3 < end - start <= H_GUST / (U_WIND - xdot)
    tau = np.clip((times - T0) * (U_WIND - xdot) / H_GUST, 0.0, 1.0)
    np.testing.assert_allclose(values, 0.5 * U_DE * (1.0 - np.cos(2.0 * np.pi * tau)), rtol=0, atol=1e-12)


def test_gust_is_a_frozen_pattern_seen_later_downwind(gust):
    times = np.linspace(0.0, 30.0, 3001)
    at_hull = np.array([gust.vertical(X0, t) for t in times])
    for dx in (50.0, 400.0, -X0):  # further downwind, and the anchor (x = 0) upwind of the hull
        later = np.array([gust.vertical(X0 + dx, t + dx / U_WIND) for t in times])
        # s differs by rounding only (~eps * 400 m): W within 1e-12 m/s.
        np.testing.assert_allclose(later, at_hull, rtol=0, atol=1e-12)
    # All tether nodes at once (vectorised): the front is at x0 + U (t - t0).
    nodes = np.linspace(0.0, X0, 51)
    t = T0 + 3.0
    np.testing.assert_allclose(
        gust.vertical(nodes, t), wind.one_cosine_profile(U_WIND * (t - T0) - (nodes - X0), U_DE, H_GUST), atol=1e-15
    )


@pytest.mark.parametrize("speed", [0.0, -3.0, float("nan")])
def test_gust_needs_a_positive_mean_wind(speed):
    with pytest.raises(ValueError, match=r"U = (0\.0|-3\.0|nan)"):
        wind.OneCosineGust(U_DE, H_GUST, T0, X0, convection_speed=speed)


# ---------------------------------------------------------------------------------------------
# Mean wind, the WindField, the tether switch
# ---------------------------------------------------------------------------------------------


def test_mean_wind_uniform_and_power_law():
    uniform = wind.MeanWind(speed=20.0)
    np.testing.assert_array_equal(uniform.speed_at([-5.0, 0.0, 900.0]), [20.0, 20.0, 20.0])
    law = wind.MeanWind(speed=20.0, profile="power_law", exponent=0.14, reference_height=500.0, minimum_height=1.0)
    # U(z) = U (z/z_ref)^a; at the anchor and below, the clip height 1 m: U (1/500)^0.14 = 8.41 m/s.
    got = law.speed_at(np.array([[1000.0, 500.0], [0.0, -20.0]]))
    expected = np.array([[20.0 * 2.0**0.14, 20.0], [20.0 * (1.0 / 500.0) ** 0.14] * 2])
    np.testing.assert_allclose(got, expected, rtol=1e-15)
    assert np.all(np.isfinite(got)) and got.shape == (2, 2)


def test_wind_field_from_params_kinds_and_tether_switch(params):
    x0 = 300.0
    nodes_x, nodes_z = np.linspace(0.0, x0, 11), np.linspace(0.0, 900.0, 11)
    calm = wind.WindField.from_params(params, hull_x0=x0, kind="steady")
    wx, wz = calm.velocity(nodes_x, nodes_z, 12.0)
    np.testing.assert_array_equal(wx, np.full(11, params.wind.speed))
    np.testing.assert_array_equal(wz, np.zeros(11))
    np.testing.assert_array_equal(calm.vertical_gust_at_reference([0.0, 10.0]), [0.0, 0.0])

    gusty = wind.WindField.from_params(params, hull_x0=x0, kind="gust")
    mid = params.gust.start + 0.5 * params.gust.length / params.wind.speed
    # gust_w_mps at the hull reference point: U_de at mid-gust (round-off as above).
    assert float(gusty.vertical_gust_at_reference(mid)) == pytest.approx(params.gust.speed, rel=1e-13)
    wx, wz = gusty.velocity(x0, 700.0, mid)
    assert (float(wx), float(wz)) == pytest.approx((params.wind.speed, params.gust.speed), rel=1e-13)
    # The anchor anemometer (x = 0) saw that x0/U = 15 s earlier.
    assert float(gusty.velocity(0.0, 0.0, mid - x0 / params.wind.speed)[1]) == pytest.approx(params.gust.speed)

    # Switch on (the default): the tether sees the gust; off: the mean wind only.
    assert params.wind.gusts_on_tether is True
    on = gusty.velocity_on_tether(nodes_x, nodes_z, mid)
    np.testing.assert_array_equal(on[1], gusty.velocity(nodes_x, nodes_z, mid)[1])
    assert on[1][-1] > 0.0
    off_field = wind.WindField.from_params(with_overrides(params, {"wind.gusts_on_tether": False}), x0, "gust")
    off = off_field.velocity_on_tether(nodes_x, nodes_z, mid)
    np.testing.assert_array_equal(off[0], np.full(11, params.wind.speed))
    np.testing.assert_array_equal(off[1], np.zeros(11))
    assert float(off_field.velocity(x0, 900.0, mid)[1]) == pytest.approx(params.gust.speed)  # hull still sees it

    turbulent = wind.WindField.from_params(params, hull_x0=x0, kind="turbulence")
    assert turbulent.turbulence.longitudinal is None  # the shipped default: vertical only
    times = np.linspace(0.0, 100.0, 7)
    np.testing.assert_array_equal(turbulent.vertical_gust_at_reference(times), turbulent.turbulence.vertical(times))
    # Shipped band 1/3600-1 Hz at 20 m/s: 96.9% of 0.9^2, intensity 0.88599 m/s (exact discrete sum, see
    # above); the tolerance is the rounding of the three quoted digits.
    assert turbulent.turbulence.vertical.simulated_intensity == pytest.approx(0.886, abs=5e-4)


def test_longitudinal_turbulence_adds_to_wx(params):
    tree = with_overrides(params, {"turbulence.longitudinal": True, "turbulence.duration": 600.0})
    field = wind.WindField.from_params(tree, hull_x0=300.0, kind="turbulence")
    x = np.array([0.0, 150.0, 300.0])
    wx, wz = field.velocity(x, np.array([0.0, 450.0, 900.0]), 42.0)
    retarded = 42.0 - (x - 300.0) / tree.wind.speed
    np.testing.assert_array_equal(wx, tree.wind.speed + field.turbulence.longitudinal(retarded))
    np.testing.assert_array_equal(wz, field.turbulence.vertical(retarded))


def test_power_law_convects_at_the_hull_height(params):
    tree = with_overrides(params, {"wind.profile": "power_law"})
    field = wind.WindField.from_params(tree, hull_x0=300.0, kind="gust", hull_z0=900.0)
    expected_speed = tree.wind.speed * (900.0 / tree.wind.profile_reference_height) ** tree.wind.profile_exponent
    assert field.gust.convection_speed == pytest.approx(expected_speed, rel=1e-15)
    wx, _ = field.velocity(0.0, 0.0, 0.0)
    assert np.isfinite(wx) and wx > 0.0


def test_no_nan_at_the_edges_of_the_accepted_range(params):
    tree = with_overrides(params, {"wind.profile": "power_law", "turbulence.longitudinal": True,
                                   "turbulence.duration": 300.0})
    x = np.array([-1e7, 0.0, 1e7])
    z = np.array([-1e7, 0.0, 1e7])
    for kind in ("steady", "gust", "turbulence"):
        field = wind.WindField.from_params(tree, hull_x0=300.0, kind=kind)
        for t in (-1e9, 0.0, 1e9):
            for values in (*field.velocity(x, z, t), *field.velocity_on_tether(x, z, t)):
                assert np.all(np.isfinite(values))


# ---------------------------------------------------------------------------------------------
# Recorded wind
# ---------------------------------------------------------------------------------------------


def test_recorded_wind_is_convected_interpolated_and_held():
    time = np.array([0.0, 10.0, 20.0, 30.0])
    wx = np.array([18.0, 22.0, 20.0, 20.0])
    wz = np.array([0.0, 2.0, -1.0, 0.0])
    record = wind.RecordedWind(time, wx, wz, measured_at_x=0.0, convection_speed=20.0, reference_x=300.0)
    # At the anemometer: linear interpolation between samples (exact for these binary-friendly numbers).
    wx0, wz0 = record.velocity(0.0, 0.0, 15.0)
    assert (float(wx0), float(wz0)) == (21.0, 0.5)
    # 300 m downwind the same air arrives 15 s later; the z coordinate plays no part.
    wx1, wz1 = record.velocity([300.0, 300.0], [10.0, 800.0], 30.0)
    np.testing.assert_array_equal(wx1, [21.0, 21.0])
    np.testing.assert_array_equal(wz1, [0.5, 0.5])
    # Before the start and after the end the end samples hold.
    assert tuple(map(float, record.velocity(0.0, 0.0, -100.0))) == (18.0, 0.0)
    assert tuple(map(float, record.velocity(-600.0, 0.0, 0.0))) == (20.0, 0.0)  # air that passed at t = 30 s
    # Time-mean by the trapezoid rule: wx (20+21+20)*10/30 = 20.33.., wz (1 + 0.5 - 0.5)*10/30 = 1/3.
    assert record.mean_wind_x == pytest.approx(61.0 / 3.0, rel=1e-15)
    assert record.mean_wind_z == pytest.approx(1.0 / 3.0, rel=1e-15)
    # gust_w_mps at the hull (x = 300 m): W_z 15 s after the anemometer, minus the mean.
    assert float(record.vertical_gust_at_reference(25.0)) == pytest.approx(2.0 - 1.0 / 3.0, rel=1e-15)
    held = wind.RecordedWind(time, wx, wz, gusts_on_tether=False)
    assert held.convection_speed == pytest.approx(61.0 / 3.0)  # default: the record's mean W_x
    wx2, wz2 = held.velocity_on_tether(np.zeros(3), np.ones(3), 10.0)
    np.testing.assert_allclose(wx2, 61.0 / 3.0)
    np.testing.assert_allclose(wz2, 1.0 / 3.0)


# ---------------------------------------------------------------------------------------------
# Bad inputs: clear errors naming the value and the range
# ---------------------------------------------------------------------------------------------


def _field(kind="gust"):
    return wind.WindField.from_params(load_params(), hull_x0=300.0, kind=kind)


BAD_INPUTS = [
    (
        lambda: _field().velocity(np.array([0.0, np.nan]), np.zeros(2), 1.0),
        r"x = nan \(at index \(1,\)\): expected a number in \[-1e\+07, 1e\+07\] m$",
    ),
    (lambda: _field().velocity(0.0, np.inf, 1.0), r"z = inf: expected a number in \[-1e\+07, 1e\+07\] m$"),
    (lambda: _field().velocity(0.0, 0.0, float("nan")), r"t = nan: expected a number in \[-1e\+09, 1e\+09\] s$"),
    (lambda: _field().velocity(np.zeros(3), np.zeros(2), 0.0), r"shapes \(3,\) and \(2,\)"),
    (lambda: _field().vertical_gust_at_reference([0.0, np.inf]), r"t = inf"),
    (lambda: _field("gusty"), r"kind = 'gusty': expected one of 'steady', 'gust', 'turbulence'$"),
    (lambda: wind.WindField.from_params(load_params(), hull_x0=np.nan), r"hull_x0 = nan"),
    (
        lambda: wind.WindField.from_params(with_overrides(load_params(), {"wind.speed": 0.0}), 300.0, "gust"),
        r"discrete gust: convection speed U = 0\.0: expected a number in \[0\.001, 200\] m/s$",
    ),
    (
        lambda: wind.WindField.from_params(with_overrides(load_params(), {"wind.speed": 0.0}), 300.0, "turbulence"),
        r"frozen turbulence field: convection speed U = 0\.0: expected",
    ),
    (lambda: wind.harmonic_band(3600.0, 0.5, 0.1), r"frequency_max = 0\.1 Hz: expected a value above .*= 0\.5 Hz"),
    (lambda: wind.harmonic_band(10.0, 0.01, 0.05), r"band \[0\.01, 0\.05\] Hz holds no harmonic of 1/duration = 0\.1"),
    (lambda: wind.harmonic_band(1.0e6, 0.0, 100.0), r"duration \* turbulence.frequency_max = 100000000\.0: expected"),
    (lambda: wind.harmonic_band(-1.0, 0.0, 1.0), r"turbulence.duration = -1\.0: expected a number in \(0, 1e\+06\]$"),
    (lambda: wind.VonKarmanSpectrum("vertical", -0.5, 762.0), r"turbulence.sigma = -0\.5: expected .* \[0, 20\]$"),
    (lambda: wind.VonKarmanSpectrum("lateral", 0.5, 762.0), r"component = 'lateral'"),
    (lambda: wind.von_karman_vertical_spectrum([-1.0], 1.0, 762.0), r"Omega = -1\.0 rad/m"),
    (lambda: wind.one_cosine_profile([0.0], 4.0, 0.0), r"gust.length = 0\.0: expected a number in \(0, 100000\]$"),
    (lambda: wind.MeanWind(speed=-1.0), r"wind.speed = -1\.0: expected a number in \[0, 80\]$"),
    (lambda: wind.MeanWind(20.0, "power_law", exponent=2.0), r"profile_exponent = 2\.0: expected .*\[0, 1\]"),
    (lambda: wind.MeanWind(20.0, "log"), r"wind.profile = 'log'"),
    (lambda: wind.RecordedWind([0.0, 1.0, 1.0], [20.0] * 3, [0.0] * 3), r"time\[2\] = 1\.0 s after time\[1\] = 1\.0 s"),
    (lambda: wind.RecordedWind([0.0, 1.0], [20.0] * 3, [0.0] * 3), r"2, 3, 3 samples"),
    (lambda: wind.RecordedWind([0.0, 1.0], [20.0, 20.0], [0.0, np.nan]), r"wind_z = nan \(at index \(1,\)\)"),
    (lambda: wind.RecordedWind([0.0, 1.0], [-2.0, -2.0], [0.0, 0.0]), r"recorded wind: convection speed U = -2\.0: "),
    (
        lambda: wind.synthesize_veers(wind.VonKarmanSpectrum("vertical", 1.0, 762.0), 20.0, 60.0, 0.0, 1.0, 1),
        r"rng = 1: expected a numpy.random.Generator",
    ),
]


@pytest.mark.parametrize(("call", "message"), BAD_INPUTS)
def test_bad_inputs_raise_errors_that_name_the_value(call, message):
    with pytest.raises(ValueError, match=message):
        call()


# ---------------------------------------------------------------------------------------------
# One set of ranges: a parameter-backed value is checked by the table's spec of its key
# ---------------------------------------------------------------------------------------------

TABLE_BACKED = {
    "wind.speed": lambda v: wind.MeanWind(speed=v),
    "wind.profile_exponent": lambda v: wind.MeanWind(20.0, "power_law", exponent=v),
    "wind.profile_reference_height": lambda v: wind.MeanWind(20.0, "power_law", 0.14, reference_height=v),
    "wind.profile_minimum_height": lambda v: wind.MeanWind(20.0, "power_law", 0.14, 500.0, minimum_height=v),
    "gust.speed": lambda v: wind.OneCosineGust(v, H_GUST, T0, X0, U_WIND),
    "gust.length": lambda v: wind.OneCosineGust(U_DE, v, T0, X0, U_WIND),
    "turbulence.sigma": lambda v: wind.VonKarmanSpectrum("vertical", v, 762.0),
    "turbulence.scale": lambda v: wind.VonKarmanSpectrum("vertical", 0.9, v),
    "turbulence.longitudinal_sigma": lambda v: wind.VonKarmanSpectrum("longitudinal", v, 762.0),
    "turbulence.longitudinal_scale": lambda v: wind.VonKarmanSpectrum("longitudinal", 0.9, v),
    "turbulence.duration": lambda v: wind.harmonic_band(v, 0.0, 1.0e-3),
    "turbulence.frequency_min": lambda v: wind.harmonic_band(3600.0, v, 200.0),
    "turbulence.frequency_max": lambda v: wind.harmonic_band(3600.0, 0.0, v),
}


@pytest.mark.parametrize("key", sorted(TABLE_BACKED))
def test_wind_constructors_use_the_parameter_table_ranges(key):
    """Just outside each end of the table's range is refused with the table's own message; the ends are accepted."""
    spec = parameter_spec(key)
    build = TABLE_BACKED[key]
    for end, is_open, outward in ((spec.lo, spec.lo_open, -math.inf), (spec.hi, spec.hi_open, math.inf)):
        bad = end if is_open else math.nextafter(end, outward)
        with pytest.raises(ParameterError) as expected:
            spec.check(bad)
        with pytest.raises(ParameterError) as caught:
            build(bad)
        assert str(caught.value) == str(expected.value)
        if not is_open and key not in ("turbulence.frequency_min", "turbulence.frequency_max"):
            build(end)  # the band's ends collide with the other edge or the grid limit; the rest must pass


def test_gusts_on_tether_and_the_gust_profile_are_table_checked():
    with pytest.raises(ParameterError, match=r"^wind.gusts_on_tether = 1: expected true or false$"):
        wind.WindField(wind.MeanWind(20.0), 0.0, gusts_on_tether=1)
    with pytest.raises(ParameterError, match=r"^wind.gusts_on_tether = 'no': expected true or false$"):
        wind.RecordedWind([0.0, 1.0], [20.0, 20.0], [0.0, 0.0], gusts_on_tether="no")
    with pytest.raises(ParameterError, match=r"^gust.speed = 60.0: expected a number in \[-50, 50\]$"):
        wind.one_cosine_profile([0.0], 60.0, H_GUST)
    with pytest.raises(ParameterError, match=r"^turbulence.longitudinal_sigma = 25.0: expected a number in \[0, 20\]$"):
        wind.von_karman_longitudinal_spectrum([0.0], 25.0, 762.0)


def test_values_that_are_not_parameters_have_plausibility_limits():
    """Onset times, positions and record samples are not parameters: wider limits, and not a ParameterError."""
    late = wind.OneCosineGust(U_DE, H_GUST, 2.0e6, X0, U_WIND)  # a gust triggered after 23 days of real time
    assert late.vertical(X0, 2.0e6 + 0.5 * H_GUST / U_WIND)[()] == pytest.approx(U_DE)
    early = wind.OneCosineGust(U_DE, H_GUST, -30.0, X0, U_WIND)  # before t = 0 (a field referenced upstream)
    assert early.onset_time == -30.0
    for call, message in (
        (
            lambda: wind.OneCosineGust(U_DE, H_GUST, 2.0e9, X0, U_WIND),
            r"^onset_time = 2000000000\.0: expected a number in \[-1e\+09, 1e\+09\] s$",
        ),
        (lambda: wind.SteadyWind(250.0), r"^wind_x = 250\.0: expected a number in \[-200, 200\] m/s$"),
        (lambda: wind.StreamingWind(wind.MeanWind(20.0)).append(0.0, 20.0, -201.0), r"^wind_z = -201\.0: expected"),
        (lambda: wind.StreamingWind(wind.MeanWind(20.0), capacity=0), r"^capacity = 0: expected an integer in \[1,"),
        (lambda: wind.StreamingWind(20.0), r"^mean = 20\.0: expected a MeanWind$"),
    ):
        with pytest.raises(ValueError, match=message) as caught:
            call()
        assert not isinstance(caught.value, ParameterError)


def test_streaming_wind_is_built_by_composition():
    """StreamingWind holds its record; it is not a RecordedWind with the constructor skipped."""
    stream = wind.StreamingWind(wind.MeanWind(20.0), capacity=16)
    assert not isinstance(stream, wind.RecordedWind)
    assert isinstance(stream.record, wind.WindRecord)
    for k in range(40):
        assert stream.append(0.5 * k, 20.0 + 0.1 * k, 0.01 * k)
    np.testing.assert_array_equal(stream.time, stream.record.time)
    np.testing.assert_array_equal(stream.wind_x, 20.0 + 0.1 * np.arange(40))
    stream.discard_before(10.2)
    assert len(stream) == 20 and stream.time[0] == 10.0 and stream.latest_time == 19.5
