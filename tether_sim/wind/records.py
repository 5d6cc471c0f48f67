"""Measured wind records, frozen and carried downwind: a fixed record, and one that grows as it streams in.

A record ``(t, W_x, W_z)`` measured at one ``x`` (an anemometer at the anchor: ``x = 0``) is
convected as the gust and the turbulence are: ``W(x, t) = record(t - (x - x_m) / U)``, linearly
interpolated, the end samples holding outside it (docs/model.md §3.5).

* :class:`WindRecord` -- the samples: strictly increasing times and the two components, in one
  buffer that can grow at its end and be trimmed at its start.
* :class:`RecordedWind` -- a whole record (a CSV file, a bag's ``/wind``).
* :class:`StreamingWind` -- the aerostat node's ``/wind``, sample by sample, laid on the mean profile.

Both models hold a :class:`WindRecord` and build their own :class:`~tether_sim.wind.kernel.WindKernel`;
neither derives from the other. Ground frame, SI units (s, m, m/s).
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import limits
from .gusts import MeanWind, OneCosineGust
from .kernel import SampledWind, WindKernel, _pointwise, _record_points, kernel_of

__all__ = ["RecordedWind", "StreamingWind", "WindRecord"]

FloatArray = NDArray[np.float64]


class WindRecord:
    """Wind samples ``(t, W_x, W_z)`` (s, m/s, m/s) with strictly increasing ``t``, in one growable buffer.

    :meth:`append` adds a sample at the end (doubling the buffer when it is full and more than half
    used, else moving the samples to its start); :meth:`discard_before` drops samples from the start.
    :attr:`time`, :attr:`wind_x`, :attr:`wind_z` are views of the samples held (contiguous, not
    copies). The values are trusted: :class:`RecordedWind` and :class:`StreamingWind` check them.
    """

    def __init__(self, capacity: int = 4096) -> None:
        self._buffer = np.empty((3, max(int(capacity), 16)))
        self._start = 0
        self._stop = 0

    @classmethod
    def of(cls, time: FloatArray, wind_x: FloatArray, wind_z: FloatArray) -> WindRecord:
        """A record holding these samples (same length, ``time`` strictly increasing)."""
        record = cls(0)
        record._buffer = np.vstack((time, wind_x, wind_z))
        record._stop = time.size
        return record

    def __len__(self) -> int:
        return self._stop - self._start

    @property
    def time(self) -> FloatArray:
        """Sample times (s)."""
        return self._buffer[0, self._start : self._stop]

    @property
    def wind_x(self) -> FloatArray:
        """W_x (m/s) at the sample times."""
        return self._buffer[1, self._start : self._stop]

    @property
    def wind_z(self) -> FloatArray:
        """W_z (m/s) at the sample times."""
        return self._buffer[2, self._start : self._stop]

    @property
    def latest_time(self) -> float | None:
        """Time (s) of the last sample, or None when empty."""
        return float(self._buffer[0, self._stop - 1]) if self._stop > self._start else None

    def append(self, t: float, wind_x: float, wind_z: float) -> bool:
        """Add the sample at time ``t`` (s); False (and nothing added) if ``t`` is not after the last one."""
        latest = self.latest_time
        if latest is not None and t <= latest:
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
        self._buffer[:, self._stop] = (t, wind_x, wind_z)
        self._stop += 1
        return True

    def discard_before(self, t: float) -> None:
        """Forget samples before ``t`` (s), keeping the last one at or before it (interpolation needs it)."""
        keep_from = int(np.searchsorted(self.time, float(t), side="right")) - 1
        if keep_from > 0:
            self._start += keep_from


def _record_gust(model: RecordedWind | StreamingWind, t: ArrayLike) -> FloatArray:
    """W_z minus the model's mean W_z (m/s) at its ``reference_x`` at times ``t`` (s): the record at t - (x - x_m)/U."""
    times = limits.array("t", t, limits.MAX_ABS_TIME_S, "s")
    retarded = times - (model.reference_x - model.measured_at_x) / model.convection_speed
    return _pointwise(_record_points, retarded, np.ascontiguousarray(model.time),
                      np.ascontiguousarray(model.wind_z)) - model.mean_wind_z


def _reference_x(reference_x: float | None, measured_at_x: float) -> float:
    """Where the gust output is taken (m): ``reference_x``, by default where the record was measured."""
    return measured_at_x if reference_x is None else limits.position("reference_x", reference_x)


class RecordedWind(SampledWind):
    """A measured wind record, frozen and carried downwind: ``W(x, t) = record(t - (x - measured_at_x) / U)``.

    ``time`` (s, strictly increasing), ``wind_x``, ``wind_z`` (m/s, ground frame) measured at
    ``measured_at_x`` (m; an anemometer at the anchor: 0). Linear interpolation in time; before the
    record's start and after its end the first and last samples hold. The record applies at every
    height (no profile). ``convection_speed`` U (m/s) defaults to the record's time-mean W_x. The
    mean wind (what the tether sees when ``gusts_on_tether`` is false) is the record's time-mean
    (W_x, W_z); the vertical gust reported at ``reference_x`` (m, the hull; default
    ``measured_at_x``) is W_z minus its time-mean. Times within ``|t| <= 1e9`` s, velocities within
    ``|W| <= 200`` m/s (:mod:`tether_sim.wind.limits`).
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
        times = limits.array("time", time, limits.MAX_ABS_TIME_S, "s").ravel()
        along = limits.array("wind_x", wind_x, limits.MAX_WIND_SPEED, "m/s").ravel()
        vertical = limits.array("wind_z", wind_z, limits.MAX_WIND_SPEED, "m/s").ravel()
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
        self.record = WindRecord.of(times, along, vertical)
        self.triggered: tuple[OneCosineGust, ...] = ()  # gusts added on top (gust_node's ~/trigger_gust)
        self.measured_at_x = limits.position("measured_at_x", measured_at_x)
        span = times[-1] - times[0]
        self.mean_wind_x = float(np.trapezoid(along, times) / span)
        self.mean_wind_z = float(np.trapezoid(vertical, times) / span)
        speed = self.mean_wind_x if convection_speed is None else convection_speed
        self.convection_speed = limits.convection_speed(speed, "recorded wind")
        self.reference_x = _reference_x(reference_x, self.measured_at_x)
        self.gusts_on_tether: bool = limits.parameter("wind.gusts_on_tether", gusts_on_tether)

    @property
    def time(self) -> FloatArray:
        """Sample times (s)."""
        return self.record.time

    @property
    def wind_x(self) -> FloatArray:
        """W_x (m/s) at the sample times."""
        return self.record.wind_x

    @property
    def wind_z(self) -> FloatArray:
        """W_z (m/s) at the sample times."""
        return self.record.wind_z

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> RecordedWind:
        """A record measured at the anchor, from a CSV (``t_s, wind_x_mps, wind_z_mps``, a header line)
        or the ``/wind`` topic of an MCAP bag, starting at t = 0 (its first sample).

        Raises ValueError naming the file and what is wrong with it.
        """
        source = Path(path)
        if not source.is_file():
            raise ValueError(f"file = {str(path)!r}: no such file")
        if source.suffix == ".mcap":
            from ..bag import BagError, decode, read_bag  # only the bag reader needs mcap

            rows = []
            try:
                for m in read_bag(source, ["/wind"]):
                    msg = decode(m.type, m.data)
                    rows.append((msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, msg.vector.x, msg.vector.z))
            except BagError as exc:
                raise ValueError(f"file = {str(path)!r}: {exc}") from None
            table = np.array(rows, dtype=float).reshape(-1, 3)
        else:
            try:
                table = np.loadtxt(source, delimiter=",", skiprows=1, ndmin=2)
            except ValueError as exc:
                columns = "t_s, wind_x_mps, wind_z_mps"
                raise ValueError(f"file = {str(path)!r}: expected CSV columns {columns}: {exc}") from None
        if table.shape[0] < 2 or table.shape[1] < 3:
            raise ValueError(f"file = {str(path)!r}: needs at least two samples of t_s, wind_x_mps, wind_z_mps")
        try:
            return cls(table[:, 0] - table[0, 0], table[:, 1], table[:, 2], measured_at_x=0.0)
        except ValueError as exc:
            raise ValueError(f"file = {str(path)!r}: {exc}") from None

    def with_gust(self, gust: OneCosineGust) -> RecordedWind:
        """This record and a one-cosine gust on top (carried at the record's convection speed)."""
        added = copy.copy(self)
        added.triggered = (*self.triggered, gust)
        return added

    def kernel(self) -> WindKernel:
        """This record as a :class:`WindKernel` (the record's arrays are shared, not copied)."""
        return kernel_of(
            None,
            convection_speed=self.convection_speed,
            gusts=self.triggered,
            record=(self.time, self.wind_x, self.wind_z, self.measured_at_x),
            tether=0 if self.gusts_on_tether else 2,
            tether_constant=(self.mean_wind_x, self.mean_wind_z),
        )

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """W_z minus its record mean (m/s, + up) at ``reference_x``, at times ``t`` (s, any shape)."""
        return _record_gust(self, t)


class StreamingWind(SampledWind):
    """A wind record that grows as samples arrive, convected as :class:`RecordedWind`'s: the aerostat node's ``/wind``.

    The record is measured at ``(measured_at_x, measured_at_z)`` (m; the anemometer at the anchor:
    ``(0, 0)``) and convected as a :class:`RecordedWind` is (``record(t - (x - x_m) / U)``, linear
    interpolation, the same compiled evaluation), with three differences that a record still being
    written needs:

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
    no point needs any more, so a long real-time run keeps a bounded record. ``capacity``: samples
    the buffer holds before it first grows.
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
        if not isinstance(mean, MeanWind):
            raise ValueError(f"mean = {mean!r}: expected a MeanWind")
        self.mean = mean
        self.measured_at_x = limits.position("measured_at_x", measured_at_x)
        self.measured_at_z = limits.position("measured_at_z", measured_at_z)
        self.mean_wind_x = float(mean.speed_at(self.measured_at_z))
        self.mean_wind_z = 0.0
        speed = mean.speed if convection_speed is None else convection_speed
        self.convection_speed = limits.convection_speed(speed, "streamed wind record")
        self.reference_x = _reference_x(reference_x, self.measured_at_x)
        self.gusts_on_tether: bool = limits.parameter("wind.gusts_on_tether", gusts_on_tether)
        self.record = WindRecord(limits.number("capacity", capacity, 1, None, kind=int))
        self._kernel: WindKernel | None = None  # the kernel of the record as it stands (kernel); None: rebuild

    # With no sample yet the record is the mean wind at the measuring point, one sample at t = 0.
    @property
    def time(self) -> FloatArray:
        """Sample times (s); ``[0]`` before the first sample."""
        return self.record.time if len(self.record) else np.zeros(1)

    @property
    def wind_x(self) -> FloatArray:
        """W_x (m/s) at the sample times; the mean wind at the measuring point before the first sample."""
        return self.record.wind_x if len(self.record) else np.full(1, self.mean_wind_x)

    @property
    def wind_z(self) -> FloatArray:
        """W_z (m/s) at the sample times; 0 before the first sample."""
        return self.record.wind_z if len(self.record) else np.full(1, self.mean_wind_z)

    def __len__(self) -> int:
        return len(self.record)

    @property
    def latest_time(self) -> float | None:
        """Time (s) of the last sample, or None before the first one."""
        return self.record.latest_time

    def covers(self, t: float) -> bool:
        """True when a sample at or after ``t`` (s) is held: the wind at the measuring point up to ``t`` is final."""
        latest = self.latest_time
        return latest is not None and latest >= float(t) - 1e-9

    def append(self, t: float, wind_x: float, wind_z: float) -> bool:
        """Add the sample ``(W_x, W_z)`` (m/s) measured at time ``t`` (s); False if ``t`` is not after the last one.

        Raises ValueError for a non-finite or out-of-range value (|W| <= 200 m/s, |t| <= 1e9 s).
        """
        speed = limits.MAX_WIND_SPEED
        if (type(t) is float and type(wind_x) is float and type(wind_z) is float  # else (bool, numpy): checks
                and abs(t) <= limits.MAX_ABS_TIME_S and abs(wind_x) <= speed and abs(wind_z) <= speed):
            # the common case, checked inline (a NaN fails the comparisons): the node appends 50 samples a second
            time, along, vertical = t, wind_x, wind_z
        else:  # the checks that name the bad value and its range
            time = limits.time(t)
            along = limits.number("wind_x", wind_x, -speed, speed, "m/s")
            vertical = limits.number("wind_z", wind_z, -speed, speed, "m/s")
        added = self.record.append(time, along, vertical)
        if added:
            self._kernel = None
        return added

    def discard_before(self, t: float) -> None:
        """Forget samples before ``t`` (s), keeping the last one at or before it (interpolation needs it)."""
        self.record.discard_before(t)
        self._kernel = None

    def kernel(self) -> WindKernel:
        """The record so far as a :class:`WindKernel`, laid on the mean profile (``U(z) - U(z_m)`` added).

        The same kernel object until the record changes (:meth:`append`, :meth:`discard_before`): a step
        and its telemetry share one, and the stepper knows an unchanged wind by its identity."""
        if self._kernel is None:
            self._kernel = self._build_kernel()
        return self._kernel

    def _build_kernel(self) -> WindKernel:
        return kernel_of(
            self.mean,
            mean_offset=self.mean_wind_x,
            convection_speed=self.convection_speed,
            record=(self.time, self.wind_x, self.wind_z, self.measured_at_x),
            tether=0 if self.gusts_on_tether else 1,
        )

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """W_z (m/s, + up) of the record at ``reference_x`` at times ``t`` (s, any shape); 0 before the first sample."""
        return _record_gust(self, t)
