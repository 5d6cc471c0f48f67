"""Shared checks for the tether tests: the step's own equations, and their Jacobian by central differences."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from tether_sim import step
from tether_sim.cable import CableProperties, dense_from_banded
from tether_sim.step import StepSolver
from tether_sim.wind import SteadyWind, WindModel


def random_levels(nodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Two nearby tether levels of ``nodes`` nodes (old, new; taut strains 2e-4 to 1e-3, angles 0.2 to 1.4 rad):
    a generic point for Jacobian checks."""
    rng = np.random.default_rng(seed)
    Y_old = np.column_stack(
        [rng.normal(0, 1, nodes), rng.normal(0, 1, nodes), rng.uniform(0.2, 1.4, nodes), rng.uniform(2e-4, 1e-3, nodes)]
    )
    Y_new = Y_old + np.column_stack(
        [rng.normal(0, 0.3, nodes), rng.normal(0, 0.3, nodes), rng.normal(0, 0.1, nodes), rng.normal(0, 1e-4, nodes)]
    )
    return Y_old, Y_new


def tether_solver(props: CableProperties, theta: float, length_old: float | None = None, reel_old: float = 0.0,
                  length_new: float | None = None, reel_new: float = 0.0) -> StepSolver:
    """The step of the tether alone (:class:`~tether_sim.step.StepSolver`) from an old level of deployed
    ``length_old`` (m; default ``props.length``) reeled at ``reel_old`` (m/s) to a new one of ``length_new``
    (default: the old length) reeled at ``reel_new``."""
    solver = StepSolver(props, theta, 1e-9, 20)
    length_old = props.length if length_old is None else length_old
    solver.set_length(length_old, reel_old)
    solver.reel_to(length_old if length_new is None else length_new, reel_new)
    return solver


class StepAssembly:
    """The equations the step's Newton solves (:func:`tether_sim.step.implicit_step`), at any new level ``z``.

    From one old level (``old``: the flat ``[Y, X]``; ``X`` empty for the tether alone) at ``t_old`` to
    ``t_new`` (s): :func:`tether_sim.step._old_level_into` once, then the step's own residual
    (:func:`~tether_sim.step._evaluate`) and banded Jacobian (:func:`~tether_sim.step._jacobian`) in the
    solver's own work arrays. ``velocity`` (m/s): the top's prescribed velocity (tether alone) or the drift
    correction (with the hull). The Jacobian leaves out how the wind and the density change with position:
    a Jacobian check needs a uniform wind (the default, calm air) and a fixed density
    (``atmosphere.model: fixed``).
    """

    def __init__(self, solver: StepSolver, old: ArrayLike, t_old: float, t_new: float, velocity: ArrayLike,
                 wind: WindModel | None = None) -> None:
        self.spec, self.work = solver.spec, solver.work
        old = np.asarray(old, dtype=float).ravel()
        if old.size != solver.size:
            raise ValueError(f"old level of {old.size} unknowns: expected {solver.size}")
        n_cable = solver.size - (step.HULL_STATES if self.spec.with_hull else 0)
        self.Y_old, self.X_old = old[:n_cable].reshape(-1, 4).copy(), old[n_cable:].copy()
        self.t_new, self.dt = float(t_new), float(t_new) - float(t_old)
        self.velocity = np.asarray(velocity, dtype=float)
        self.kernel = (wind if wind is not None else SteadyWind(0.0, 0.0)).kernel()
        step._old_level_into(self.spec, self.work, self.Y_old, self.X_old, float(t_old), self.dt, self.kernel, False)

    def residual(self, z: ArrayLike) -> np.ndarray:
        """The step's rows at ``z`` (anchor, boxes, top, then the hull's), as Newton evaluates them."""
        z = np.ascontiguousarray(z, dtype=float).ravel()
        R = np.empty(z.size)
        step._evaluate(self.spec, self.work, z, self.Y_old, self.X_old, self.t_new, self.dt, self.velocity,
                       self.kernel, R)
        return R

    def node_terms(self, z: ArrayLike) -> np.ndarray:
        """The node terms (:data:`tether_sim.cable.NODE_TERMS` per node) the step evaluates at ``z``."""
        self.residual(z)
        return self.work.terms.copy()

    def banded_jacobian(self, z: ArrayLike) -> np.ndarray:
        """The step's Jacobian at ``z`` in its banded storage ``ab[ku + i - j, j] = J[i, j]``."""
        z = np.ascontiguousarray(z, dtype=float).ravel()
        self.residual(z)  # the iterate's context, as Newton evaluates before it builds the Jacobian
        step._jacobian(self.spec, self.work, z, self.Y_old, self.dt)
        return self.work.jacobian.copy()

    def jacobian(self, z: ArrayLike) -> np.ndarray:
        """The step's Jacobian at ``z``, dense."""
        return dense_from_banded(self.banded_jacobian(z), (self.spec.kl, self.spec.ku))


def central_difference_jacobian(assembly: StepAssembly, z: ArrayLike, relative_step: float) -> np.ndarray:
    """d residual / dz (dense) of the step's own rows at ``z`` by central differences.

    The step of each unknown is ``relative_step`` times its scale: 1 for the velocities (m/s), angles (rad)
    and the hull's states (SI), 1e-3 for the strain, whose magnitude is that much smaller.
    """
    z = np.asarray(z, dtype=float).ravel()
    n_cable = assembly.Y_old.size
    scale = np.concatenate((np.tile([1.0, 1.0, 1.0, 1e-3], n_cable // 4), np.ones(z.size - n_cable)))
    columns = []
    for i in range(z.size):
        h = relative_step * scale[i]
        plus, minus = z.copy(), z.copy()
        plus[i] += h
        minus[i] -= h
        columns.append((assembly.residual(plus) - assembly.residual(minus)) / (2 * h))
    return np.column_stack(columns)


LOW_FLYING_HULL = {
    "hull.cg_aft": 14.67, "hull.cg_below": 5.44, "hull.cm_aft": 14.32, "hull.cm_below": 3.28,
    "hull.ct_aft": 12.28, "hull.ct_below": -5.74, "aero.rate_terms": "none",
}
"""A hull that flies low: its confluence point 5.74 m above the axis, 1.5 m forward of the CB, trims near
0.2 deg at 32.5 m/s (little lift), so its tether is blown down to about 157 m there (and below the anchor,
without a ground, at 40 m/s): the state the ground-contact, blow-down and ground-strike tests need."""
