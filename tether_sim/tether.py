"""The dynamic tether alone: its state, its step (the compiled :func:`tether_sim.step.implicit_step`) and
the step's subdivision on failure.

The equations and their discretisation are :mod:`tether_sim.cable`'s (its module docstring); the step
that solves them is :mod:`tether_sim.step`'s. Ground frame (x downwind, z up, origin at the anchor), SI.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from .cable import (
    C_DS,
    EPS,
    CableProperties,
    CableSolverError,
    drift_correction_into,
    end_forces,
    positions_into,
    tension,
    top_velocity_rows,
)
from .params import Params
from .step import StepFailureError, StepSolver
from .wind import SteadyWind, WindModel

Array = NDArray[np.float64]


class Tether:
    """The dynamic tether: owns its state ``Y`` (N x 4) and advances it by the box method.

    The anchor is pinned at the origin. The top follows a point whose ground-frame velocity is
    prescribed; because node positions are integrated, not solved for, the integrated top slowly
    drifts from that point, so when the point's position is also given the top velocity is
    corrected by ``gap / sim.position_correction_time`` (the gap of the previous level). The gap
    is measured and kept in :attr:`top_gap`. ``wind``: a :class:`~tether_sim.wind.WindModel`
    (default: calm air). The step is :func:`tether_sim.step.implicit_step`, compiled.
    """

    def __init__(
        self,
        Y0: Array,
        params: Params,
        wind: WindModel | None = None,
        time: float = 0.0,
        props: CableProperties | None = None,
    ) -> None:
        self.props = props if props is not None else CableProperties.from_params(params)
        if Y0.shape != (self.props.nodes, 4):
            raise ValueError(f"state shape {Y0.shape}: expected ({self.props.nodes}, 4)")
        if not np.all(np.isfinite(Y0)):
            raise ValueError("initial tether state contains non-finite values")
        self.sim = params.sim
        self.wind = wind if wind is not None else SteadyWind(0.0, 0.0)
        self._state = np.array(Y0, dtype=float).ravel()  # the flat level the compiled step advances
        self.time = float(time)
        self.top_gap = np.zeros(2)
        self._solver = StepSolver(self.props, self.sim.theta, self.sim.newton_tolerance,
                                  self.sim.newton_max_iterations)
        self.stats = self._solver.stats
        self._velocity = np.zeros(2)

    @property
    def state(self) -> Array:
        """The flat level ``[Y_0 .. Y_{N-1}]`` the compiled step advances (a view)."""
        return self._state

    @property
    def solver(self) -> StepSolver:
        """The step's work space and predictor history (:class:`tether_sim.step.StepSolver`)."""
        return self._solver

    @property
    def Y(self) -> Array:
        """The state (N x 4, a view: changing it changes the tether)."""
        return self._state.reshape(-1, 4)

    @Y.setter
    def Y(self, value: Array) -> None:
        self._state[:] = np.asarray(value, dtype=float).ravel()

    # -- observation ---------------------------------------------------------------------
    @property
    def length(self) -> float:
        """Deployed unstretched length (m): ``props.length`` until a winch reels it (:meth:`step`'s ``reel``)."""
        return self._solver.length

    def positions(self) -> tuple[Array, Array]:
        """Node positions (m, ground frame)."""
        x, z = np.empty(self.props.nodes), np.empty(self.props.nodes)
        positions_into(np.ascontiguousarray(self.Y), self._solver.spec.cable[C_DS], x, z)
        return x, z

    def tensions(self) -> Array:
        """Tension at every node (N), anchor first."""
        return tension(self.Y[:, EPS], self.props)

    def top_force_on_body(self) -> Array:
        """Force (N, ground frame) the tether exerts on the body at its top: -T t_top."""
        return end_forces(self.Y, self.props)[0]

    def anchor_force_on_ground(self) -> Array:
        """Force (N, ground frame) the tether exerts on the anchor/winch: +T t_anchor."""
        return end_forces(self.Y, self.props)[1]

    def set_top_velocity(self, velocity: Array) -> None:
        """Give the top node a ground-frame velocity now (start a prescribed motion without a jump)."""
        self.Y[-1, :2] = 0.0
        self.Y[-1, :2] = -top_velocity_rows(self.Y[-1], np.asarray(velocity, float))

    # -- stepping ------------------------------------------------------------------------
    def step(
        self,
        dt: float,
        top_velocity: Callable[[float], Array],
        top_target: Callable[[float], Array] | None = None,
        reel: tuple[float, float] | None = None,
    ) -> None:
        """Advance by ``dt`` (s).

        ``top_velocity(t)`` is the ground-frame velocity (m/s) of the point the top follows;
        ``top_target(t)`` (optional) its position (m, ground frame) for the drift correction.
        ``reel``: a winch's deployed length (m) and reel speed (m/s) at the end of the step, the speed
        linear in time over it (None: the length stays; docs/model.md §1.5).
        Raises :class:`CableSolverError` if the step fails after ``sim.max_subdivisions`` halvings;
        the state is then unchanged.
        """
        t_new = self.time + dt
        segment = self._solver.reel_segment(self.time, t_new, reel)  # each leaf's advance sets its constants
        correction = np.zeros(2)
        if top_target is not None:
            x, z = self.positions()
            target_x, target_z = (float(v) for v in top_target(self.time))
            gap = np.zeros(3)
            drift_correction_into(target_x, target_z, float(x[-1]), float(z[-1]), self.sim.position_correction_time,
                                  gap, correction)
            self.top_gap = gap[:2]
        kernel = self.wind.kernel()
        t_start = self.time

        def leaf(t_old: float, t_end: float) -> None:
            self._velocity[:] = np.asarray(top_velocity(t_end), float) + correction
            self._solver.advance(self._state, t_old, t_end, self._velocity, kernel, segment)
            self.time = t_end

        try:
            self._solver.subdivide(self._state, leaf, t_start, t_new, self.sim.max_subdivisions)
        except StepFailureError as failure:
            self.time = t_start
            node = min(failure.index // 4, self.props.nodes - 1)
            raise CableSolverError("box-scheme Newton iteration did not converge", failure.time_s, node) from None
        self.stats.steps += 1


__all__ = ["Tether"]
