"""The compiled LUs (tether_sim.newton) against a dense solve: the general banded LU, and the box
scheme's block LU the step uses.

The banded LU skips the band's structural zeros (each column's lowest row, each row's reach, fill-in
from pivoting); on a matrix whose band is full, or whose zeros are where the step's are, and with row
swaps forced by small diagonals, its solution must be the dense one to round-off. The block LU does
partial pivoting node by node on the box scheme's blocks: on random matrices of that shape (with
and without forced swaps), on the tether's and the coupled step's own Jacobians, it must give the
dense solution, and it must refuse an entry outside its blocks rather than leave it out.
"""

from __future__ import annotations

import numpy as np
import pytest
from banded_reference import banded_lu, banded_lu_solve
from tether_checks import StepAssembly, tether_solver

from tether_sim.cable import BANDS, CableProperties, dense_from_banded, uniform_wind
from tether_sim.newton import box_factor_size, box_lu, box_lu_solve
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


def _box_scheme_system(nodes: int = 21) -> tuple[np.ndarray, np.ndarray]:
    """The tether step's own Jacobian (dense) at a perturbed state, and a random right-hand side."""
    nodes = 21
    props = CableProperties.from_params(load_params(overrides={"tether.nodes": nodes}))
    rng = np.random.default_rng(3)
    Y_old = np.zeros((nodes, 4))
    Y_old[:, 2] = np.linspace(0.9, 1.2, nodes)
    Y_old[:, 3] = 3e-3
    Y_new = Y_old + rng.normal(scale=[0.05, 0.05, 1e-3, 1e-5], size=Y_old.shape)
    assembly = StepAssembly(tether_solver(props, 0.52), Y_old, 0.0, 0.1, np.array([0.5, 1.0]), uniform_wind(20.0, 1.0))
    dense = assembly.jacobian(Y_new)
    b = rng.normal(size=dense.shape[0])
    return dense, b


def test_the_box_schemes_jacobian():
    # the step's own matrix: half of its band is structural zeros, and its small diagonals force swaps
    dense, b = _box_scheme_system()
    x = _solve(dense, *BANDS, b)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-8, atol=1e-12)


# --- the box scheme's block LU (newton.box_lu): partial pivoting stage by stage ------------------------


def _box_solve(ab: np.ndarray, kl: int, ku: int, extra: int, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = ab.shape[1]
    pivots, factors = np.zeros(n, dtype=np.int64), np.zeros(box_factor_size(n, extra))
    band = ab.copy()
    assert box_lu(band, kl, ku, extra, pivots, factors)
    assert np.array_equal(band, ab)  # the band is only read
    x = b.copy()
    box_lu_solve(n, extra, pivots, factors, x)
    return x, factors


def _box_shaped(nodes: int, extra: int, rng: np.random.Generator, weak: float) -> np.ndarray:
    """A random matrix with the box scheme's blocks (anchor, boxes, top and extra rows); the rows
    :func:`box_lu` fills in first are scaled by ``weak``: small values force it to swap rows."""
    n = 4 * nodes + extra
    dense = np.zeros((n, n))
    dense[0:2, 0:4] = rng.normal(size=(2, 4))
    for j in range(nodes - 1):
        dense[2 + 4 * j: 6 + 4 * j, 4 * j: 4 * j + 8] = rng.normal(size=(4, 8))
        dense[2 + 4 * j: 4 + 4 * j, 4 * j: 4 * j + 4] *= weak
    last = 4 * (nodes - 1)
    dense[n - 2 - extra:, last:] = rng.normal(size=(2 + extra, 4 + extra))
    if extra:  # like the hull's rows: they reach the top node's angle and strain only
        dense[4 * nodes:, last: last + 2] = 0.0
    return dense


@pytest.mark.parametrize("extra, kl, ku", [(0, 5, 5), (6, 7, 7)])
@pytest.mark.parametrize("weak", [1.0, 1e-3])
def test_box_lu_equals_a_dense_solve(extra, kl, ku, weak):
    rng = np.random.default_rng(extra + int(1 / weak))
    dense = _box_shaped(17, extra, rng, weak)
    b = rng.normal(size=dense.shape[0])
    x, _ = _box_solve(_lu_storage(dense, kl, ku), kl, ku, extra, b)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-9, atol=1e-12)
    # the same operations as the banded LU: the same solution to round-off
    assert np.allclose(x, _solve(dense, kl, ku, b), rtol=1e-12, atol=1e-14)


def test_box_lu_on_the_box_schemes_jacobian_with_its_pivot_growth():
    nodes = 21
    dense, b = _box_scheme_system(nodes)
    x, factors = _box_solve(_lu_storage(dense, *BANDS), *BANDS, 0, b)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-8, atol=1e-12)
    # growth: no entry of the factors' U exceeds the matrix's largest (partial pivoting's bound is far above)
    blocks = factors[: 72 * (nodes - 1)].reshape(nodes - 1, 72)[:, :32]
    assert np.max(np.abs(blocks)) <= np.max(np.abs(dense))


def test_box_lu_refuses_an_entry_outside_the_blocks():
    rng = np.random.default_rng(11)
    dense = _box_shaped(9, 0, rng, 1.0)
    dense[2 + 4 * 3, 4 * 3 - 1] = 1.0  # box 3's first row reaching node 2: in the band, outside its block
    ab = _lu_storage(dense, 5, 5)
    with pytest.raises(ValueError, match="outside the box scheme's block structure"):
        box_lu(ab, 5, 5, 0, np.zeros(ab.shape[1], dtype=np.int64), np.zeros(box_factor_size(ab.shape[1], 0)))


def test_box_lu_reports_a_zero_pivot_and_a_non_finite_entry():
    rng = np.random.default_rng(12)
    dense = _box_shaped(9, 0, rng, 1.0)
    n = dense.shape[0]
    singular = dense.copy()
    singular[:, 4 * 4] = 0.0  # a column of zeros: exactly singular
    pivots, factors = np.zeros(n, dtype=np.int64), np.zeros(box_factor_size(n, 0))
    assert not box_lu(_lu_storage(singular, 5, 5), 5, 5, 0, pivots, factors)
    broken = dense.copy()
    broken[6, 5] = np.nan
    assert not box_lu(_lu_storage(broken, 5, 5), 5, 5, 0, pivots, factors)


def test_box_lu_on_the_coupled_steps_own_jacobian():
    from tether_sim.step import COUPLED_BANDS, HULL_STATES
    from tether_sim.system import CoupledSystem

    system = CoupledSystem.at_trim(load_params(overrides={"tether.nodes": 11}), kind="turbulence")
    for _ in range(3):
        system.step()
    ab = system.solver.work.jacobian  # the Jacobian of the last factorisation, as assembled (box_lu only reads it)
    kl, ku = COUPLED_BANDS
    dense = dense_from_banded(ab, COUPLED_BANDS)
    b = np.random.default_rng(5).normal(size=dense.shape[0])
    x, _ = _box_solve(ab, kl, ku, HULL_STATES, b)
    assert np.allclose(x, np.linalg.solve(dense, b), rtol=1e-8, atol=1e-12)
