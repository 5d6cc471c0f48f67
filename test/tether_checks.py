"""Shared check for the tether tests: the box scheme's Jacobian by central differences."""

from __future__ import annotations

import numpy as np

from tether_sim.cable import CableProperties, Environment, OldLevel, residual


def random_levels(nodes: int, seed: int) -> tuple[np.ndarray, np.ndarray, Environment]:
    """Two nearby tether levels of ``nodes`` nodes (old, new; taut strains 2e-4 to 1e-3, angles 0.2 to 1.4 rad)
    and a random environment (density 1.1, wind about 10 m/s): a generic point for Jacobian checks."""
    rng = np.random.default_rng(seed)
    Y_old = np.column_stack(
        [rng.normal(0, 1, nodes), rng.normal(0, 1, nodes), rng.uniform(0.2, 1.4, nodes), rng.uniform(2e-4, 1e-3, nodes)]
    )
    Y_new = Y_old + np.column_stack(
        [rng.normal(0, 0.3, nodes), rng.normal(0, 0.3, nodes), rng.normal(0, 0.1, nodes), rng.normal(0, 1e-4, nodes)]
    )
    env = Environment(np.full(nodes, 1.1), rng.normal(10, 3, nodes), rng.normal(0, 2, nodes))
    return Y_old, Y_new, env


def central_difference_jacobian(Y_new: np.ndarray, old: OldLevel, env: object, props: CableProperties, dt: float,
                                theta: float, velocity: np.ndarray, relative_step: float, reel: float = 0.0,
                                ) -> np.ndarray:
    """d residual / d Y (dense) at ``Y_new`` (nodes x 4) by central differences.

    The step of each unknown is ``relative_step`` times its scale: 1 for the positions' slopes and
    velocities' units (m/s, rad) and 1e-3 for the strain, whose magnitude is that much smaller.
    ``reel``: the new level's reel speed (m/s), as :func:`tether_sim.cable.residual` takes it.
    """
    nodes = Y_new.shape[0]
    scale = np.tile([1.0, 1.0, 1.0, 1e-3], nodes)
    columns = []
    for i in range(4 * nodes):
        h = relative_step * scale[i]
        plus, minus = Y_new.ravel().copy(), Y_new.ravel().copy()
        plus[i] += h
        minus[i] -= h
        columns.append((residual(plus.reshape(-1, 4), old, env, props, dt, theta, velocity, reel)
                        - residual(minus.reshape(-1, 4), old, env, props, dt, theta, velocity, reel)) / (2 * h))
    return np.column_stack(columns)


LOW_FLYING_HULL = {
    "hull.cg_aft": 14.67, "hull.cg_below": 5.44, "hull.cm_aft": 14.32, "hull.cm_below": 3.28,
    "hull.ct_aft": 12.28, "hull.ct_below": -5.74, "aero.rate_terms": "none",
}
"""A hull that flies low: its confluence point 5.74 m above the axis, 1.5 m forward of the CB, trims near
0.2 deg at 32.5 m/s (little lift), so its tether is blown down to about 157 m there (and below the anchor,
without a ground, at 40 m/s): the state the ground-contact, blow-down and ground-strike tests need."""
