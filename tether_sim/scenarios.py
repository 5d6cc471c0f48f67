"""Runs of the tether alone: a static shape between two points, and prescribed top motions.

These are the studies behind ``tether-sim cable``; they return plain result objects (arrays,
statistics) that the command line prints and the tests check.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .cable import CableProperties, Tether, uniform_wind
from .params import Params
from .statics import StaticShape, static_between

Array = NDArray[np.float64]

SAMPLE_INTERVAL_S = 0.01
"""Statistics of a run are taken on this time grid (or on every step, if the step is shorter)."""


@dataclass(frozen=True)
class PrescribedMotion:
    """Harmonic motion of the top point from t = 0: ``r(t) = r0 + amplitude sin(2 pi t / period) e``.

    ``axis`` is 0 for surge (x, downwind) and 1 for heave (z, up); amplitude in m, period in s.
    """

    axis: int
    amplitude: float
    period: float

    def __post_init__(self) -> None:
        if self.axis not in (0, 1):
            raise ValueError(f"motion axis {self.axis!r}: expected 0 (surge, x) or 1 (heave, z)")
        if not (math.isfinite(self.amplitude) and 0.0 <= self.amplitude <= 1.0e3):
            raise ValueError(f"motion amplitude {self.amplitude!r} m: expected a number in [0, 1000]")
        if not (math.isfinite(self.period) and 0.0 < self.period <= 1.0e5):
            raise ValueError(f"motion period {self.period!r} s: expected a number in (0, 1e5]")

    def displacement(self, t: float) -> Array:
        out = np.zeros(2)
        out[self.axis] = self.amplitude * math.sin(2.0 * math.pi * t / self.period)
        return out

    def velocity(self, t: float) -> Array:
        omega = 2.0 * math.pi / self.period
        out = np.zeros(2)
        out[self.axis] = self.amplitude * omega * math.cos(omega * t)
        return out


@dataclass(frozen=True)
class Statistics:
    """Mean, standard deviation, minimum and maximum of a sampled signal."""

    mean: float
    std: float
    min: float
    max: float

    @classmethod
    def of(cls, samples: Array) -> Statistics:
        samples = np.asarray(samples, float)
        return cls(float(samples.mean()), float(samples.std()), float(samples.min()), float(samples.max()))

    def as_dict(self) -> dict[str, float]:
        return {"mean": self.mean, "std": self.std, "min": self.min, "max": self.max}


@dataclass
class MotionResult:
    """Outcome of a prescribed-motion run of the tether alone."""

    static: StaticShape
    time_s: Array  # sample times
    tension_top_N: Array
    tension_ground_N: Array
    top_position_error_m: Array  # distance between the integrated top node and the prescribed point
    newton_iterations: int
    steps: int
    subdivisions: int

    @property
    def top_position_error_max_m(self) -> float:
        return float(np.max(self.top_position_error_m)) if self.top_position_error_m.size else 0.0


def static_cable(params: Params, top: tuple[float, float], wind_speed: float) -> StaticShape:
    """The static tether from the anchor (0, 0) to ``top`` (m) in a uniform horizontal wind (m/s)."""
    props = CableProperties.from_params(params)
    return static_between(props, top, uniform_wind(wind_speed))


def run_prescribed_motion(
    params: Params,
    top: tuple[float, float],
    wind_speed: float,
    motion: PrescribedMotion | None,
    duration: float,
    progress: Callable[[float], None] | None = None,
) -> MotionResult:
    """Start from the static shape and move the top point; sample tensions every 0.01 s.

    The tether's top follows the prescribed velocity (with the drift correction towards the
    prescribed position, see :class:`~tether_sim.cable.Tether`); the top node starts with the
    motion's velocity at t = 0, so the integrated position carries no half-step offset.
    Between steps the sampled tensions are interpolated linearly in time.
    """
    if not (math.isfinite(duration) and 0.0 < duration <= 1.0e6):
        raise ValueError(f"duration {duration!r} s: expected a number in (0, 1e6]")
    props = CableProperties.from_params(params)
    wind = uniform_wind(wind_speed)
    static = static_between(props, top, wind)
    origin = np.array(top, dtype=float)
    motion = motion or PrescribedMotion(axis=1, amplitude=0.0, period=1.0)
    tether = Tether(static.Y, params, wind=wind, props=props)
    tether.set_top_velocity(motion.velocity(0.0))

    def target(t: float) -> Array:
        return origin + motion.displacement(t)

    dt = params.sim.dt
    sample_dt = min(SAMPLE_INTERVAL_S, dt)
    n_samples = math.floor(duration / sample_dt + 1e-9) + 1
    sample_times = np.arange(n_samples) * sample_dt
    tension_top = np.empty(n_samples)
    tension_ground = np.empty(n_samples)
    errors = np.empty(n_samples)

    def observe() -> tuple[float, float, float]:
        T = tether.tensions()
        x, z = tether.positions()
        gap = float(np.hypot(*(target(tether.time) - np.array([x[-1], z[-1]]))))
        return float(T[-1]), float(T[0]), gap

    # step k ends at exactly k dt (the last step shortened to land on the duration), so no
    # round-off sliver of a step is ever taken
    n_steps = max(1, math.ceil(duration / dt - 1e-9))
    step_ends = np.minimum(np.arange(1, n_steps + 1) * dt, duration)
    previous_time = tether.time
    previous = observe()
    sample = 0
    for k in range(n_steps + 1):
        current = observe() if tether.time > previous_time else previous
        # take every sample at or before the current time, interpolating between two levels
        while sample < n_samples and sample_times[sample] <= tether.time + 1e-9:
            span = tether.time - previous_time
            weight = 1.0 if span <= 0.0 else (sample_times[sample] - previous_time) / span
            values = [p + weight * (c - p) for p, c in zip(previous, current, strict=True)]
            tension_top[sample], tension_ground[sample], errors[sample] = values
            sample += 1
        if k == n_steps:
            break
        previous_time, previous = tether.time, current
        tether.step(float(step_ends[k]) - tether.time, motion.velocity, target)
        if progress is not None:
            progress(tether.time / duration)
    return MotionResult(
        static=static,
        time_s=sample_times,
        tension_top_N=tension_top,
        tension_ground_N=tension_ground,
        top_position_error_m=errors,
        newton_iterations=tether.stats.newton_iterations,
        steps=tether.stats.steps,
        subdivisions=tether.stats.subdivisions,
    )
