"""Von Karman turbulence: the spectra, the harmonic band and Veers' synthesis into a periodic series.

* :func:`von_karman_vertical_spectrum`, :func:`von_karman_longitudinal_spectrum`,
  :class:`VonKarmanSpectrum` -- one-sided spatial spectra in the MIL-HDBK-1797 form, ``1.339 L`` in
  both components, each integrating to ``sigma^2 (1 - 1.1e-5)``; in time ``S(omega) = Phi(omega/U)/U``
  (normalisation: docs/model.md §3.3).
* :func:`harmonic_band`, :func:`synthesize_veers`, :class:`TurbulenceSeries` -- Veers' sum of cosines
  on the harmonics ``k / T`` of the record length, synthesised by an inverse real FFT on a grid
  ``h <= 1 / (64 f_max)`` and interpolated linearly and periodically (grid, phases, interpolation
  error bound and simulated intensity: docs/model.md §3.4).

SI units: m/s, m, s, Hz, rad/m, rad/s. Intensities, scales and the band are checked by the table's
specs (``turbulence.*``); frequencies and convection speeds by :mod:`tether_sim.wind.limits`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import limits
from .kernel import _periodic_points, _pointwise

__all__ = [
    "EXACT_VON_KARMAN_CONSTANT",
    "MAX_SYNTHESIS_SAMPLES",
    "SAMPLES_PER_PERIOD_AT_F_MAX",
    "VON_KARMAN_CONSTANT",
    "TurbulenceSeries",
    "VonKarmanSpectrum",
    "harmonic_band",
    "synthesize_veers",
    "von_karman_longitudinal_spectrum",
    "von_karman_vertical_spectrum",
]

FloatArray = NDArray[np.float64]
Component = Literal["vertical", "longitudinal"]

VON_KARMAN_CONSTANT = 1.339
"""The printed MIL-HDBK-1797 constant multiplying the scale length (``1.339 L Omega``)."""

EXACT_VON_KARMAN_CONSTANT = math.gamma(1.0 / 3.0) / (math.sqrt(math.pi) * math.gamma(5.0 / 6.0))
"""``Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.338985...``: the value for which the spectra integrate to sigma^2."""

SAMPLES_PER_PERIOD_AT_F_MAX = 64
"""Synthesis samples per period of the band's highest frequency (sample spacing <= 1/(64 f_max))."""

MAX_SYNTHESIS_SAMPLES = 2**25
"""Largest synthesis grid (about 270 MB of float64): limits duration * frequency_max to 524 288."""

_PARAMETERS: dict[Component, tuple[str, str]] = {
    "vertical": ("turbulence.sigma", "turbulence.scale"),
    "longitudinal": ("turbulence.longitudinal_sigma", "turbulence.longitudinal_scale"),
}
"""The table keys of each component's intensity and scale: the ranges their values are checked by."""


def _one_sided(omega_spatial: FloatArray) -> None:
    """A one-sided spectrum is defined for Omega >= 0 (rad/m) only."""
    if (omega_spatial < 0.0).any():
        bad = float(omega_spatial[omega_spatial < 0.0].flat[0])
        raise ValueError(f"spatial frequency Omega = {bad!r} rad/m: a one-sided spectrum needs Omega >= 0")


def _spectrum_inputs(
    spatial_frequency: ArrayLike, sigma: float, scale: float, component: Component
) -> tuple[FloatArray, float, float]:
    """Checked Omega (rad/m, >= 0), and sigma and scale by the table's specs of ``component``."""
    omega_spatial = limits.array("spatial frequency Omega", spatial_frequency, limits.MAX_SPATIAL_FREQUENCY, "rad/m")
    _one_sided(omega_spatial)
    sigma_key, scale_key = _PARAMETERS[component]
    return omega_spatial, limits.parameter(sigma_key, sigma), limits.parameter(scale_key, scale)


def _vertical_spectrum(omega_spatial: FloatArray, sigma: float, scale: float) -> FloatArray:
    x2 = (VON_KARMAN_CONSTANT * scale * omega_spatial) ** 2
    return sigma**2 * (scale / np.pi) * (1.0 + (8.0 / 3.0) * x2) / (1.0 + x2) ** (11.0 / 6.0)


def _longitudinal_spectrum(omega_spatial: FloatArray, sigma: float, scale: float) -> FloatArray:
    x2 = (VON_KARMAN_CONSTANT * scale * omega_spatial) ** 2
    return sigma**2 * (2.0 * scale / np.pi) / (1.0 + x2) ** (5.0 / 6.0)


def von_karman_vertical_spectrum(spatial_frequency: ArrayLike, sigma: float, scale: float) -> FloatArray:
    """Vertical von Karman spectrum Phi_w(Omega), one-sided, (m/s)^2 per rad/m (MIL-HDBK-1797 form).

    ``sigma^2 (L/pi) [1 + 8/3 (1.339 L Omega)^2] / [1 + (1.339 L Omega)^2]^(11/6)``.

    ``spatial_frequency`` Omega (rad/m) >= 0, ``sigma`` (m/s, ``turbulence.sigma``), ``scale`` L (m,
    ``turbulence.scale``). Integrates to ``sigma^2 (1 - 1.1e-5)`` over ``Omega > 0`` (docs/model.md §3.3).
    """
    return _vertical_spectrum(*_spectrum_inputs(spatial_frequency, sigma, scale, "vertical"))


def von_karman_longitudinal_spectrum(spatial_frequency: ArrayLike, sigma: float, scale: float) -> FloatArray:
    """Longitudinal von Karman spectrum Phi_u(Omega), one-sided, (m/s)^2 per rad/m (MIL-HDBK-1797 form).

    ``sigma^2 (2 L/pi) / [1 + (1.339 L Omega)^2]^(5/6)``.

    ``spatial_frequency`` Omega (rad/m) >= 0, ``sigma`` (m/s, ``turbulence.longitudinal_sigma``),
    ``scale`` L (m, ``turbulence.longitudinal_scale``). Same convention as
    :func:`von_karman_vertical_spectrum`; integrates to ``sigma^2 (1 - 1.1e-5)``.
    """
    return _longitudinal_spectrum(*_spectrum_inputs(spatial_frequency, sigma, scale, "longitudinal"))


@dataclass(frozen=True)
class VonKarmanSpectrum:
    """A von Karman spectrum: ``component`` ('vertical' or 'longitudinal'), ``sigma`` (m/s), ``scale`` L (m).

    ``sigma`` and ``scale`` are checked by the table's specs of the component: ``turbulence.sigma``
    and ``turbulence.scale``, or ``turbulence.longitudinal_sigma`` and ``turbulence.longitudinal_scale``.
    """

    component: Component
    sigma: float
    scale: float

    def __post_init__(self) -> None:
        limits.choice("component", self.component, tuple(_PARAMETERS))
        sigma_key, scale_key = _PARAMETERS[self.component]
        limits.parameter(sigma_key, self.sigma)
        limits.parameter(scale_key, self.scale)

    def spatial(self, spatial_frequency: ArrayLike) -> FloatArray:
        """Phi(Omega), one-sided, (m/s)^2 per rad/m, at ``spatial_frequency`` Omega (rad/m) >= 0."""
        omega = limits.array("spatial frequency Omega", spatial_frequency, limits.MAX_SPATIAL_FREQUENCY, "rad/m")
        return self._spatial(omega)

    def _spatial(self, omega_spatial: FloatArray) -> FloatArray:
        _one_sided(omega_spatial)
        if self.component == "vertical":
            return _vertical_spectrum(omega_spatial, float(self.sigma), float(self.scale))
        return _longitudinal_spectrum(omega_spatial, float(self.sigma), float(self.scale))

    def temporal(self, angular_frequency: ArrayLike, convection_speed: float) -> FloatArray:
        """S(omega) = Phi(omega / U) / U, one-sided, (m/s)^2 per rad/s, frozen turbulence carried at U (m/s)."""
        speed = limits.convection_speed(convection_speed, "frozen turbulence field")
        omega = limits.array("angular frequency omega", angular_frequency, limits.MAX_ANGULAR_FREQUENCY, "rad/s")
        return self._temporal(omega, speed)

    def _temporal(self, omega: FloatArray | float, speed: float) -> FloatArray:
        return self._spatial(np.asarray(omega / speed, dtype=float)) / speed

    def temporal_per_hertz(self, frequency_hz: ArrayLike, convection_speed: float) -> FloatArray:
        """S_f(f) = 2 pi S(2 pi f), one-sided, (m/s)^2 per Hz (the convention of scipy.signal.welch)."""
        frequency = limits.array("frequency", frequency_hz, limits.MAX_FREQUENCY_HZ, "Hz")
        return 2.0 * np.pi * self.temporal(2.0 * np.pi * frequency, convection_speed)


# --------------------------------------------------------------------------------------------
# Veers' synthesis on the harmonic grid
# --------------------------------------------------------------------------------------------


def harmonic_band(duration: float, frequency_min: float, frequency_max: float) -> tuple[int, int]:
    """First and last harmonic k (frequency k / duration, Hz) inside [frequency_min, frequency_max].

    ``frequency_min = 0`` starts at k = 1. A harmonic within 1e-9 (relative) of an edge counts as
    inside, so ``frequency_max = 1 Hz`` with ``duration = 3600 s`` keeps k = 3600.
    """
    period = limits.parameter("turbulence.duration", duration)
    f_min = limits.parameter("turbulence.frequency_min", frequency_min)
    f_max = limits.parameter("turbulence.frequency_max", frequency_max)
    if f_max <= f_min:
        raise ValueError(
            f"turbulence.frequency_max = {f_max!r} Hz: expected a value above turbulence.frequency_min = {f_min!r} Hz"
        )
    first = max(1, math.ceil(f_min * period * (1.0 - 1e-9)))
    last = math.floor(f_max * period * (1.0 + 1e-9))
    if last < first:
        raise ValueError(
            f"turbulence band [{f_min!r}, {f_max!r}] Hz holds no harmonic of 1/duration = {1.0 / period!r} Hz: "
            "widen the band or lengthen turbulence.duration"
        )
    samples = SAMPLES_PER_PERIOD_AT_F_MAX * f_max * period
    if samples > MAX_SYNTHESIS_SAMPLES:
        raise ValueError(
            f"turbulence.duration * turbulence.frequency_max = {period * f_max!r}: expected at most "
            f"{MAX_SYNTHESIS_SAMPLES // SAMPLES_PER_PERIOD_AT_F_MAX} (the synthesis grid would need "
            f"{samples:.3g} samples)"
        )
    return first, last


@dataclass(frozen=True, eq=False)
class TurbulenceSeries:
    """One T-periodic Veers series ``w(t) = sum_k A_k cos(omega_k t + psi_k)`` (m/s), sampled and interpolated.

    Built by :func:`synthesize_veers`. ``samples`` holds one period at times ``n * sample_spacing``,
    ``n = 0 .. N-1``; calling the object interpolates linearly and periodically at any time (s).
    """

    period: float  # s, T
    sample_spacing: float  # s, h = T / N
    samples: FloatArray = field(repr=False)  # m/s, shape (N,)
    harmonics: NDArray[np.int64] = field(repr=False)  # k, frequencies k / T
    amplitudes: FloatArray = field(repr=False)  # m/s, A_k = sqrt(2 S(omega_k) d_omega)
    phases: FloatArray = field(repr=False)  # rad, in (-pi, pi]
    target_variance: float  # (m/s)^2, sum A_k^2 / 2: the exact variance of the series
    band_variance: float  # (m/s)^2, integral of S over the harmonic cells of the band
    band_edges_hz: tuple[float, float]  # the cells' outer edges (k_min - 1/2)/T, (k_max + 1/2)/T
    interpolation_error_bound: float  # m/s, h^2/8 * sum A_k omega_k^2
    simulated_intensity: float  # m/s, std of the samples (ddof = 0)

    def __post_init__(self) -> None:
        # One period plus sample 0 again at t = T, so the interval [N-1, N] wraps without a branch.
        object.__setattr__(self, "_wrapped", np.append(self.samples, self.samples[0]))

    @property
    def frequencies_hz(self) -> FloatArray:
        """Frequencies f_k = k / T (Hz) of the harmonics."""
        return self.harmonics / self.period

    @property
    def angular_frequencies(self) -> FloatArray:
        """omega_k = 2 pi k / T (rad/s)."""
        return 2.0 * np.pi * self.harmonics / self.period

    @property
    def times(self) -> FloatArray:
        """Times (s) of the samples: n h, n = 0 .. N-1."""
        return np.arange(self.samples.size) * self.sample_spacing

    def __call__(self, t: ArrayLike) -> FloatArray:
        """w(t) (m/s) at times ``t`` (s, any shape, any sign): periodic linear interpolation of the samples."""
        return self._at(limits.array("t", t, limits.MAX_ABS_RETARDED_TIME_S, "s"))

    def _at(self, t: FloatArray | float) -> FloatArray:
        return _pointwise(_periodic_points, t, self._wrapped, float(self.sample_spacing), float(self.period))


def synthesize_veers(
    spectrum: VonKarmanSpectrum,
    convection_speed: float,
    duration: float,
    frequency_min: float,
    frequency_max: float,
    rng: np.random.Generator,
) -> TurbulenceSeries:
    """Veers' sum of cosines for ``spectrum`` carried at ``convection_speed`` (m/s), harmonics of ``duration`` (s).

    Harmonics ``k / duration`` (Hz) in [frequency_min, frequency_max] (Hz), amplitudes
    ``sqrt(2 S(omega_k) d_omega)``, ``d_omega = 2 pi / duration``, phases ``pi - 2 pi u`` with ``u``
    from ``rng.random`` (uniform in (-pi, pi]); ``rng`` supplies the phases of harmonics 1 .. k_max
    in order. Synthesised by an inverse real FFT (docs/model.md §3.4). The band is checked by
    :func:`harmonic_band` (``turbulence.duration``, ``turbulence.frequency_min``, ``turbulence.frequency_max``).
    """
    if not isinstance(spectrum, VonKarmanSpectrum):
        raise ValueError(f"spectrum = {spectrum!r}: expected a VonKarmanSpectrum")
    speed = limits.convection_speed(convection_speed, "frozen turbulence field")
    first, last = harmonic_band(duration, frequency_min, frequency_max)
    period = float(duration)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng = {rng!r}: expected a numpy.random.Generator (numpy.random.default_rng(seed))")

    phases_from_first_harmonic = np.pi - 2.0 * np.pi * rng.random(last)
    harmonics = np.arange(first, last + 1, dtype=np.int64)
    phases = phases_from_first_harmonic[first - 1 :]
    d_omega = 2.0 * np.pi / period
    omega = harmonics * d_omega
    amplitudes = np.sqrt(2.0 * spectrum._temporal(omega, speed) * d_omega)

    # N samples of one period, h = T/N <= 1/(64 f_max); N > 2 k_max keeps every harmonic below Nyquist.
    minimum_count = max(math.ceil(SAMPLES_PER_PERIOD_AT_F_MAX * frequency_max * period), 2 * last + 2)
    from scipy import fft  # here, not at import: a run without turbulence never needs it (start-up time)

    count = fft.next_fast_len(minimum_count, real=True)
    # irfft(X)[n] = (1/N) (X_0 + 2 Re sum_{0<k<N/2} X_k e^{2 pi i k n / N}), so X_k = (N/2) A_k e^{i psi_k}
    # gives sum_k A_k cos(2 pi k n / N + psi_k) = w(n h) with h = T / N: the sum of cosines at the samples.
    coefficients = np.zeros(count // 2 + 1, dtype=complex)
    coefficients[harmonics] = 0.5 * count * amplitudes * np.exp(1j * phases)
    samples = fft.irfft(coefficients, n=count)
    spacing = period / count

    target_variance = float(np.sum(amplitudes**2) / 2.0)
    lower_edge, upper_edge = (first - 0.5) * d_omega, (last + 0.5) * d_omega
    band_variance = _integrate_spectrum(spectrum, speed, lower_edge, upper_edge)
    return TurbulenceSeries(
        period=period,
        sample_spacing=spacing,
        samples=samples,
        harmonics=harmonics,
        amplitudes=amplitudes,
        phases=phases,
        target_variance=target_variance,
        band_variance=band_variance,
        band_edges_hz=(lower_edge / (2.0 * np.pi), upper_edge / (2.0 * np.pi)),
        interpolation_error_bound=float(spacing**2 / 8.0 * np.sum(amplitudes * omega**2)),
        simulated_intensity=float(np.std(samples)),
    )


def _integrate_spectrum(spectrum: VonKarmanSpectrum, speed: float, lower: float, upper: float) -> float:
    """Integral of S(omega) d omega over [lower, upper] (rad/s), in log omega (the band spans decades)."""

    def integrand(log_omega: float) -> float:
        omega = math.exp(log_omega)
        return float(spectrum._temporal(omega, speed)) * omega

    from scipy import integrate  # here, not at import (start-up time)

    value, _ = integrate.quad(integrand, math.log(lower), math.log(upper), epsabs=0.0, epsrel=1e-11, limit=200)
    return float(value)


