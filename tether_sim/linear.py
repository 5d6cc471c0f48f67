"""Small disturbances about trim: the linearised coupled step, its modes, and the tether's answer to gusts.

The coupled step of :class:`tether_sim.system.CoupledSystem` maps the whole state
``z^k = [Y_0 .. Y_{N-1}, X]`` (tether nodes, then the hull) to ``z^{k+1}``; it also reads the
vertical gust at both time levels, at the hull and, with ``wind.gusts_on_tether``, at every tether
node. About the trimmed state (a fixed point of the map in the mean wind) it is linearised by central
differences, one unknown and one gust input at a time:

    dz^{k+1} = A dz^k + sum_i (B_old,i w_i^k + B_new,i w_i^{k+1})

Input ``i`` is the vertical gust (m/s, + up) at the hull or at tether node ``j``. A frozen field
carried downwind at the mean wind U gives node j the hull's gust delayed by
``tau_j = (x_j - x_hull) / U`` (negative upwind of the hull): ``w_j(t) = w_hull(t - tau_j)``, the same
Taylor hypothesis as :class:`tether_sim.wind.FrozenTurbulence`.

Transfer function. For a harmonic gust at the hull, ``w_hull = Re(W e^{i omega t})``, the periodic
response of an output ``y = c . z`` (the tether tension at the top or at the anchor) is
``Re(H(omega) W e^{i omega t})`` with

    H(omega) = c (E I - A)^{-1} sum_i (B_old,i + E B_new,i) e^{-i omega tau_i},   E = e^{i omega dt}.

It is the transfer function of the discrete scheme itself (step, theta, grid), not of a continuous
idealisation, so it is what a time-domain run gives in the small-gust limit.

Spectral standard deviation. Veers' series is ``sum_k sqrt(2 S(omega_k) d_omega) cos(omega_k t + psi_k)``
on the run's harmonic grid (:func:`tether_sim.wind.harmonic_band`). Over one whole period the
cross terms between harmonics average to zero whatever the phases, so the sample variance of the
gust is ``sum_k S(omega_k) d_omega`` and that of the linear response ``sum_k |H(omega_k)|^2
S(omega_k) d_omega``: the standard deviation of a turbulence run's tether reaction, predicted without
a run and without sampling scatter, to the extent the response is linear and the start from trim
(which a run includes and this excludes) is short against the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .cable import EPS, constitutive
from .params import Params
from .system import CoupledSystem, TrimState
from .wind import MeanWind, VonKarmanSpectrum, WindKernel, harmonic_band, kernel_of, sample_wind

Array = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

__all__ = [
    "GUST_STEP_MPS",
    "MAX_MODAL_CONDITION",
    "LinearisedStep",
    "Mode",
    "SpectralEstimate",
    "linearise",
    "spectral_tension",
    "trim_modes",
]

MAX_MODAL_CONDITION = 1.0e8
"""Condition number of A's eigenvector matrix above which :meth:`LinearisedStep.response` solves
directly instead of summing modes (measured ~1e4 at the defaults)."""

GUST_STEP_MPS = 1.0e-4
"""Size (m/s) of the gust perturbation of the central differences: small against any gust of
interest, large against the Newton tolerance's effect on the state (the map is smooth in it)."""


@dataclass(frozen=True)
class Mode:
    """One eigenmode of the linearised coupled step: growth rate (1/s; > 0 grows) and frequency (Hz)."""

    growth_rate_per_s: float
    frequency_hz: float

    @property
    def damping_ratio(self) -> float:
        omega = 2.0 * math.pi * self.frequency_hz
        size = math.hypot(self.growth_rate_per_s, omega)
        return -self.growth_rate_per_s / size if size > 0.0 else 0.0


class _GustInputWind:
    """The mean wind plus a vertical gust ``a + b (t - t0)`` (m/s) at the hull or at one tether node.

    A :class:`tether_sim.wind.WindModel` used only to take the derivatives of the step with respect
    to the gust at its two levels: ``a`` is the gust at the old level (``t0``), ``a + b dt`` at the new one.
    """

    def __init__(self, mean: MeanWind) -> None:
        self.mean = mean
        self.target: int | None = None  # None: the hull; j: tether node j
        self.a = 0.0
        self.b = 0.0
        self.t0 = 0.0
        self._mean_kernel = kernel_of(mean)

    def kernel(self) -> WindKernel:
        """The mean wind with the probe gust at its target (:class:`tether_sim.wind.WindKernel`)."""
        target = -1 if self.target is None else int(self.target)
        return self._mean_kernel._replace(probe_target=target, probe_a=float(self.a), probe_b=float(self.b),
                                          probe_t0=float(self.t0))

    def velocity(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[Array, Array]:
        x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        return sample_wind(self.kernel(), x, z, t, on_tether=False)

    def velocity_on_tether(self, x: ArrayLike, z: ArrayLike, t: float) -> tuple[Array, Array]:
        x, z = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(z, dtype=float))
        return sample_wind(self.kernel(), x, z, t, on_tether=True)

    def vertical_gust_at_reference(self, t: ArrayLike) -> Array:
        return np.zeros(np.shape(t))


@dataclass(frozen=True)
class LinearisedStep:
    """The coupled step linearised about trim (module docstring); SI units, ground frame.

    ``transition`` is A (n x n, n = 4 N + 6); ``gust_old``/``gust_new`` are B_old/B_new (n x m), one
    column per gust input: the hull first, then tether nodes 0 .. N-1 if gusts act on the tether;
    ``delays_s`` their delays tau (s). ``outputs`` maps 'tension_top' and 'tension_ground' to their
    rows c (N per unit of each unknown).
    """

    transition: Array
    gust_old: Array
    gust_new: Array
    delays_s: Array
    outputs: dict[str, Array]
    dt: float
    trim: TrimState

    @cached_property
    def _eigen(self) -> tuple[ComplexArray, ComplexArray]:
        return np.linalg.eig(self.transition)

    def modes(self) -> list[Mode]:
        """Eigenmodes of A, least damped first; modes beyond the step's Nyquist frequency are not resolved."""
        eigenvalues = self._eigen[0]
        modes = [
            Mode(math.log(abs(lam)) / self.dt, abs(math.atan2(lam.imag, lam.real)) / (2.0 * math.pi * self.dt))
            for lam in eigenvalues
            if abs(lam) > 0.0
        ]
        return sorted(modes, key=lambda m: -m.growth_rate_per_s)

    def response(self, frequency_hz: ArrayLike, output: str = "tension_top") -> ComplexArray:
        """H(omega) (N per m/s of vertical gust at the hull) at ``frequency_hz`` (Hz, >= 0), periodic response.

        Raises ValueError if the trim is dynamically unstable (no periodic response exists).
        """
        if output not in self.outputs:
            raise ValueError(f"output = {output!r}: expected one of {sorted(self.outputs)}")
        if self.gust_old.shape[1] == 0:
            raise ValueError("this linearisation has no gust inputs (linearise(..., gust_inputs=False))")
        frequency = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        if not np.all(np.isfinite(frequency)) or np.any(frequency < 0.0):
            raise ValueError("frequency_hz: expected finite frequencies >= 0 Hz")
        eigenvalues, vectors = self._eigen
        if np.max(np.abs(eigenvalues)) >= 1.0:
            worst = self.modes()[0]
            raise ValueError(
                f"the trim is dynamically unstable (a {worst.frequency_hz:.3g} Hz mode grows at "
                f"{worst.growth_rate_per_s:.3g} 1/s): a gust response has no periodic steady state"
            )
        omega = 2.0 * math.pi * frequency
        shift = np.exp(1j * omega * self.dt)  # E
        delay = np.exp(-1j * np.outer(omega, self.delays_s))  # (K, m)
        row = self.outputs[output]
        if np.linalg.cond(vectors) > MAX_MODAL_CONDITION:
            # nearly defective A: the modal sum loses digits; solve (E I - A) x = forcing per frequency
            eye = np.eye(self.transition.shape[0])
            forcing = delay @ self.gust_old.T + shift[:, None] * (delay @ self.gust_new.T)  # (K, n)
            solves = (np.linalg.solve(e * eye - self.transition, f) for e, f in zip(shift, forcing, strict=True))
            return np.array([row @ x for x in solves])
        inverse = np.linalg.inv(vectors)
        modal_old, modal_new = inverse @ self.gust_old, inverse @ self.gust_new  # (n, m)
        modal_forcing = delay @ modal_old.T + shift[:, None] * (delay @ modal_new.T)  # (K, n)
        return (modal_forcing / (shift[:, None] - eigenvalues[None, :])) @ (row @ vectors)


def linearise(params: Params, *, relative_step: float = 1e-6, gust_inputs: bool = True) -> LinearisedStep:
    """Linearise the coupled step of ``params`` about its trim (module docstring).

    Each unknown is perturbed by ``relative_step`` times its Newton scale
    (:attr:`CoupledSystem.unknown_scales`), each gust input by :data:`GUST_STEP_MPS`. About 2 (n + 2 m)
    coupled steps: a few seconds at the default 51 nodes. ``gust_inputs=False`` skips the gust
    columns (modes only).
    """
    mean = MeanWind.from_params(params.wind)
    wind = _GustInputWind(mean)
    system = CoupledSystem.at_trim(params, wind=wind)
    z_trim = system.state_vector
    scales = system.unknown_scales
    dt = system.sim.dt

    def step_from(z: Array) -> Array:
        system.reset()
        system.state_vector = z
        system.step()
        return system.state_vector

    def gust_step(target: int | None, a: float, b: float) -> Array:
        wind.target, wind.a, wind.b, wind.t0 = target, a, b, 0.0
        try:
            return step_from(z_trim)
        finally:
            wind.a = wind.b = 0.0

    columns = []
    for i in range(z_trim.size):
        h = relative_step * scales[i]
        plus, minus = z_trim.copy(), z_trim.copy()
        plus[i] += h
        minus[i] -= h
        columns.append((step_from(plus) - step_from(minus)) / (2.0 * h))
    transition = np.column_stack(columns)
    system.reset()  # positions and delays at trim, not at the last perturbed step
    x_nodes, _ = system.node_positions()
    x_hull = float(system.X[0])
    targets: list[int | None] = [None]
    if gust_inputs and params.wind.gusts_on_tether:
        targets += list(range(system.props.nodes))
    speed = float(system.trim.wind_speed_at_hull)
    old_columns, new_columns, delays = [], [], []
    if gust_inputs:
        h = GUST_STEP_MPS
        for target in targets:
            # w_old = w_new = a, then w_old = 0, w_new = b dt: the two levels separately
            both = (gust_step(target, h, 0.0) - gust_step(target, -h, 0.0)) / (2.0 * h)
            new = (gust_step(target, 0.0, h / dt) - gust_step(target, 0.0, -h / dt)) / (2.0 * h)
            old_columns.append(both - new)
            new_columns.append(new)
            x = x_hull if target is None else float(x_nodes[target])
            delays.append((x - x_hull) / speed if speed > 0.0 else 0.0)
    system.reset()
    n = z_trim.size
    gust_old = np.column_stack(old_columns) if old_columns else np.zeros((n, 0))
    gust_new = np.column_stack(new_columns) if new_columns else np.zeros((n, 0))

    outputs = {}
    for name, node in (("tension_top", system.props.nodes - 1), ("tension_ground", 0)):
        law = constitutive(np.array([system.Y[node, EPS]]), system.props)
        row = np.zeros(n)
        row[4 * node + EPS] = float(law.dT[0])
        outputs[name] = row
    return LinearisedStep(transition, gust_old, gust_new, np.array(delays), outputs, dt, system.trim)


def trim_modes(params: Params, relative_step: float = 1e-6) -> list[Mode]:
    """The least-damped modes of the coupled discrete system about trim, in the mean wind.

    The step map (tether and hull, no gust) linearised about the trimmed state (:func:`linearise`);
    each eigenvalue ``lambda`` gives a growth rate ``ln|lambda| / dt`` and a frequency
    ``arg(lambda) / (2 pi dt)``. Sorted by growth rate, largest first.
    """
    return linearise(params, relative_step=relative_step, gust_inputs=False).modes()


@dataclass(frozen=True)
class SpectralEstimate:
    """The linear prediction of a turbulence run (module docstring), on the run's harmonic grid.

    ``frequency_hz`` (K,), ``gust_psd`` S_f (m/s)^2/Hz one-sided, ``response_top``/``response_ground``
    H (N per m/s, complex); ``gust_sigma_mps`` the band-limited gust std (the run's simulated
    intensity); ``tension_top_std_N``/``tension_ground_std_N`` the predicted tension stds;
    ``tension_top_N``/``tension_ground_N`` the trimmed tensions (the runs' means to first order),
    ``pitch_trim_rad`` the trimmed pitch.
    """

    frequency_hz: Array
    gust_psd: Array
    response_top: ComplexArray
    response_ground: ComplexArray
    gust_sigma_mps: float
    tension_top_std_N: float
    tension_ground_std_N: float
    tension_top_N: float
    tension_ground_N: float
    pitch_trim_rad: float
    least_damped: Mode

    def variance_below(self, frequency_hz: float, output: str = "tension_top") -> float:
        """Share (0..1) of the predicted tension variance at frequencies <= ``frequency_hz`` (Hz)."""
        if output not in ("tension_top", "tension_ground"):
            raise ValueError(f"output = {output!r}: expected 'tension_top' or 'tension_ground'")
        response = self.response_top if output == "tension_top" else self.response_ground
        density = np.abs(response) ** 2 * self.gust_psd
        return float(np.sum(density[self.frequency_hz <= frequency_hz]) / np.sum(density))


def spectral_tension(params: Params) -> SpectralEstimate:
    """Predict the tension statistics of the turbulence run ``params.turbulence`` describes (vertical only).

    Same harmonic grid and band as the run (``turbulence.duration``, ``frequency_min/max``), the
    spectrum carried at the mean wind at the trimmed hull (as :class:`~tether_sim.wind.WindField`).
    Raises ValueError if the run would include longitudinal turbulence (not in this estimate) or if
    the trim is dynamically unstable.
    """
    turbulence = params.turbulence
    if turbulence.longitudinal:
        raise ValueError(
            "turbulence.longitudinal = true: the spectral estimate covers vertical turbulence only "
            "(run the time-domain study, or set turbulence.longitudinal=false)"
        )
    linear = linearise(params)
    first, last = harmonic_band(turbulence.duration, turbulence.frequency_min, turbulence.frequency_max)
    frequency = np.arange(first, last + 1) / turbulence.duration
    spectrum = VonKarmanSpectrum("vertical", turbulence.sigma, turbulence.scale)
    gust_psd = spectrum.temporal_per_hertz(frequency, linear.trim.wind_speed_at_hull)
    df = 1.0 / turbulence.duration
    top = linear.response(frequency, "tension_top")
    ground = linear.response(frequency, "tension_ground")
    return SpectralEstimate(
        frequency,
        gust_psd,
        top,
        ground,
        math.sqrt(float(np.sum(gust_psd) * df)),
        math.sqrt(float(np.sum(np.abs(top) ** 2 * gust_psd) * df)),
        math.sqrt(float(np.sum(np.abs(ground) ** 2 * gust_psd) * df)),
        linear.trim.tension_top,
        linear.trim.tension_ground,
        linear.trim.pitch,
        linear.modes()[0],
    )
