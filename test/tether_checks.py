"""Shared check for the tether tests: the box scheme's Jacobian by central differences."""

from __future__ import annotations

import numpy as np

from tether_sim.cable import CableProperties, OldLevel, residual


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
