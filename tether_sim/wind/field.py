"""The wind field the simulator and the gust node use: mean wind + gust + frozen turbulence.

* :class:`WindModel` -- what the simulator needs of any wind model (hull, tether nodes, gust
  output, compiled kernel); :class:`WindField`, :class:`SteadyWind`, and the records of
  :mod:`tether_sim.wind.records` satisfy it.
* :class:`FrozenTurbulence` -- a synthesised von Karman series frozen in the air and carried
  downwind: ``w(x, t) = w(t - (x - x0)/U)``, periodic in that retarded time (docs/model.md §3.5).
* :class:`WindField` -- :class:`~tether_sim.wind.gusts.MeanWind` + optional
  :class:`~tether_sim.wind.gusts.OneCosineGust` + optional :class:`FrozenTurbulence`, carried at one
  convection speed, the mean wind at the hull's reference height (docs/model.md §3).
* :class:`SteadyWind` -- a uniform, steady ``(W_x, W_z)`` (the tether-alone studies, calm air).

Ground frame (``x`` downwind, ``z`` up, origin at the anchor), SI units (m, s, m/s).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import Params, TurbulenceParams
from . import limits
from .gusts import MeanWind, OneCosineGust
from .kernel import SampledWind, WindKernel, _disturbance_of, kernel_of
from .spectra import TurbulenceSeries, VonKarmanSpectrum, synthesize_veers

__all__ = [
    "LONGITUDINAL_PHASE_STREAM",
    "WIND_MODELS",
    "FrozenTurbulence",
    "SteadyWind",
    "WindField",
    "WindKind",
    "WindModel",
    "convection_speed",
]

FloatArray = NDArray[np.float64]
WindKind = Literal["steady", "gust", "turbulence"]
WIND_MODELS: tuple[str, ...] = ("steady", "gust", "turbulence")
"""The wind models of the parameter tree, by the names every front end uses (the CLI's studies, the
simulation, ``gust_node``'s ``model``): the mean wind alone, the one-cosine gust of ``gust.*``, the
von Karman turbulence of ``turbulence.*``. ``gust_node`` adds 'file', a recorded wind."""


def convection_speed(mean: MeanWind, hull_z0: float | None) -> float:
    """The speed (m/s) that carries a frozen gust, turbulence or streamed record downwind.

    The one home of that choice: the mean wind at the trimmed hull's height ``hull_z0`` (m above the
    anchor; ``wind.speed`` when not known), where the hull meets the field. With the uniform profile
    it is ``wind.speed`` whatever the height.
    """
    if hull_z0 is None:
        return float(mean.speed)
    return float(mean.speed_at(limits.position("hull_z0", hull_z0)))

LONGITUDINAL_PHASE_STREAM = 1
"""Spawn key of the along-wind phases: ``SeedSequence(seed, spawn_key=(1,))``, independent of the vertical ones."""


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
        limits.convection_speed(self.convection_speed, "frozen turbulence field")
        limits.position("reference_x", self.reference_x)

    @classmethod
    def from_params(cls, turbulence: TurbulenceParams, convection_speed: float, reference_x: float) -> FrozenTurbulence:
        """The turbulence of parameter section ``turbulence``; vertical phases from ``default_rng(seed)``."""
        speed = convection_speed  # checked by synthesize_veers and the constructor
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
        return self._retarded(limits.array("x", x, limits.MAX_ABS_POSITION_M, "m"), limits.time(t))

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


@dataclass(frozen=True, eq=False)
class WindField(SampledWind):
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
    triggered: tuple[OneCosineGust, ...] = ()  # gusts added while running (gust_node's ~/trigger_gust)
    carried_at: float | None = None  # m/s, the convection speed (convection_speed()); None: the gust's or turbulence's

    def __post_init__(self) -> None:
        limits.position("reference_x", self.reference_x)
        limits.parameter("wind.gusts_on_tether", self.gusts_on_tether)

    @classmethod
    def from_params(
        cls,
        params: Params,
        hull_x0: float,
        kind: WindKind = "steady",
        hull_z0: float | None = None,
    ) -> WindField:
        """The wind of the parameter tree for a hull trimmed at ``hull_x0`` (m downwind of the anchor).

        ``kind``: 'steady' (mean wind only), 'gust' (the one-cosine gust of ``params.gust``, front at
        ``hull_x0`` at ``gust.start``) or 'turbulence' (``params.turbulence``, the hull's reference
        position sees the series itself). Gust and turbulence are carried at the mean wind at the hull's
        height ``hull_z0`` (m above the anchor) if given, else at ``wind.speed``; they equal each other
        for the uniform profile.
        """
        limits.choice("kind", kind, WIND_MODELS)
        x0 = limits.position("hull_x0", hull_x0)
        mean = MeanWind.from_params(params.wind)
        speed = convection_speed(mean, hull_z0)
        gust = turbulence = None  # both check the convection speed
        if kind == "gust":
            gust = OneCosineGust.from_params(params.gust, speed, x0)
        elif kind == "turbulence":
            turbulence = FrozenTurbulence.from_params(params.turbulence, speed, x0)
        return cls(mean, x0, gust, turbulence, params.wind.gusts_on_tether, carried_at=speed)

    @property
    def convection_speed(self) -> float:
        """The speed (m/s) that carries this field's gusts and turbulence downwind."""
        return self.kernel().convection_speed

    def with_gust(self, gust: OneCosineGust) -> WindField:
        """This field and one more one-cosine gust (its front at ``gust.reference_x`` at ``gust.onset_time``)."""
        return dataclasses.replace(self, triggered=(*self.triggered, gust))

    def mean_velocity(self, x: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Mean wind (W_x, W_z) = (U(z), 0) (m/s) at points (x, z) (m)."""
        x_array, z_array = limits.points(x, z)
        return self.mean._speed_at(z_array), np.zeros_like(x_array)

    def disturbance(self, x: ArrayLike, t: float) -> tuple[FloatArray, FloatArray]:
        """Gust + turbulence (dW_x, dW_z) (m/s) at positions ``x`` (m) and time ``t`` (s), mean wind excluded."""
        return self._disturbance(limits.array("x", x, limits.MAX_ABS_POSITION_M, "m"), limits.time(t))

    def kernel(self) -> WindKernel:
        """This field as a :class:`WindKernel` (built once; the field is immutable)."""
        cached = self.__dict__.get("_kernel")
        if cached is None:
            gusts = ((self.gust,) if self.gust is not None else ()) + self.triggered
            tether = 0 if self.gusts_on_tether else 1
            cached = kernel_of(self.mean, convection_speed=self.carried_at, gusts=gusts, turbulence=self.turbulence,
                               tether=tether)
            object.__setattr__(self, "_kernel", cached)
        return cached

    def _disturbance(self, x: FloatArray, t: float | FloatArray) -> tuple[FloatArray, FloatArray]:
        return _disturbance_of(self.kernel(), x, t)

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """Vertical gust + turbulence (m/s, + up) at the hull's reference position, at times ``t`` (s, any shape).

        The ``gust_w_mps`` output column; zeros for the mean wind alone.
        """
        times = limits.array("t", t, limits.MAX_ABS_TIME_S, "s")
        return self._disturbance(np.full(times.shape, float(self.reference_x)), times)[1]


class SteadyWind(SampledWind):
    """A steady, uniform wind ``(W_x, W_z)`` (m/s, ground frame) everywhere and at all times.

    The tether-alone studies' wind (``tether-sim cable``), and calm air for ``(0, 0)``.
    """

    def __init__(self, speed_x: float, speed_z: float = 0.0) -> None:
        self.speed_x = limits.number("wind_x", speed_x, -limits.MAX_WIND_SPEED, limits.MAX_WIND_SPEED, "m/s")
        self.speed_z = limits.number("wind_z", speed_z, -limits.MAX_WIND_SPEED, limits.MAX_WIND_SPEED, "m/s")
        self._kernel = kernel_of(None, record=(np.zeros(1), np.array([self.speed_x]), np.array([self.speed_z]), 0.0))

    def kernel(self) -> WindKernel:
        """A one-sample record: constant in space and time."""
        return self._kernel

    def vertical_gust_at_reference(self, t: ArrayLike) -> FloatArray:
        """No gust: zeros shaped like ``t``."""
        return np.zeros(np.shape(limits.array("t", t, limits.MAX_ABS_TIME_S, "s")))

