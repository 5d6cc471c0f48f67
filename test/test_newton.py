"""The compiled banded LU (tether_sim.newton) against a dense solve, on full and on box-scheme-shaped bands.

It skips the band's structural zeros (each column's lowest row, each row's reach, fill-in from
pivoting); on a matrix whose band is full, or whose zeros are where the step's are, and with row
swaps forced by small diagonals, its solution must be the dense one to round-off.
"""

from __future__ import annotations

import numpy as np
import pytest

from tether_sim.cable import BANDS, CableProperties, Environment, OldLevel, banded_jacobian, dense_from_banded
from tether_sim.newton import banded_lu, banded_lu_solve
from tether_sim.params import load_params


def _lu_storage(dense: np.ndarray, kl: int, ku: int) -> np.ndarray:
    n = dense.shape[0]
    ab = np.zeros((2 * kl + ku + 1, n))
    for j in range(n):
        for i in range(max(0, j - ku), min(n, j + kl + 1)):
            ab[kl + ku + i - j, j] = dense[i, j]
    return ab


def _solve(dense: np.ndarray, kl: int, ku: int, b: np.ndarray) -> np.ndarray:
    ab = _lu_storage(dense, kl, ku)
    n = dense.shape[0]
    pivots, reach = np.zeros(n, dtype=np.int64), np.zeros(2 * n, dtype=np.int64)
    assert banded_lu(ab, kl, ku, pivots, reach)
    x = b.copy()
    banded_lu_solve(ab, kl, ku, pivots, reach, x)
    return x


@pytest.mark.parametrize("kl, ku", [(5, 5), (7, 7), (2, 4)])
def test_full_band_with_forced_pivoting(kl, ku):
    rng = np.random.default_rng(kl * 10 + ku)
    n = 60
    dense = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            dense[i, j] = rng.normal()
        dense[i, i] *= 1e-3  # small diagonals: partial pivoting must swap rows
    b = rng.normal(size=n)
    x = _solve(dense, kl, ku, b)
    assert np.max(np.abs(dense @ x - b)) < 1e-9 * np.max(np.abs(b)) * np.linalg.cond(dense)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-9, atol=1e-12)


def test_the_box_schemes_jacobian():
    # the step's own matrix: half of its band is structural zeros, and its small diagonals force swaps
    nodes = 21
    props = CableProperties.from_params(load_params(overrides={"tether.nodes": nodes}))
    rng = np.random.default_rng(3)
    Y_old = np.zeros((nodes, 4))
    Y_old[:, 2] = np.linspace(0.9, 1.2, nodes)
    Y_old[:, 3] = 3e-3
    Y_new = Y_old + rng.normal(scale=[0.05, 0.05, 1e-3, 1e-5], size=Y_old.shape)
    env = Environment(np.full(nodes, 1.2), rng.normal(20, 2, nodes), rng.normal(0, 1, nodes))
    old = OldLevel.build(Y_old, env, props, 0.52)
    dense = dense_from_banded(banded_jacobian(Y_new, old, env, props, 0.1, 0.52, np.array([0.5, 1.0])))
    b = rng.normal(size=dense.shape[0])
    x = _solve(dense, *BANDS, b)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-8, atol=1e-12)
