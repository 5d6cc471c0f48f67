"""A wind model as flat numbers for compiled code, and the compiled point evaluations of every wind formula.

:class:`WindKernel` is what the compiled step (:mod:`tether_sim.step`, :mod:`tether_sim.cable`) sees
of a wind model: mean profile, one-cosine gust, frozen turbulence series and a convected record as
floats and arrays (:func:`kernel_of` assembles it; every model's ``kernel()`` calls it).
:func:`winds_into` evaluates it at a set of points; :func:`mean_speed_at`, :func:`one_cosine_at`,
:func:`periodic_sample` and :func:`record_sample` are the one implementation of each formula
(docs/model.md §3.1, §3.2, §3.4, §3.5), compiled by :func:`tether_sim.jit.compiled`. Nothing here
checks its inputs: the public classes of :mod:`tether_sim.wind` do (:mod:`tether_sim.wind.limits`).

Ground frame (``x`` downwind, ``z`` up, origin at the anchor), SI units: m, s, m/s.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..jit import compiled
from . import limits

__all__ = [
    "SampledWind",
    "WindKernel",
    "kernel_of",
    "mean_speed_at",
    "one_cosine_at",
    "periodic_sample",
    "record_sample",
    "sample_wind",
    "wind_at_times",
    "winds_into",
]

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------------------------
# Point evaluations: the one implementation of every wind formula, compiled (tether_sim.jit)
# --------------------------------------------------------------------------------------------
# The model classes (gusts, spectra, field, records) check their inputs and call these; the compiled
# step calls them directly, through a WindKernel, at every tether node of every Newton iterate.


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
    gust: NDArray[np.float64]  # [peak (m/s), length (m), onset time (s), reference x (m)] per gust, flat; or empty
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


# What kernel_of reads of the model pieces (tether_sim.wind.gusts.MeanWind, .OneCosineGust,
# tether_sim.wind.field.FrozenTurbulence, tether_sim.wind.spectra.TurbulenceSeries): the modules that
# define them build their kernels here, so this module names only the attributes it reads.
class MeanProfile(Protocol):
    """A mean wind profile (:class:`tether_sim.wind.MeanWind`)."""

    profile: str  # 'uniform' or the power law
    speed: float  # m/s
    exponent: float  # -
    reference_height: float  # m
    minimum_height: float  # m


class GustPulse(Protocol):
    """A one-cosine gust (:class:`tether_sim.wind.OneCosineGust`)."""

    peak_speed: float  # m/s
    length: float  # m
    onset_time: float  # s
    reference_x: float  # m
    convection_speed: float  # m/s


class PeriodicSeries(Protocol):
    """A periodic sampled series (:class:`tether_sim.wind.TurbulenceSeries`)."""

    _wrapped: FloatArray  # one period of samples + the first again, m/s
    sample_spacing: float  # s
    period: float  # s


class FrozenField(Protocol):
    """Frozen turbulence (:class:`tether_sim.wind.FrozenTurbulence`)."""

    vertical: PeriodicSeries
    longitudinal: PeriodicSeries | None
    convection_speed: float  # m/s
    reference_x: float  # m


def kernel_of(
    mean: MeanProfile | None = None,
    *,
    mean_offset: float = 0.0,
    convection_speed: float | None = None,
    gusts: Sequence[GustPulse] = (),
    turbulence: FrozenField | None = None,
    record: tuple[FloatArray, FloatArray, FloatArray, float] | None = None,
    tether: int = 0,
    tether_constant: tuple[float, float] = (0.0, 0.0),
) -> WindKernel:
    """Assemble a :class:`WindKernel` from the pieces of a wind model (see the classes' ``kernel``).

    ``convection_speed`` (m/s) carries gusts, turbulence and a record alike (one speed per field);
    by default the turbulence's, else the first gust's.
    """
    speed = convection_speed
    vertical = longitudinal = _EMPTY
    v_spacing = v_period = l_spacing = l_period = 1.0
    turbulence_x = 0.0
    if turbulence is not None:
        series = turbulence.vertical
        vertical, v_spacing, v_period = series._wrapped, series.sample_spacing, series.period
        turbulence_x = turbulence.reference_x
        speed = turbulence.convection_speed if speed is None else speed
        if turbulence.longitudinal is not None:
            along = turbulence.longitudinal
            longitudinal, l_spacing, l_period = along._wrapped, along.sample_spacing, along.period
    gust_array = _EMPTY
    if gusts:
        gust_array = np.array([[g.peak_speed, g.length, g.onset_time, g.reference_x] for g in gusts]).ravel()
        speed = gusts[0].convection_speed if speed is None else speed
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
        convection_speed=1.0 if speed is None else float(speed),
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
    gusts = k.gust.size // 4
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
        for g in range(gusts):
            peak, length, onset, gust_x = k.gust[4 * g], k.gust[4 * g + 1], k.gust[4 * g + 2], k.gust[4 * g + 3]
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


class SampledWind(ABC):
    """What every wind model does with its :meth:`kernel`: the wind at points, for the hull or the tether.

    A model defines ``kernel()``; this gives it :meth:`velocity` (what the hull sees) and
    :meth:`velocity_on_tether` (what the tether nodes see: the same, or the mean wind if the model's
    gusts are kept off the tether), both checking their inputs once, here.
    """

    @abstractmethod
    def kernel(self) -> WindKernel:
        """The model as a :class:`WindKernel` (each model builds its own)."""

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """The wind (W_x, W_z) (m/s, ground frame) at points (x, z) (m, broadcastable) at time ``t`` (s)."""
        x_array, z_array = limits.points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, limits.time(t), on_tether=False)

    def velocity_on_tether(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """The wind (m/s) the tether nodes at (x, z) (m) see at ``t`` (s) (the model's ``tether`` rule)."""
        x_array, z_array = limits.points(x, z)
        return sample_wind(self.kernel(), x_array, z_array, limits.time(t), on_tether=True)
