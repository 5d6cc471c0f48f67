"""The mean wind ``U(z)`` and the one-cosine discrete gust, a frozen pattern carried downwind.

* :class:`MeanWind` -- horizontal, along +x: uniform (the note) or the power law
  ``U(z) = U (max(z, z_min) / z_ref)^a`` (docs/model.md §3.1).
* :func:`one_cosine_profile`, :class:`OneCosineGust` -- the note's Eq. 24,
  ``W_z = U_de/2 (1 - cos(2 pi s / H))`` for ``0 <= s <= H``, at the penetration
  ``s = U (t - t0) - (x - x0)`` of a pattern frozen in the air and carried at ``U`` (docs/model.md §3.2).

Ground frame (``x`` downwind, ``z`` up, origin at the anchor), SI units. The parameter-backed values
are checked by the table's specs (``wind.*``, ``gust.speed``, ``gust.length``); the others by the
plausibility limits of :mod:`tether_sim.wind.limits`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import GustParams, WindParams
from . import limits
from .kernel import _disturbance_of, _mean_at_heights, _one_cosine_points, _pointwise, kernel_of

__all__ = ["MeanWind", "OneCosineGust", "one_cosine_profile"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class MeanWind:
    """Horizontal mean wind along +x of the ground frame (m/s), a function of height only.

    ``profile == "uniform"``: ``U(z) = speed`` everywhere (the note). ``"power_law"``:
    ``U(z) = speed * (max(z, minimum_height) / reference_height) ** exponent``, ``z`` in metres
    above the anchor; the clip keeps the anchor (``z = 0``) and points below it finite and positive.
    Each field is checked by its parameter's spec (``wind.speed``, ``wind.profile``, ...).
    """

    speed: float  # m/s, at reference_height (everywhere if uniform)
    profile: Literal["uniform", "power_law"] = "uniform"
    exponent: float = 0.0  # -, power-law exponent a
    reference_height: float = 1.0  # m above the anchor
    minimum_height: float = 1.0  # m above the anchor, the power law's lower clip

    def __post_init__(self) -> None:
        limits.parameter("wind.speed", self.speed)
        limits.parameter("wind.profile", self.profile)
        limits.parameter("wind.profile_exponent", self.exponent)
        limits.parameter("wind.profile_reference_height", self.reference_height)
        limits.parameter("wind.profile_minimum_height", self.minimum_height)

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
        heights = limits.array("z", z, limits.MAX_ABS_POSITION_M, "m")
        return self._speed_at(heights)

    def _speed_at(self, heights: FloatArray) -> FloatArray:
        profile = 0 if self.profile == "uniform" else 1
        return _pointwise(
            _mean_at_heights, heights, profile, float(self.speed), float(self.exponent),
            float(self.reference_height), float(self.minimum_height),
        )


def one_cosine_profile(penetration: ArrayLike, peak_speed: float, length: float) -> FloatArray:
    """Eq. 24: ``U_de/2 (1 - cos(2 pi s / H))`` for ``0 <= s <= H``, else 0 (m/s, vertical, + up).

    ``penetration`` s (m) is the distance travelled into the gust; ``peak_speed`` U_de (m/s,
    ``gust.speed``), reached at ``s = H/2``; ``length`` H (m, ``gust.length``) > 0.
    """
    s = limits.array("penetration", penetration, limits.MAX_ABS_PENETRATION_M, "m")
    peak = limits.parameter("gust.speed", peak_speed)
    gust_length = limits.parameter("gust.length", length)
    return _one_cosine(s, peak, gust_length)


def _one_cosine(s: FloatArray, peak: float, length: float) -> FloatArray:
    return _pointwise(_one_cosine_points, s, float(peak), float(length))


@dataclass(frozen=True)
class OneCosineGust:
    """A one-cosine vertical gust, frozen and convected downwind at ``convection_speed``.

    Penetration ``s(x, t) = U (t - t0) - (x - x0)`` (m): the front reaches ``x0`` (the hull's trimmed
    reference position, m downwind of the anchor) at ``t0`` (s), any point ``x`` at
    ``t0 + (x - x0)/U``; the gust has passed a fixed point after ``H / U`` seconds. ``peak_speed``
    and ``length`` are checked as ``gust.speed`` and ``gust.length``; ``onset_time`` is a time, not
    ``gust.start`` (the gust node triggers gusts at the current time, and a field referenced
    elsewhere than at the hull shifts the onset), so it has the plausibility limit of times.
    """

    peak_speed: float  # m/s, U_de, + up
    length: float  # m, H
    onset_time: float  # s, t0: gust front at reference_x
    reference_x: float  # m, x0
    convection_speed: float  # m/s, U > 0

    def __post_init__(self) -> None:
        limits.parameter("gust.speed", self.peak_speed)
        limits.parameter("gust.length", self.length)
        limits.time(self.onset_time, "onset_time")
        limits.position("reference_x", self.reference_x)
        limits.convection_speed(self.convection_speed, "discrete gust")

    @classmethod
    def from_params(cls, gust: GustParams, convection_speed: float, reference_x: float) -> OneCosineGust:
        """The gust of parameter section ``gust``, front at ``reference_x`` (m) at ``gust.start`` (s)."""
        return cls(gust.speed, gust.length, gust.start, reference_x, convection_speed)

    @property
    def passage_time(self) -> float:
        """Time (s) the gust takes to pass a fixed point: H / U."""
        return self.length / self.convection_speed

    def penetration(self, x: ArrayLike, t: float) -> FloatArray:
        """Penetration distance s (m) into the gust at positions ``x`` (m, ground frame) and time ``t`` (s)."""
        return self._penetration(limits.array("x", x, limits.MAX_ABS_POSITION_M, "m"), limits.time(t))

    def vertical(self, x: ArrayLike, t: float) -> FloatArray:
        """Vertical gust velocity W_z (m/s, + up) at positions ``x`` (m) and time ``t`` (s)."""
        return self._vertical(limits.array("x", x, limits.MAX_ABS_POSITION_M, "m"), limits.time(t))

    def _penetration(self, x: FloatArray, t: float) -> FloatArray:
        return self.convection_speed * (t - self.onset_time) - (x - self.reference_x)

    def _vertical(self, x: FloatArray, t: float | FloatArray) -> FloatArray:
        return _disturbance_of(kernel_of(gusts=(self,)), x, t)[1]
