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

from .cable import (
    C_DS,
    C_EA,
    C_FLOOR,
    C_SLACK,
    EPS,
    CableProperties,
    constitutive_at,
    drift_correction_into,
    grounded_length,
    positions_into,
    uniform_wind,
)
from .jit import compiled
from .params import Params
from .statics import StaticShape, static_between
from .step import SolverSpec, StepWork, advance_level
from .tether import Tether
from .wind import WindKernel

Array = NDArray[np.float64]

SAMPLE_INTERVAL_S = 0.01
"""Statistics of a run are taken on this time grid (or on every step, if the step is shorter)."""

PROGRESS_STEPS = 2000
"""Steps taken in compiled code between two progress reports."""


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
        """Displacement (m, ground frame) of the top point from its rest position at time ``t`` (s)."""
        dx, dz, _, _ = motion_at(self.axis, self.amplitude, self.period, float(t))
        return np.array([dx, dz])

    def velocity(self, t: float) -> Array:
        """Velocity (m/s, ground frame) of the top point at time ``t`` (s)."""
        _, _, vx, vz = motion_at(self.axis, self.amplitude, self.period, float(t))
        return np.array([vx, vz])


@compiled
def motion_at(axis: int, amplitude: float, period: float, t: float) -> tuple[float, float, float, float]:
    """``(dx, dz, vx, vz)``: displacement (m) and velocity (m/s) of :class:`PrescribedMotion` at ``t`` (s)."""
    omega = 2.0 * math.pi / period
    displacement = amplitude * math.sin(2.0 * math.pi * t / period)
    velocity = amplitude * omega * math.cos(omega * t)
    if axis == 0:
        return displacement, 0.0, velocity, 0.0
    return 0.0, displacement, 0.0, velocity


@compiled
def _observe(state: Array, cable: Array, motion: Array, origin: Array, t: float, x: Array, z: Array,
             out: Array) -> None:
    """What the run records at one level: ``out = [T_top (N), T_ground (N), |top - prescribed point| (m),
    grounded length (m)]``."""
    Y = state.reshape((state.size // 4, 4))
    positions_into(Y, cable[C_DS], x, z)
    top = Y.shape[0] - 1
    out[0] = constitutive_at(Y[top, EPS], cable[C_EA], cable[C_FLOOR], cable[C_SLACK])[0]
    out[1] = constitutive_at(Y[0, EPS], cable[C_EA], cable[C_FLOOR], cable[C_SLACK])[0]
    dx, dz, _, _ = motion_at(int(motion[0]), motion[1], motion[2], t)
    out[2] = math.hypot(origin[0] + dx - x[top], origin[1] + dz - z[top])
    out[3] = grounded_length(cable, z)


@compiled
def _take_samples(t_previous: float, previous: Array, t_now: float, now: Array, sample_times: Array,
                  next_sample: NDArray[np.int64], samples: Array) -> None:
    """Every sample time at or before ``t_now`` (s), interpolated linearly between the two levels."""
    span = t_now - t_previous
    while next_sample[0] < sample_times.size and sample_times[next_sample[0]] <= t_now + 1e-9:
        k = next_sample[0]
        weight = 1.0 if span <= 0.0 else (sample_times[k] - t_previous) / span
        for i in range(previous.size):
            samples[i, k] = previous[i] + weight * (now[i] - previous[i])
        next_sample[0] += 1


@compiled
def _run_motion(spec: SolverSpec, work: StepWork, history: tuple, state: Array, time: Array, step_ends: Array,
                first: int, last: int, motion: Array, origin: Array, correction_time: float, wind: WindKernel,
                x: Array, z: Array, velocity: Array, gap: Array, correction: Array, previous: Array, now: Array,
                sample_times: Array, next_sample: NDArray[np.int64], samples: Array, iterations: NDArray[np.int64],
                same_wind: bool) -> int:
    """Steps ``first .. last - 1`` of a prescribed-motion run, sampling as they go; returns the step reached.

    Each step: the drift correction from the gap at the old level (:func:`tether_sim.cable.drift_correction_into`,
    as :meth:`~tether_sim.tether.Tether.step` does; ``gap`` (3,) and ``correction`` (2,) its scratch),
    :func:`tether_sim.step.advance_level`, then :func:`_take_samples`. A step that does not
    converge is returned (its index) for the caller to subdivide.
    """
    axis = int(motion[0])
    Y = state.reshape((state.size // 4, 4))
    positions_into(Y, spec.cable[C_DS], x, z)  # then kept by _observe: the new level's are the next step's old
    for k in range(first, last):
        t_old, t_new = time[0], step_ends[k]
        top = Y.shape[0] - 1
        dx, dz, _, _ = motion_at(axis, motion[1], motion[2], t_old)
        drift_correction_into(origin[0] + dx, origin[1] + dz, x[top], z[top], correction_time, gap, correction)
        _, _, vx, vz = motion_at(axis, motion[1], motion[2], t_new)
        velocity[0], velocity[1] = vx + correction[0], vz + correction[1]
        converged, taken, _ = advance_level(spec, work, history, state, t_old, t_new, velocity, wind,
                                              same_wind or k > first)
        iterations[0] += taken
        if not converged:
            return k
        time[0] = t_new
        _observe(state, spec.cable, motion, origin, t_new, x, z, now)
        _take_samples(t_old, previous, t_new, now, sample_times, next_sample, samples)
        previous[:] = now
    return last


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
    grounded_length_m: Array  # unstretched length of tether on the ground (0 without a ground)
    newton_iterations: int
    steps: int
    subdivisions: int

    @property
    def top_position_error_max_m(self) -> float:
        return float(np.max(self.top_position_error_m)) if self.top_position_error_m.size else 0.0

    @property
    def ground_contact_s(self) -> float:
        """Time (s) with tether on the ground, on the sample grid (each sample stands for its interval)."""
        if self.time_s.size < 2:
            return 0.0
        interval = float(self.time_s[1] - self.time_s[0])
        return interval * float(np.count_nonzero(self.grounded_length_m[1:] > 0.0))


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
    prescribed position, see :class:`~tether_sim.tether.Tether`); the top node starts with the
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
    samples = np.empty((4, n_samples))  # tension top, tension ground, top position error, grounded length
    # step k ends at exactly k dt (the last step shortened to land on the duration), so no
    # round-off sliver of a step is ever taken
    n_steps = max(1, math.ceil(duration / dt - 1e-9))
    step_ends = np.minimum(np.arange(1, n_steps + 1) * dt, duration)
    motion_array = np.array([motion.axis, motion.amplitude, motion.period], dtype=float)
    solver = tether.solver
    kernel = wind.kernel()
    x, z, velocity = np.empty(props.nodes), np.empty(props.nodes), np.empty(2)
    gap, correction = np.zeros(3), np.zeros(2)  # the drift correction's (cable.drift_correction_into)
    previous, now = np.empty(4), np.empty(4)
    time_now = np.array([tether.time])
    next_sample = np.zeros(1, dtype=np.int64)
    iterations = np.zeros(1, dtype=np.int64)
    state = tether.state
    _observe(state, props.constants(), motion_array, origin, tether.time, x, z, previous)
    _take_samples(tether.time, previous, tether.time, previous, sample_times, next_sample, samples)
    k = 0
    while k < n_steps:
        # compiled runs of up to PROGRESS_STEPS steps; Python only between them and for a step to subdivide
        last = min(k + PROGRESS_STEPS, n_steps)
        reached = _run_motion(
            solver.spec, solver.work, solver.history, state, time_now, step_ends, k, last, motion_array, origin,
            params.sim.position_correction_time, kernel, x, z, velocity, gap, correction, previous, now, sample_times,
            next_sample, samples, iterations, solver.same_wind(kernel),
        )
        tether.stats.steps += reached - k
        tether.time = float(time_now[0])
        k = reached
        if k < last:  # step k did not converge in one go: Tether.step halves it (or raises)
            t_old = tether.time
            tether.step(float(step_ends[k]) - t_old, motion.velocity, target)
            time_now[0] = tether.time
            _observe(state, props.constants(), motion_array, origin, tether.time, x, z, now)
            _take_samples(t_old, previous, tether.time, now, sample_times, next_sample, samples)
            previous[:] = now
            k += 1
        if progress is not None:
            progress(tether.time / duration)
    tether.stats.newton_iterations += int(iterations[0])
    tension_top, tension_ground, errors, grounded = samples
    return MotionResult(
        static=static,
        time_s=sample_times,
        tension_top_N=tension_top,
        tension_ground_N=tension_ground,
        top_position_error_m=errors,
        grounded_length_m=grounded,
        newton_iterations=tether.stats.newton_iterations,
        steps=tether.stats.steps,
        subdivisions=tether.stats.subdivisions,
    )
