"""Wind: mean wind, the one-cosine discrete gust and von Karman turbulence, as frozen fields.

Frame and units
---------------
Ground frame of the whole simulator: ``x`` downwind (the mean wind blows along +x), ``z`` up,
origin at the tether anchor; SI units (m, s, m/s), angles in radians. A wind velocity is the pair
``(W_x, W_z)`` in that frame. Times are simulation times in seconds.

What is here (docs/model.md §3)
--------------------------
* :class:`MeanWind` -- horizontal mean wind ``U(z)``: uniform (the note), or the power law
  ``U(z) = U (z / z_ref)^a``. The power law is evaluated at ``max(z, wind.profile_minimum_height)``:
  the anchor (``z = 0``) and a point that dips below it get the finite, positive speed of that
  minimum height instead of ``0`` (or a NaN from a negative base).
* :class:`OneCosineGust` -- Eq. 24, ``W_z = U_de/2 (1 - cos(2 pi s / H))`` for ``0 <= s <= H``, as a
  frozen pattern carried downwind by the convection speed ``U`` (Taylor's hypothesis): the
  penetration at point ``x`` and time ``t`` is ``s = U (t - t0) - (x - x0)``, so the gust front
  reaches the hull's reference position ``x0`` at ``t0``, a point ``dx`` further downwind
  ``dx / U`` later, and a point moving downwind at ``xdot`` is penetrated at ``U - xdot``.
* :class:`VonKarmanSpectrum`, :func:`synthesize_veers`, :class:`TurbulenceSeries`,
  :class:`FrozenTurbulence` -- von Karman turbulence synthesised by Veers' sum of cosines on the
  harmonic grid of the record, frozen and convected like the gust: ``w(x, t) = w(t - (x - x0)/U)``.
* :class:`WindField` -- mean wind + optional gust + optional turbulence; :class:`RecordedWind` --
  a measured record ``(t, W_x, W_z)`` at one ``x``, convected the same way; :class:`StreamingWind`
  -- the same record growing sample by sample (the aerostat node's ``/wind``). All satisfy the
  :class:`WindModel` protocol the simulator and the gust node use.

Normalisation of the von Karman spectra (checked numerically, and in ``test/test_wind.py``)
-------------------------------------------------------------------------------------------
The spectra are one-sided in the spatial frequency ``Omega`` (rad/m), in the MIL-HDBK-1797 /
FAR 25 form (docs/model.md §3.3), with the scale ``L`` multiplying ``1.339`` in *both* components::

    Phi_w(Omega) = sigma_w^2 (L_w/pi) [1 + 8/3 (1.339 L_w Omega)^2] / [1 + (1.339 L_w Omega)^2]^(11/6)
    Phi_u(Omega) = sigma_u^2 (2 L_u/pi)                              / [1 + (1.339 L_u Omega)^2]^(5/6)

Both integrate over ``0 < Omega < inf`` to ``sigma^2`` -- to within the rounding of the printed
constant. With ``a = 1.339 L`` the integrals are Beta functions, and both give
``sigma^2 * c / 1.339`` with ``c = Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.338985...`` (the same
``c`` for both components, because ``Gamma(11/6) = 5/6 Gamma(5/6)``). So the variance is
``sigma^2 (1 - 1.0994e-5)``: the forms are correctly normalised, and the 1e-5 shortfall is the
handbook's four-digit rounding of ``c``, which we keep (it is the published form). Quadrature
reproduces ``c / 1.339 - 1 = -1.0994e-5`` to 1e-12. Mixing the two ways of writing the vertical
spectrum breaks this: ``2 L/pi`` with ``1.339 L`` gives ``2 sigma^2``, ``L/pi`` with
``2.678 L`` gives ``sigma^2 / 2``. Writing the longitudinal one with ``L/pi`` would give
``sigma^2 / 2``. The other common way of writing the vertical spectrum, ``2 L'/pi`` with
``2.678 L'``, is the same spectrum with ``L' = L / 2`` (the isotropic relation ``L_w' = L_u / 2`` of
the three-component tables); so in the form used here an isotropic along-wind component has the
same scale as the vertical one, 762 m (the default ``turbulence.longitudinal_scale``).
In time, frozen turbulence gives ``omega = U Omega`` and ``S(omega) = Phi(omega/U) / U``
((m/s)^2 per rad/s, one-sided); per hertz, ``S_f(f) = 2 pi S(2 pi f)``.

Synthesis: band, grid, sample spacing, interpolation
----------------------------------------------------
* Frequencies: the harmonics ``f_k = k / T`` of the record length ``T = turbulence.duration``
  (``d_omega = 2 pi / T``) with ``frequency_min <= f_k <= frequency_max``; ``frequency_min = 0``
  starts at the first harmonic ``k = 1`` (there is never a mean, ``k = 0``). Amplitudes
  ``A_k = sqrt(2 S(omega_k) d_omega)``, phases uniform in ``(-pi, pi]`` from
  ``numpy.random.default_rng(seed)``. The phases of harmonics ``1 .. k_max`` are drawn in order and
  the band's slice is used, so the phase of harmonic ``k`` depends only on the seed and ``k``:
  widening the band adds harmonics without re-drawing the others. The along-wind component uses an
  independent stream of the same seed, ``SeedSequence(seed, spawn_key=(1,))``.
* Because every frequency is a harmonic of ``T`` the series is exactly ``T``-periodic. It is
  synthesised once by an inverse real FFT on ``N`` uniform samples of one period, with spacing
  ``h = T / N <= 1 / (64 f_max)`` (32 times finer than the Nyquist spacing ``1 / (2 f_max)``):
  ``N = next_fast_len(ceil(64 f_max T))``. At the samples the FFT *is* the sum of cosines
  (exact to round-off); between them the series is interpolated linearly, periodically.
* Interpolation error: linear interpolation of a function with ``|w''| <= M`` errs by at most
  ``h^2 M / 8``, and ``|w''| <= sum_k A_k omega_k^2``; the bound is stored in
  :attr:`TurbulenceSeries.interpolation_error_bound`. For the defaults (sigma 0.9 m/s, L 762 m,
  U 20 m/s, T 3600 s, band up to 1 Hz) it is 4.9e-3 m/s, a worst case that assumes every harmonic
  peaks together; the r.m.s. error (``h^2 / sqrt(120)`` times the r.m.s. of ``w''``) is 5e-5 m/s.
* "Simulated intensity" = the standard deviation of the ``N`` samples of one period (population
  form, ``ddof = 0``: the period is the whole population and its mean is exactly zero). By the
  discrete Parseval identity it equals ``sqrt(sum_k A_k^2 / 2)``, the exact discrete target, to
  round-off; :attr:`TurbulenceSeries.band_variance` is the integral of ``S`` over the cells
  ``[(k_min - 1/2), (k_max + 1/2)] d_omega`` that the discrete sum approximates by the midpoint
  rule. With the defaults the band from 1/3600 Hz to 1 Hz holds 96.9% of the variance
  (simulated intensity 0.886 m/s for a 0.9 m/s target at 20 m/s); of the missing 3.1%, 1.1% lies
  below the first harmonic's cell and 2.0% above 1 Hz.

Frozen field: gust and turbulence depend on ``x`` and ``t`` only (a vertical front, perfectly
coherent over height), carried at one convection speed ``U`` -- the mean wind at the hull's
reference height (``wind.speed`` unless a height is given to :meth:`WindField.from_params`).
Turbulence is periodic in the retarded time ``t - (x - x0)/U``, so points upstream of the hull
(the anchor sees the hull's turbulence ``x0 / U`` earlier) wrap round the record seamlessly.

Every public function validates its inputs (finite, in range) and raises :class:`ValueError`
naming the bad value and the allowed range, so no NaN leaves this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import fft, integrate

from .jit import compiled
from .params import GustParams, Params, TurbulenceParams, WindParams

__all__ = [
    "EXACT_VON_KARMAN_CONSTANT",
    "LONGITUDINAL_PHASE_STREAM",
    "MAX_ABS_POSITION_M",
    "MAX_ABS_TIME_S",
    "MAX_SYNTHESIS_SAMPLES",
    "MIN_CONVECTION_SPEED",
    "SAMPLES_PER_PERIOD_AT_F_MAX",
    "VON_KARMAN_CONSTANT",
    "FrozenTurbulence",
    "MeanWind",
    "OneCosineGust",
    "RecordedWind",
    "SteadyWind",
    "StreamingWind",
    "TurbulenceSeries",
    "VonKarmanSpectrum",
    "WindField",
    "WindKernel",
    "WindModel",
    "harmonic_band",
    "one_cosine_profile",
    "synthesize_veers",
    "von_karman_longitudinal_spectrum",
    "von_karman_vertical_spectrum",
    "wind_at_times",
]

FloatArray = NDArray[np.float64]

VON_KARMAN_CONSTANT = 1.339
"""The printed MIL-HDBK-1797 constant multiplying the scale length (``1.339 L Omega``)."""

EXACT_VON_KARMAN_CONSTANT = math.gamma(1.0 / 3.0) / (math.sqrt(math.pi) * math.gamma(5.0 / 6.0))
"""``Gamma(1/3) / (sqrt(pi) Gamma(5/6)) = 1.338985...``: the value for which the spectra integrate to sigma^2."""

SAMPLES_PER_PERIOD_AT_F_MAX = 64
"""Synthesis samples per period of the band's highest frequency (sample spacing <= 1/(64 f_max))."""

MAX_SYNTHESIS_SAMPLES = 2**25
"""Largest synthesis grid (about 270 MB of float64): limits duration * frequency_max to 524 288."""

LONGITUDINAL_PHASE_STREAM = 1
"""Spawn key of the along-wind phases: ``SeedSequence(seed, spawn_key=(1,))``, independent of the vertical ones."""

MAX_ABS_POSITION_M = 1.0e7
"""Largest accepted |x|, |z| (m): far beyond any tether, small enough that nothing overflows."""

MAX_ABS_TIME_S = 1.0e9
"""Largest accepted |t| (s), about 30 years."""

MIN_CONVECTION_SPEED = 1.0e-3
"""Slowest mean wind (m/s) that may carry a gust or turbulence: U > 0, with a floor so Omega = omega/U stays finite."""

WindKind = Literal["none", "discrete", "turbulence"]
Component = Literal["vertical", "longitudinal"]


# --------------------------------------------------------------------------------------------
# Validation helpers: every error names the value and the allowed range
# --------------------------------------------------------------------------------------------


def _number(
    name: str, value: float, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False
) -> float:
    """``value`` as a float, or a ValueError naming ``name``, the value and the range."""
    left = "(" if lo_open else "["
    allowed = f"a finite number in {left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r}: expected {allowed}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected {allowed}") from None
    too_low = lo is not None and (number <= lo if lo_open else number < lo)
    too_high = hi is not None and number > hi
    if not math.isfinite(number) or too_low or too_high:
        raise ValueError(f"{name} = {number!r}: expected {allowed}")
    return number


def _array(name: str, values: ArrayLike, limit: float, unit: str) -> FloatArray:
    """``values`` as a float array, finite, ``|value| <= limit``; else a ValueError naming the first bad one."""
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {values!r}: expected real numbers") from None
    if not (np.abs(array) <= limit).all():  # NaN compares False, so this also rejects NaN
        bad = ~(np.abs(array) <= limit)
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f" (at index {index})" if array.ndim else ""
        raise ValueError(
            f"{name} = {float(array[index])!r}{where}: expected finite values with |{name}| <= {limit:g} {unit}"
        )
    return array


def _time(t: float) -> float:
    return _number("t", t, -MAX_ABS_TIME_S, MAX_ABS_TIME_S)


def _points(x: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Validated x, z (m, ground frame), broadcast to one shape."""
    x_array = _array("x", x, MAX_ABS_POSITION_M, "m")
    z_array = _array("z", z, MAX_ABS_POSITION_M, "m")
    if x_array.shape == z_array.shape:  # the usual case (tether nodes); broadcasting costs microseconds
        return x_array, z_array
    try:
        return tuple(np.broadcast_arrays(x_array, z_array))  # type: ignore[return-value]
    except ValueError:
        raise ValueError(f"x and z have shapes {x_array.shape} and {z_array.shape}, which do not broadcast") from None


def _convection_speed(value: float, what: str) -> float:
    """A frozen pattern needs a positive mean wind to carry it."""
    is_real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (is_real and math.isfinite(value) and MIN_CONVECTION_SPEED <= value <= 200.0):
        shown = float(value) if is_real else value
        raise ValueError(
            f"convection speed U = {shown!r} m/s: a {what} is carried downwind by the mean wind, "
            f"so U must be a finite number in [{MIN_CONVECTION_SPEED:g}, 200] m/s"
        )
    return float(value)


# --------------------------------------------------------------------------------------------
# Point evaluations: the one implementation of every wind formula, compiled (tether_sim.jit)
# --------------------------------------------------------------------------------------------
# The classes below validate their inputs and call these; the compiled step calls them directly,
# through a WindKernel, at every tether node of every Newton iterate.


class WindKernel(NamedTuple):
    """A wind model as flat numbers and arrays, for compiled code (:meth:`WindModel.kernel`).

    The wind at a point ``(x, z)`` (m) at time ``t`` (s) is
    ``W_x = mean_on * (U(z) - mean_offset) + along + record_x``, ``W_z = vertical + record_z``
    (+ the probe of :mod:`tether_sim.linear`), where ``U(z)`` is the mean profile, ``along`` and
    ``vertical`` the frozen gust and turbulence at ``x``, and ``record_*`` a convected wind record
    (empty arrays: absent). What the tether nodes see is chosen by ``tether``: 0 the same wind,
    1 the mean profile ``(U(z), 0)``, 2 the constant ``(tether_x, tether_z)``.
    """

    profile: int  # 0: uniform, 1: power law
    speed: float  # m/s, U at the reference height
    exponent: float  # -, power-law exponent
    reference_height: float  # m
    minimum_height: float  # m
    mean_on: int  # 1: the mean profile is part of W_x
    mean_offset: float  # m/s, subtracted from U(z) (a streamed record laid on the profile)
    convection_speed: float  # m/s, carries the gust, the turbulence and the record downwind
    gust: NDArray[np.float64]  # [peak (m/s), length (m), onset time (s), reference x (m)] or empty
    turbulence_reference_x: float  # m
    vertical: NDArray[np.float64]  # m/s, one period of samples + the first again, or empty
    vertical_spacing: float  # s
    vertical_period: float  # s
    longitudinal: NDArray[np.float64]  # m/s, as vertical, or empty
    longitudinal_spacing: float  # s
    longitudinal_period: float  # s
    record_time: NDArray[np.float64]  # s, strictly increasing, or empty
    record_x: NDArray[np.float64]  # m/s
    record_z: NDArray[np.float64]  # m/s
    record_measured_x: float  # m
    tether: int  # 0: the same wind, 1: the mean profile, 2: constant
    tether_x: float  # m/s
    tether_z: float  # m/s
    probe_target: int  # -2: none, -1: the hull, j >= 0: tether node j
    probe_a: float  # m/s, probe gust a + b (t - t0)
    probe_b: float  # m/s^2
    probe_t0: float  # s


_EMPTY = np.zeros(0)


def kernel_of(
    mean: MeanWind | None = None,
    *,
    mean_offset: float = 0.0,
    convection_speed: float = 1.0,
    gust: OneCosineGust | None = None,
    turbulence: FrozenTurbulence | None = None,
    record: tuple[FloatArray, FloatArray, FloatArray, float] | None = None,
    tether: int = 0,
    tether_constant: tuple[float, float] = (0.0, 0.0),
) -> WindKernel:
    """Assemble a :class:`WindKernel` from the pieces of a wind model (see the classes' ``kernel``)."""
    vertical = longitudinal = _EMPTY
    v_spacing = v_period = l_spacing = l_period = 1.0
    turbulence_x = 0.0
    if turbulence is not None:
        series = turbulence.vertical
        vertical, v_spacing, v_period = series._wrapped, series.sample_spacing, series.period
        turbulence_x = turbulence.reference_x
        convection_speed = turbulence.convection_speed
        if turbulence.longitudinal is not None:
            along = turbulence.longitudinal
            longitudinal, l_spacing, l_period = along._wrapped, along.sample_spacing, along.period
    gust_array = _EMPTY
    if gust is not None:
        gust_array = np.array([gust.peak_speed, gust.length, gust.onset_time, gust.reference_x])
        convection_speed = gust.convection_speed
    times = along_record = vertical_record = _EMPTY
    measured_x = 0.0
    if record is not None:
        times, along_record, vertical_record, measured_x = record
    return WindKernel(
        profile=0 if mean is None or mean.profile == "uniform" else 1,
        speed=0.0 if mean is None else float(mean.speed),
        exponent=0.0 if mean is None else float(mean.exponent),
        reference_height=1.0 if mean is None else float(mean.reference_height),
        minimum_height=1.0 if mean is None else float(mean.minimum_height),
        mean_on=0 if mean is None else 1,
        mean_offset=float(mean_offset),
        convection_speed=float(convection_speed),
        gust=gust_array,
        turbulence_reference_x=float(turbulence_x),
        vertical=np.ascontiguousarray(vertical, dtype=float),
        vertical_spacing=float(v_spacing),
        vertical_period=float(v_period),
        longitudinal=np.ascontiguousarray(longitudinal, dtype=float),
        longitudinal_spacing=float(l_spacing),
        longitudinal_period=float(l_period),
        record_time=np.ascontiguousarray(times, dtype=float),
        record_x=np.ascontiguousarray(along_record, dtype=float),
        record_z=np.ascontiguousarray(vertical_record, dtype=float),
        record_measured_x=float(measured_x),
        tether=int(tether),
        tether_x=float(tether_constant[0]),
        tether_z=float(tether_constant[1]),
        probe_target=-2,
        probe_a=0.0,
        probe_b=0.0,
        probe_t0=0.0,
    )


@compiled
def mean_speed_at(profile: int, speed: float, exponent: float, reference_height: float, minimum_height: float,
                  z: float) -> float:
    """U(z) (m/s) at height ``z`` (m above the anchor): uniform, or the clipped power law (:class:`MeanWind`)."""
    if profile == 0:
        return speed
    return speed * (max(z, minimum_height) / reference_height) ** exponent


@compiled
def one_cosine_at(s: float, peak: float, length: float) -> float:
    """Eq. 24 at penetration ``s`` (m): ``U_de/2 (1 - cos(2 pi s / H))`` inside ``[0, H]``, else 0 (m/s)."""
    if s < 0.0 or s > length:
        return 0.0
    return peak * (0.5 * (1.0 - math.cos(2.0 * math.pi * s / length)))


@compiled
def periodic_sample(wrapped: FloatArray, spacing: float, period: float, t: float) -> float:
    """A T-periodic series at time ``t`` (s), interpolated linearly between its samples (:class:`TurbulenceSeries`).

    ``wrapped``: the ``N`` samples of one period and sample 0 again, so the last interval needs no branch.
    """
    position = (t % period) * (1.0 / spacing)  # in [0, N]; N only by round-off
    index = min(int(position), wrapped.size - 2)  # position >= 0: truncation = floor
    return wrapped[index] + (position - index) * (wrapped[index + 1] - wrapped[index])


@compiled
def record_sample(times: FloatArray, values: FloatArray, t: float) -> float:
    """Linear interpolation of a record at ``t`` (s), holding the end values outside it (``numpy.interp``)."""
    last = times.size - 1
    if t <= times[0]:
        return values[0]
    if t >= times[last]:
        return values[last]
    j = np.searchsorted(times, t, side="right") - 1
    slope = (values[j + 1] - values[j]) / (times[j + 1] - times[j])
    return slope * (t - times[j]) + values[j]


@compiled
def winds_into(k: WindKernel, x: FloatArray, z: FloatArray, t: float, first_node: int, out_x: FloatArray,
               out_z: FloatArray) -> None:
    """The wind ``(W_x, W_z)`` (m/s, ground frame) at the points ``(x, z)`` (m) at ``t`` (s) (:class:`WindKernel`).

    ``first_node``: -1 for the hull (one point), else the index of the first tether node: point ``j``
    is node ``first_node + j`` and sees what the tether sees (``k.tether``). The kernel's fields are
    read once, outside the loop over the points (the loop runs at every node of every Newton iterate).
    """
    profile, speed, exponent = k.profile, k.speed, k.exponent
    reference_height, minimum_height = k.reference_height, k.minimum_height
    has_gust = k.gust.size > 0
    peak = length = onset = gust_x = 0.0
    if has_gust:
        peak, length, onset, gust_x = k.gust[0], k.gust[1], k.gust[2], k.gust[3]
    vertical, longitudinal = k.vertical, k.longitudinal
    has_record = k.record_time.size > 0
    convection = k.convection_speed
    for j in range(x.size):
        node = first_node + j if first_node >= 0 else -1
        if node >= 0 and k.tether != 0:
            if k.tether == 1:
                out_x[j] = mean_speed_at(profile, speed, exponent, reference_height, minimum_height, z[j])
                out_z[j] = 0.0
            else:
                out_x[j], out_z[j] = k.tether_x, k.tether_z
            continue
        wx = 0.0
        if k.mean_on != 0:
            wx = mean_speed_at(profile, speed, exponent, reference_height, minimum_height, z[j]) - k.mean_offset
        # the frozen field: gust and turbulence at x, carried downwind at the convection speed
        along = 0.0
        wz = 0.0
        if has_gust:
            wz += one_cosine_at(convection * (t - onset) - (x[j] - gust_x), peak, length)
        if vertical.size > 0:
            retarded = t - (x[j] - k.turbulence_reference_x) / convection
            wz += periodic_sample(vertical, k.vertical_spacing, k.vertical_period, retarded)
            if longitudinal.size > 0:
                along += periodic_sample(longitudinal, k.longitudinal_spacing, k.longitudinal_period, retarded)
        wx = wx + along
        if has_record:
            retarded = t - (x[j] - k.record_measured_x) / convection
            wx = record_sample(k.record_time, k.record_x, retarded) + wx
            wz = wz + record_sample(k.record_time, k.record_z, retarded)
        if k.probe_target == node:
            wz = wz + (k.probe_a + k.probe_b * (t - k.probe_t0))
        out_x[j], out_z[j] = wx, wz


@compiled
def _disturbance_of_field(field: WindKernel, x: FloatArray, t: FloatArray, out_x: FloatArray,
                          out_z: FloatArray) -> None:
    """Gust + turbulence ``(dW_x, dW_z)`` (m/s) at ``(x[j], t[j])``: :func:`winds_into` of a field kernel
    (no mean, no record, no probe: see :func:`_disturbance_of`), one time per point."""
    point_x, point_z, wind_x, wind_z = np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    for j in range(x.size):
        point_x[0] = x[j]
        winds_into(field, point_x, point_z, t[j], -1, wind_x, wind_z)
        out_x[j], out_z[j] = wind_x[0], wind_z[0]


def sample_wind(kernel: WindKernel, x: FloatArray, z: FloatArray, t: float, on_tether: bool
                ) -> tuple[FloatArray, FloatArray]:
    """:func:`winds_into` at every point of validated, same-shape ``x``, ``z`` (m): ``(W_x, W_z)`` of that shape."""
    flat_x = np.ascontiguousarray(x, dtype=float).ravel()
    flat_z = np.ascontiguousarray(z, dtype=float).ravel()
    out_x, out_z = np.empty(flat_x.size), np.empty(flat_x.size)
    winds_into(kernel, flat_x, flat_z, float(t), 0 if on_tether else -1, out_x, out_z)
    return out_x.reshape(np.shape(x)), out_z.reshape(np.shape(x))


def _disturbance_of(kernel: WindKernel, x: ArrayLike, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    x_b, t_b = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(t, dtype=float))
    flat_x = np.ascontiguousarray(x_b).ravel()
    flat_t = np.ascontiguousarray(t_b).ravel()
    out_x, out_z = np.empty(flat_x.size), np.empty(flat_x.size)
    field = kernel._replace(mean_on=0, record_time=_EMPTY, record_x=_EMPTY, record_z=_EMPTY, probe_target=-2,
                            tether=0)
    _disturbance_of_field(field, flat_x, flat_t, out_x, out_z)
    return out_x.reshape(x_b.shape), out_z.reshape(x_b.shape)


@compiled
def _winds_at_times(k: WindKernel, x: FloatArray, z: FloatArray, t: FloatArray, out_x: FloatArray,
                    out_z: FloatArray) -> None:
    point_x, point_z, wind_x, wind_z = np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)
    for j in range(x.size):
        point_x[0], point_z[0] = x[j], z[j]
        winds_into(k, point_x, point_z, t[j], -1, wind_x, wind_z)
        out_x[j], out_z[j] = wind_x[0], wind_z[0]


def wind_at_times(kernel: WindKernel, x: ArrayLike, z: ArrayLike, t: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """The wind the hull sees (:func:`winds_into`) at points ``(x[j], z[j])`` (m) at times ``t[j]`` (s): a track."""
    x_b, z_b, t_b = (np.ascontiguousarray(a, dtype=float).ravel() for a in np.broadcast_arrays(x, z, t))
    out_x, out_z = np.empty(x_b.size), np.empty(x_b.size)
    _winds_at_times(kernel, x_b, z_b, t_b, out_x, out_z)
    return out_x, out_z


@compiled
def _mean_at_heights(profile: int, speed: float, exponent: float, reference_height: float, minimum_height: float,
                     z: FloatArray, out: FloatArray) -> None:
    for j in range(z.size):
        out[j] = mean_speed_at(profile, speed, exponent, reference_height, minimum_height, z[j])


@compiled
def _one_cosine_points(peak: float, length: float, s: FloatArray, out: FloatArray) -> None:
    for j in range(s.size):
        out[j] = one_cosine_at(s[j], peak, length)


@compiled
def _periodic_points(wrapped: FloatArray, spacing: float, period: float, t: FloatArray, out: FloatArray) -> None:
    for j in range(t.size):
        out[j] = periodic_sample(wrapped, spacing, period, t[j])


@compiled
def _record_points(times: FloatArray, values: FloatArray, t: FloatArray, out: FloatArray) -> None:
    for j in range(t.size):
        out[j] = record_sample(times, values, t[j])


def _pointwise(loop, points: ArrayLike, *constants) -> FloatArray:  # type: ignore[no-untyped-def]
    """Run a compiled ``loop(*constants, points, out)`` over an array of any shape; same shape out."""
    values = np.asarray(points, dtype=float)
    flat = np.ascontiguousarray(values).ravel()
    out = np.empty(flat.size)
    loop(*constants, flat, out)
    return out.reshape(values.shape)


# --------------------------------------------------------------------------------------------
# Mean wind
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class MeanWind:
    """Horizontal mean wind along +x of the ground frame (m/s), a function of height only.

    ``profile == "uniform"``: ``U(z) = speed`` everywhere (the note). ``"power_law"``:
    ``U(z) = speed * (max(z, minimum_height) / reference_height) ** exponent``, ``z`` in metres
    above the anchor; the clip keeps the anchor (``z = 0``) and points below it finite and positive.
    """

    speed: float  # m/s, at reference_height (everywhere if uniform)
    profile: Literal["uniform", "power_law"] = "uniform"
    exponent: float = 0.0  # -, power-law exponent a
    reference_height: float = 1.0  # m above the anchor
    minimum_height: float = 1.0  # m above the anchor, the power law's lower clip

    def __post_init__(self) -> None:
        _number("wind.speed", self.speed, 0.0, 200.0)
        if self.profile not in ("uniform", "power_law"):
            raise ValueError(f"wind.profile = {self.profile!r}: expected 'uniform' or 'power_law'")
        _number("wind.profile_exponent", self.exponent, 0.0, 1.0)
        _number("wind.profile_reference_height", self.reference_height, 0.0, MAX_ABS_POSITION_M, lo_open=True)
        _number("wind.profile_minimum_height", self.minimum_height, 0.0, MAX_ABS_POSITION_M, lo_open=True)

    @classmethod
    def from_params(cls, wind: WindParams) -> MeanWind:
        """The mean wind of the parameter section ``wind``."""
        return cls(
            speed=wind.speed,
            profile=wind.profile,  # type: ignore[arg-type]
            exponent=wind.profile_exponent,
            reference_height=wind.profile_reference_height,
            minimum_height=wind.profile_minimum_height,
        )

    def speed_at(self, z: ArrayLike) -> FloatArray:
        """Mean wind speed U(z) (m/s, along +x) at heights ``z`` (m above the anchor), any shape."""
        heights = _array("z", z, MAX_ABS_POSITION_M, "m")
        return self._speed_at(heights)

    def _speed_at(self, heights: FloatArray) -> FloatArray:
        profile = 0 if self.profile == "uniform" else 1
        return _pointwise(
            _mean_at_heights, heights, profile, float(self.speed), float(self.exponent),
            float(self.reference_height), float(self.minimum_height),
        )


# --------------------------------------------------------------------------------------------
# One-cosine discrete gust (Eq. 24)
# --------------------------------------------------------------------------------------------


def one_cosine_profile(penetration: ArrayLike, peak_speed: float, length: float) -> FloatArray:
    """Eq. 24: ``U_de/2 (1 - cos(2 pi s / H))`` for ``0 <= s <= H``, else 0 (m/s, vertical, + up).

    ``penetration`` s (m) is the distance travelled into the gust; ``peak_speed`` U_de (m/s),
    reached at ``s = H/2``; ``length`` H (m) > 0.
    """
    s = _array("penetration", penetration, 1.0e12, "m")
    peak = _number("gust.speed", peak_speed, -100.0, 100.0)
    gust_length = _number("gust.length", length, 0.0, MAX_ABS_POSITION_M, lo_open=True)
    return _one_cosine(s, peak, gust_length)


def _one_cosine(s: FloatArray, peak: float, length: float) -> FloatArray:
    return _pointwise(_one_cosine_points, s, float(peak), float(length))


@dataclass(frozen=True)
class OneCosineGust:
    """A one-cosine vertical gust, frozen and convected downwind at ``convection_speed``.

    Penetration ``s(x, t) = U (t - t0) - (x - x0)`` (m): the front reaches ``x0`` (the hull's trimmed
    reference position, m downwind of the anchor) at ``t0`` (s), any point ``x`` at
    ``t0 + (x - x0)/U``; the gust has passed a fixed point after ``H / U`` seconds.
    """

    peak_speed: float  # m/s, U_de, + up
    length: float  # m, H
    onset_time: float  # s, t0: gust front at reference_x
    reference_x: float  # m, x0
    convection_speed: float  # m/s, U > 0

    def __post_init__(self) -> None:
        _number("gust.speed", self.peak_speed, -100.0, 100.0)
        _number("gust.length", self.length, 0.0, MAX_ABS_POSITION_M, lo_open=True)
        _number("gust.start", self.onset_time, -MAX_ABS_TIME_S, MAX_ABS_TIME_S)
        _number("reference_x", self.reference_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        _convection_speed(self.convection_speed, "discrete gust")

    @classmethod
    def from_params(cls, gust: GustParams, convection_speed: float, reference_x: float) -> OneCosineGust:
        """The gust of parameter section ``gust``, front at ``reference_x`` (m) at ``gust.start`` (s)."""
        speed = _convection_speed(convection_speed, "discrete gust")
        return cls(gust.speed, gust.length, gust.start, reference_x, speed)

    @property
    def passage_time(self) -> float:
        """Time (s) the gust takes to pass a fixed point: H / U."""
        return self.length / self.convection_speed

    def penetration(self, x: ArrayLike, t: float) -> FloatArray:
        """Penetration distance s (m) into the gust at positions ``x`` (m, ground frame) and time ``t`` (s)."""
        return self._penetration(_array("x", x, MAX_ABS_POSITION_M, "m"), _time(t))

    def vertical(self, x: ArrayLike, t: float) -> FloatArray:
        """Vertical gust velocity W_z (m/s, + up) at positions ``x`` (m) and time ``t`` (s)."""
        return self._vertical(_array("x", x, MAX_ABS_POSITION_M, "m"), _time(t))

    def _penetration(self, x: FloatArray, t: float) -> FloatArray:
        return self.convection_speed * (t - self.onset_time) - (x - self.reference_x)

    def _vertical(self, x: FloatArray, t: float | FloatArray) -> FloatArray:
        return _disturbance_of(kernel_of(gust=self), x, t)[1]


# --------------------------------------------------------------------------------------------
# Von Karman spectra (MIL-HDBK-1797 form; normalisation: see the module docstring)
# --------------------------------------------------------------------------------------------


def _spectrum_inputs(spatial_frequency: ArrayLike, sigma: float, scale: float) -> tuple[FloatArray, float, float]:
    omega_spatial = _array("spatial frequency Omega", spatial_frequency, 1.0e12, "rad/m")
    if (omega_spatial < 0.0).any():
        bad = float(omega_spatial[omega_spatial < 0.0].flat[0])
        raise ValueError(f"spatial frequency Omega = {bad!r} rad/m: a one-sided spectrum needs Omega >= 0")
    return (
        omega_spatial,
        _number("turbulence sigma", sigma, 0.0, 100.0),
        _number("turbulence scale", scale, 0.0, 1.0e6, lo_open=True),
    )


def von_karman_vertical_spectrum(spatial_frequency: ArrayLike, sigma: float, scale: float) -> FloatArray:
    """Vertical von Karman spectrum Phi_w(Omega), one-sided, (m/s)^2 per rad/m (MIL-HDBK-1797 form).

    ``sigma^2 (L/pi) [1 + 8/3 (1.339 L Omega)^2] / [1 + (1.339 L Omega)^2]^(11/6)``.

    ``spatial_frequency`` Omega (rad/m) >= 0, ``sigma`` (m/s), ``scale`` L (m). Integrates to
    ``sigma^2 (1 - 1.1e-5)`` over ``Omega > 0`` (module docstring).
    """
    omega_spatial, sigma, scale = _spectrum_inputs(spatial_frequency, sigma, scale)
    x2 = (VON_KARMAN_CONSTANT * scale * omega_spatial) ** 2
    return sigma**2 * (scale / np.pi) * (1.0 + (8.0 / 3.0) * x2) / (1.0 + x2) ** (11.0 / 6.0)


def von_karman_longitudinal_spectrum(spatial_frequency: ArrayLike, sigma: float, scale: float) -> FloatArray:
    """Longitudinal von Karman spectrum Phi_u(Omega), one-sided, (m/s)^2 per rad/m (MIL-HDBK-1797 form).

    ``sigma^2 (2 L/pi) / [1 + (1.339 L Omega)^2]^(5/6)``.

    ``spatial_frequency`` Omega (rad/m) >= 0, ``sigma`` (m/s), ``scale`` L (m). Same convention as
    :func:`von_karman_vertical_spectrum`; integrates to ``sigma^2 (1 - 1.1e-5)``.
    """
    omega_spatial, sigma, scale = _spectrum_inputs(spatial_frequency, sigma, scale)
    x2 = (VON_KARMAN_CONSTANT * scale * omega_spatial) ** 2
    return sigma**2 * (2.0 * scale / np.pi) / (1.0 + x2) ** (5.0 / 6.0)


@dataclass(frozen=True)
class VonKarmanSpectrum:
    """A von Karman spectrum: ``component`` ('vertical' or 'longitudinal'), ``sigma`` (m/s), ``scale`` L (m)."""

    component: Component
    sigma: float
    scale: float

    def __post_init__(self) -> None:
        if self.component not in ("vertical", "longitudinal"):
            raise ValueError(f"component = {self.component!r}: expected 'vertical' or 'longitudinal'")
        _number(f"{self.component} turbulence sigma", self.sigma, 0.0, 100.0)
        _number(f"{self.component} turbulence scale", self.scale, 0.0, 1.0e6, lo_open=True)

    def spatial(self, spatial_frequency: ArrayLike) -> FloatArray:
        """Phi(Omega), one-sided, (m/s)^2 per rad/m, at ``spatial_frequency`` Omega (rad/m) >= 0."""
        if self.component == "vertical":
            return von_karman_vertical_spectrum(spatial_frequency, self.sigma, self.scale)
        return von_karman_longitudinal_spectrum(spatial_frequency, self.sigma, self.scale)

    def temporal(self, angular_frequency: ArrayLike, convection_speed: float) -> FloatArray:
        """S(omega) = Phi(omega / U) / U, one-sided, (m/s)^2 per rad/s, frozen turbulence carried at U (m/s)."""
        speed = _convection_speed(convection_speed, "frozen turbulence field")
        omega = _array("angular frequency omega", angular_frequency, 1.0e12, "rad/s")
        return self.spatial(omega / speed) / speed

    def temporal_per_hertz(self, frequency_hz: ArrayLike, convection_speed: float) -> FloatArray:
        """S_f(f) = 2 pi S(2 pi f), one-sided, (m/s)^2 per Hz (the convention of scipy.signal.welch)."""
        frequency = _array("frequency", frequency_hz, 1.0e11, "Hz")
        return 2.0 * np.pi * self.temporal(2.0 * np.pi * frequency, convection_speed)


# --------------------------------------------------------------------------------------------
# Veers' synthesis on the harmonic grid
# --------------------------------------------------------------------------------------------


def harmonic_band(duration: float, frequency_min: float, frequency_max: float) -> tuple[int, int]:
    """First and last harmonic k (frequency k / duration, Hz) inside [frequency_min, frequency_max].

    ``frequency_min = 0`` starts at k = 1. A harmonic within 1e-9 (relative) of an edge counts as
    inside, so ``frequency_max = 1 Hz`` with ``duration = 3600 s`` keeps k = 3600.
    """
    period = _number("turbulence.duration", duration, 0.0, 1.0e9, lo_open=True)
    f_min = _number("turbulence.frequency_min", frequency_min, 0.0, 1.0e6)
    f_max = _number("turbulence.frequency_max", frequency_max, 0.0, 1.0e6, lo_open=True)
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
        return self._at(_array("t", t, 2.0 * MAX_ABS_TIME_S, "s"))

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
    in order. Synthesised by an inverse real FFT (see the module docstring).
    """
    speed = _convection_speed(convection_speed, "frozen turbulence field")
    period = _number("turbulence.duration", duration, 0.0, 1.0e9, lo_open=True)
    first, last = harmonic_band(period, frequency_min, frequency_max)
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng = {rng!r}: expected a numpy.random.Generator (numpy.random.default_rng(seed))")

    phases_from_first_harmonic = np.pi - 2.0 * np.pi * rng.random(last)
    harmonics = np.arange(first, last + 1, dtype=np.int64)
    phases = phases_from_first_harmonic[first - 1 :]
    d_omega = 2.0 * np.pi / period
    omega = harmonics * d_omega
    amplitudes = np.sqrt(2.0 * spectrum.temporal(omega, speed) * d_omega)

    # N samples of one period, h = T/N <= 1/(64 f_max); N > 2 k_max keeps every harmonic below Nyquist.
    minimum_count = max(math.ceil(SAMPLES_PER_PERIOD_AT_F_MAX * frequency_max * period), 2 * last + 2)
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
        return float(spectrum.temporal(omega, speed)) * omega

    value, _ = integrate.quad(integrand, math.log(lower), math.log(upper), epsabs=0.0, epsrel=1e-11, limit=200)
    return float(value)


@dataclass(frozen=True, eq=False)
class FrozenTurbulence:
    """Von Karman turbulence frozen in the air and carried downwind at ``convection_speed`` (m/s).

    ``w(x, t) = vertical(t - (x - reference_x) / U)``: the hull's reference position ``reference_x``
    (m) sees the series itself. ``longitudinal`` (optional) is added to W_x the same way.
    """

    vertical: TurbulenceSeries
    longitudinal: TurbulenceSeries | None
    convection_speed: float  # m/s
    reference_x: float  # m

    def __post_init__(self) -> None:
        _convection_speed(self.convection_speed, "frozen turbulence field")
        _number("reference_x", self.reference_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)

    @classmethod
    def from_params(cls, turbulence: TurbulenceParams, convection_speed: float, reference_x: float) -> FrozenTurbulence:
        """The turbulence of parameter section ``turbulence``; vertical phases from ``default_rng(seed)``."""
        speed = _convection_speed(convection_speed, "frozen turbulence field")
        band = (turbulence.duration, turbulence.frequency_min, turbulence.frequency_max)
        vertical = synthesize_veers(
            VonKarmanSpectrum("vertical", turbulence.sigma, turbulence.scale),
            speed,
            *band,
            np.random.default_rng(turbulence.seed),
        )
        longitudinal = None
        if turbulence.longitudinal:
            stream = np.random.SeedSequence(turbulence.seed, spawn_key=(LONGITUDINAL_PHASE_STREAM,))
            longitudinal = synthesize_veers(
                VonKarmanSpectrum("longitudinal", turbulence.longitudinal_sigma, turbulence.longitudinal_scale),
                speed,
                *band,
                np.random.default_rng(stream),
            )
        return cls(vertical, longitudinal, speed, reference_x)

    def retarded_time(self, x: ArrayLike, t: float) -> FloatArray:
        """t - (x - x0)/U (s): the time at which the air now at ``x`` (m) passed the reference position."""
        return self._retarded(_array("x", x, MAX_ABS_POSITION_M, "m"), _time(t))

    def _retarded(self, x: FloatArray, t: float | FloatArray) -> FloatArray:
        return np.asarray(t) - (x - self.reference_x) / self.convection_speed

    def vertical_velocity(self, x: ArrayLike, t: float) -> FloatArray:
        """Vertical turbulence W_z (m/s, + up) at positions ``x`` (m) and time ``t`` (s)."""
        return self.vertical._at(self.retarded_time(x, t))

    def longitudinal_velocity(self, x: ArrayLike, t: float) -> FloatArray:
        """Along-wind turbulence (m/s, + downwind) at ``x`` (m) and ``t`` (s); zeros if the component is off."""
        retarded = self.retarded_time(x, t)
        if self.longitudinal is None:
            return np.zeros_like(retarded)
        return self.longitudinal._at(retarded)


# --------------------------------------------------------------------------------------------
# The wind field the simulator and the gust node use
# --------------------------------------------------------------------------------------------


class WindModel(Protocol):
    """What the simulator needs from a wind model (all velocities in m/s, ground frame)."""

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """(W_x, W_z) at points (x, z) (m) at time t (s): the wind the hull sees."""
        ...

    def velocity_on_tether(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """(W_x, W_z) at tether nodes: :meth:`velocity`, or the mean wind only if gusts are off the tether."""
        ...

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """Vertical gust (m/s, + up, mean removed) at the hull's reference position, at times t (s)."""
        ...

    def kernel(self) -> WindKernel:
        """The model as a :class:`WindKernel`, for the compiled step (valid until the model changes)."""
        ...


@dataclass(frozen=True, eq=False)
class WindField:
    """Mean wind + optional one-cosine gust + optional frozen turbulence (m/s, ground frame).

    ``reference_x`` (m) is the hull's trimmed position, where the gust signal for output
    (``gust_w_mps``) is taken. ``gusts_on_tether`` false: tether nodes see the mean wind only.
    Use :meth:`from_params` to build it from the parameter tree.
    """

    mean: MeanWind
    reference_x: float
    gust: OneCosineGust | None = None
    turbulence: FrozenTurbulence | None = None
    gusts_on_tether: bool = True

    def __post_init__(self) -> None:
        _number("reference_x", self.reference_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        if not isinstance(self.gusts_on_tether, bool):
            raise ValueError(f"wind.gusts_on_tether = {self.gusts_on_tether!r}: expected true or false")

    @classmethod
    def from_params(
        cls,
        params: Params,
        hull_x0: float,
        kind: WindKind = "none",
        hull_z0: float | None = None,
    ) -> WindField:
        """The wind of the parameter tree for a hull trimmed at ``hull_x0`` (m downwind of the anchor).

        ``kind``: 'none' (mean wind only), 'discrete' (the one-cosine gust of ``params.gust``, front at
        ``hull_x0`` at ``gust.start``) or 'turbulence' (``params.turbulence``, the hull's reference
        position sees the series itself). Gust and turbulence are carried at the mean wind at the hull's
        height ``hull_z0`` (m above the anchor) if given, else at ``wind.speed``; they equal each other
        for the uniform profile.
        """
        if kind not in ("none", "discrete", "turbulence"):
            raise ValueError(f"kind = {kind!r}: expected 'none', 'discrete' or 'turbulence'")
        x0 = _number("hull_x0", hull_x0, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        mean = MeanWind.from_params(params.wind)
        if hull_z0 is None:
            speed = mean.speed
        else:
            speed = float(mean.speed_at(_number("hull_z0", hull_z0, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)))
        gust = turbulence = None
        if kind == "discrete":
            gust = OneCosineGust.from_params(params.gust, _convection_speed(speed, "discrete gust"), x0)
        elif kind == "turbulence":
            turbulence = FrozenTurbulence.from_params(
                params.turbulence, _convection_speed(speed, "frozen turbulence field"), x0
            )
        return cls(mean, x0, gust, turbulence, params.wind.gusts_on_tether)

    def mean_velocity(self, x: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Mean wind (W_x, W_z) = (U(z), 0) (m/s) at points (x, z) (m)."""
        x_array, z_array = _points(x, z)
        return self.mean._speed_at(z_array), np.zeros_like(x_array)

    def disturbance(self, x: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Gust + turbulence (dW_x, dW_z) (m/s) at positions ``x`` (m) and time ``t`` (s), mean wind excluded."""
        return self._disturbance(_array("x", x, MAX_ABS_POSITION_M, "m"), _time(t))

    def kernel(self) -> WindKernel:
        """This field as a :class:`WindKernel` (built once; the field is immutable)."""
        cached = self.__dict__.get("_kernel")
        if cached is None:
            speed = self.gust.convection_speed if self.gust is not None else 1.0
            cached = kernel_of(
                self.mean, convection_speed=speed, gust=self.gust, turbulence=self.turbulence,
                tether=0 if self.gusts_on_tether else 1,
            )
            object.__setattr__(self, "_kernel", cached)
        return cached

    def _disturbance(self, x: FloatArray, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        return _disturbance_of(self.kernel(), x, t)

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Total wind (W_x, W_z) (m/s, ground frame) at points (x, z) (m, broadcastable shapes) at time ``t`` (s)."""
        x_array, z_array = _points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, _time(t), on_tether=False)

    def velocity_on_tether(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Wind (m/s) at tether nodes (x, z) (m) at ``t`` (s): :meth:`velocity` if ``gusts_on_tether``, else mean."""
        x_array, z_array = _points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, _time(t), on_tether=True)

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """Vertical gust + turbulence (m/s, + up) at the hull's reference position, at times ``t`` (s, any shape).

        The ``gust_w_mps`` output column; zeros for the mean wind alone.
        """
        times = _array("t", t, MAX_ABS_TIME_S, "s")
        return self._disturbance(np.full(times.shape, float(self.reference_x)), times)[1]


class SteadyWind:
    """A steady, uniform wind ``(W_x, W_z)`` (m/s, ground frame) everywhere and at all times.

    The tether-alone studies' wind (``tether-sim cable``), and calm air for ``(0, 0)``. Also callable
    as a ``wind(x, z, t)`` function (the statics' interface).
    """

    def __init__(self, speed_x: float, speed_z: float = 0.0) -> None:
        self.speed_x = _number("wind_x", speed_x, -200.0, 200.0)
        self.speed_z = _number("wind_z", speed_z, -200.0, 200.0)
        self._kernel = kernel_of(None, record=(np.zeros(1), np.array([self.speed_x]), np.array([self.speed_z]), 0.0))

    def kernel(self) -> WindKernel:
        """A one-sample record: constant in space and time."""
        return self._kernel

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """(W_x, W_z) (m/s) at points (x, z) (m): the same everywhere."""
        x_array, z_array = _points(x, z)
        return sample_wind(self._kernel, x_array, z_array, _time(t), on_tether=False)

    velocity_on_tether = velocity

    def __call__(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        return self.velocity(x, z, t)

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """No gust: zeros shaped like ``t``."""
        return np.zeros(np.shape(_array("t", t, MAX_ABS_TIME_S, "s")))


class RecordedWind:
    """A measured wind record, frozen and carried downwind: ``W(x, t) = record(t - (x - measured_at_x) / U)``.

    ``time`` (s, strictly increasing), ``wind_x``, ``wind_z`` (m/s, ground frame) measured at
    ``measured_at_x`` (m; an anemometer at the anchor: 0). Linear interpolation in time; before the
    record's start and after its end the first and last samples hold. The record applies at every
    height (no profile). ``convection_speed`` U (m/s) defaults to the record's time-mean W_x. The
    mean wind (what the tether sees when ``gusts_on_tether`` is false) is the record's time-mean
    (W_x, W_z); the vertical gust reported at ``reference_x`` (m, the hull; default
    ``measured_at_x``) is W_z minus its time-mean.
    """

    def __init__(
        self,
        time: ArrayLike,
        wind_x: ArrayLike,
        wind_z: ArrayLike,
        measured_at_x: float = 0.0,
        convection_speed: float | None = None,
        reference_x: float | None = None,
        gusts_on_tether: bool = True,
    ) -> None:
        times = _array("time", time, MAX_ABS_TIME_S, "s").ravel()
        along = _array("wind_x", wind_x, 200.0, "m/s").ravel()
        vertical = _array("wind_z", wind_z, 200.0, "m/s").ravel()
        if times.size < 2 or along.size != times.size or vertical.size != times.size:
            raise ValueError(
                f"time, wind_x, wind_z have {times.size}, {along.size}, {vertical.size} samples: "
                "expected the same number, at least 2"
            )
        steps = np.diff(times)
        if not (steps > 0.0).all():
            index = int(np.argmin(steps > 0.0)) + 1
            raise ValueError(
                f"time[{index}] = {float(times[index])!r} s after time[{index - 1}] = {float(times[index - 1])!r} s: "
                "expected strictly increasing times"
            )
        self.time = times
        self.wind_x = along
        self.wind_z = vertical
        self.measured_at_x = _number("measured_at_x", measured_at_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        span = times[-1] - times[0]
        self.mean_wind_x = float(np.trapezoid(along, times) / span)
        self.mean_wind_z = float(np.trapezoid(vertical, times) / span)
        speed = self.mean_wind_x if convection_speed is None else convection_speed
        self.convection_speed = _convection_speed(speed, "recorded wind")
        self._set_reference(reference_x, gusts_on_tether)

    def _set_reference(self, reference_x: float | None, gusts_on_tether: bool) -> None:
        """Where the gust output is taken (default: where the record was measured), and the tether switch."""
        self.reference_x = (
            self.measured_at_x
            if reference_x is None
            else _number("reference_x", reference_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        )
        if not isinstance(gusts_on_tether, bool):
            raise ValueError(f"gusts_on_tether = {gusts_on_tether!r}: expected True or False")
        self.gusts_on_tether = gusts_on_tether

    def kernel(self) -> WindKernel:
        """This record as a :class:`WindKernel` (the record's arrays are shared, not copied)."""
        return kernel_of(
            None,
            convection_speed=self.convection_speed,
            record=(self.time, self.wind_x, self.wind_z, self.measured_at_x),
            tether=0 if self.gusts_on_tether else 2,
            tether_constant=(self.mean_wind_x, self.mean_wind_z),
        )

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Wind (W_x, W_z) (m/s) at points (x, z) (m) at time ``t`` (s): the record at t - (x - x_m)/U."""
        x_array, z_array = _points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, _time(t), on_tether=False)

    def velocity_on_tether(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Wind at tether nodes: :meth:`velocity` if ``gusts_on_tether``, else the record's time-mean."""
        x_array, z_array = _points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, _time(t), on_tether=True)

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """W_z minus its record mean (m/s, + up) at ``reference_x``, at times ``t`` (s, any shape)."""
        times = _array("t", t, MAX_ABS_TIME_S, "s")
        retarded = times - (self.reference_x - self.measured_at_x) / self.convection_speed
        return _pointwise(_record_points, retarded, np.ascontiguousarray(self.time),
                          np.ascontiguousarray(self.wind_z)) - self.mean_wind_z


class StreamingWind(RecordedWind):
    """A :class:`RecordedWind` whose record grows as samples arrive: the aerostat node's ``/wind``.

    The record is measured at ``(measured_at_x, measured_at_z)`` (m; the anemometer at the anchor:
    ``(0, 0)``) and convected exactly as :class:`RecordedWind` does (``record(t - (x - x_m) / U)``,
    linear interpolation, the code is RecordedWind's), with three differences that a record still
    being written needs:

    * samples are appended one at a time (:meth:`append`); a sample not later than the last one is
      dropped (returns False);
    * before the first sample the wind is the mean wind at the measuring point (the trim's wind);
      after the last one the last sample holds, so a consumer that needs the wind up to time ``t``
      asks :meth:`covers` first (the fast mode of the aerostat node waits for it);
    * the mean wind is the configured ``mean`` (not a time-mean of the record), and with a height
      profile the record is laid on it as a disturbance:
      ``W(x, z, t) = record(...) + (U(z) - U(z_m), 0)``; with the uniform profile that is the
      record itself. With ``gusts_on_tether`` false the tether sees the mean profile only.

    ``convection_speed`` U (m/s) defaults to ``mean.speed``. :meth:`discard_before` drops samples
    no point needs any more, so a long real-time run keeps a bounded record.
    """

    def __init__(
        self,
        mean: MeanWind,
        measured_at_x: float = 0.0,
        measured_at_z: float = 0.0,
        convection_speed: float | None = None,
        reference_x: float | None = None,
        gusts_on_tether: bool = True,
        capacity: int = 4096,
    ) -> None:
        # No RecordedWind.__init__: there is no record (of at least two samples) yet.
        self.mean = mean
        self.measured_at_x = _number("measured_at_x", measured_at_x, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        self.measured_at_z = _number("measured_at_z", measured_at_z, -MAX_ABS_POSITION_M, MAX_ABS_POSITION_M)
        self.mean_wind_x = float(mean.speed_at(self.measured_at_z))
        self.mean_wind_z = 0.0
        speed = mean.speed if convection_speed is None else convection_speed
        self.convection_speed = _convection_speed(speed, "streamed wind record")
        self._set_reference(reference_x, gusts_on_tether)
        self._buffer = np.empty((3, max(int(capacity), 16)))
        self._start = 0
        self._stop = 0

    # RecordedWind reads its record from these three arrays; with no sample yet the record is the mean.
    @property
    def time(self) -> FloatArray:  # type: ignore[override]
        if self._stop == self._start:
            return np.zeros(1)
        return self._buffer[0, self._start : self._stop]

    @property
    def wind_x(self) -> FloatArray:  # type: ignore[override]
        if self._stop == self._start:
            return np.full(1, self.mean_wind_x)
        return self._buffer[1, self._start : self._stop]

    @property
    def wind_z(self) -> FloatArray:  # type: ignore[override]
        if self._stop == self._start:
            return np.full(1, self.mean_wind_z)
        return self._buffer[2, self._start : self._stop]

    def __len__(self) -> int:
        return self._stop - self._start

    @property
    def latest_time(self) -> float | None:
        """Time (s) of the last sample, or None before the first one."""
        return float(self._buffer[0, self._stop - 1]) if self._stop > self._start else None

    def covers(self, t: float) -> bool:
        """True when a sample at or after ``t`` (s) is held: the wind at the measuring point up to ``t`` is final."""
        latest = self.latest_time
        return latest is not None and latest >= float(t) - 1e-9

    def append(self, t: float, wind_x: float, wind_z: float) -> bool:
        """Add the sample ``(W_x, W_z)`` (m/s) measured at time ``t`` (s); False if ``t`` is not after the last one.

        Raises ValueError for a non-finite or out-of-range value (|W| <= 200 m/s, |t| <= 1e9 s).
        """
        time = _time(t)
        along = _number("wind_x", wind_x, -200.0, 200.0)
        vertical = _number("wind_z", wind_z, -200.0, 200.0)
        latest = self.latest_time
        if latest is not None and time <= latest:
            return False
        if self._stop == self._buffer.shape[1]:
            count = self._stop - self._start
            if count > self._buffer.shape[1] // 2:
                grown = np.empty((3, 2 * self._buffer.shape[1]))
                grown[:, :count] = self._buffer[:, self._start : self._stop]
                self._buffer = grown
            else:
                self._buffer[:, :count] = self._buffer[:, self._start : self._stop]
            self._start, self._stop = 0, count
        self._buffer[:, self._stop] = (time, along, vertical)
        self._stop += 1
        return True

    def discard_before(self, t: float) -> None:
        """Forget samples before ``t`` (s), keeping the last one at or before it (interpolation needs it)."""
        times = self._buffer[0, self._start : self._stop]
        keep_from = int(np.searchsorted(times, float(t), side="right")) - 1
        if keep_from > 0:
            self._start += keep_from

    def kernel(self) -> WindKernel:
        """The record so far as a :class:`WindKernel`, laid on the mean profile (``U(z) - U(z_m)`` added)."""
        return kernel_of(
            self.mean,
            mean_offset=self.mean_wind_x,
            convection_speed=self.convection_speed,
            record=(self.time, self.wind_x, self.wind_z, self.measured_at_x),
            tether=0 if self.gusts_on_tether else 1,
        )
