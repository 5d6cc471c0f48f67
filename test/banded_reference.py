"""A reference banded LU for the tests: LAPACK's ``dgbtf2``/``dgbtrs`` (partial pivoting on any band).

The tests hold the step's block LU (:func:`tether_sim.newton.box_lu`) to it. Its banded storage is
LAPACK's ``gbtrf`` layout: a matrix with ``kl`` sub- and ``ku`` super-diagonals sits in ``ab`` of shape
``(2 kl + ku + 1, n)`` with ``ab[kl + ku + i - j, j] = A[i, j]``; the first ``kl`` rows are room for the
fill-in that row interchanges create (they must be zero on entry).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tether_sim.jit import compiled

Array = NDArray[np.float64]


@compiled
def banded_lu(ab: Array, kl: int, ku: int, pivots: NDArray[np.int64], reach: NDArray[np.int64]) -> bool:
    """Factor the banded matrix in ``ab`` in place (LAPACK ``dgbtf2``: P A = L U, partial pivoting).

    Returns False if a pivot is exactly zero (singular matrix); ``pivots[j]`` is the row swapped with
    ``j``. It skips what is structurally zero inside the band: ``reach`` (work, ``2 n`` integers)
    holds, per column, the last row that can be non-zero below the diagonal (the last row whose
    first non-zero is at or before that column) and, per row, the last column that can be non-zero
    (fill-in from a pivot row extends it). The operations on non-zeros, and so the factors,
    are exactly dgbtf2's; the box scheme's band is half empty, which this saves.
    """
    n = ab.shape[1]
    kv = kl + ku
    lowest = reach[:n]  # per column
    row_end = reach[n:]  # per row
    # each row's first and last non-zero column; a column's lowest row is the last row starting at or before it
    for col in range(n):
        lowest[col] = col
    for i in range(n):
        first = i
        for col in range(max(0, i - kl), i + 1):
            if ab[kv + i - col, col] != 0.0:
                first = col
                break
        lowest[first] = max(lowest[first], i)
        last = i
        for col in range(min(n - 1, i + ku), i - 1, -1):
            if ab[kv + i - col, col] != 0.0:
                last = col
                break
        row_end[i] = last
    for col in range(1, n):
        lowest[col] = max(lowest[col], lowest[col - 1])
    for j in range(n):
        km = min(lowest[j] - j, kl, n - 1 - j)
        best = 0
        size = abs(ab[kv, j])
        for i in range(1, km + 1):
            if abs(ab[kv + i, j]) > size:
                size = abs(ab[kv + i, j])
                best = i
        pivots[j] = j + best
        if ab[kv + best, j] == 0.0:
            return False
        if best != 0:
            last = max(row_end[j], row_end[j + best])
            for col in range(j, last + 1):
                a = ab[kv + j - col, col]
                ab[kv + j - col, col] = ab[kv + j + best - col, col]
                ab[kv + j + best - col, col] = a
            row_end[j], row_end[j + best] = row_end[j + best], row_end[j]
        if km > 0:
            inverse = 1.0 / ab[kv, j]
            for i in range(1, km + 1):
                ab[kv + i, j] *= inverse
            last = row_end[j]
            for col in range(j + 1, last + 1):
                a_jc = ab[kv + j - col, col]
                if a_jc != 0.0:
                    for i in range(1, km + 1):
                        ab[kv + j + i - col, col] -= ab[kv + i, j] * a_jc
            for i in range(1, km + 1):  # the updated rows now reach as far as the pivot row
                row_end[j + i] = max(row_end[j + i], last)
        lowest[j] = j + km
    return True


@compiled
def banded_lu_solve(ab: Array, kl: int, ku: int, pivots: NDArray[np.int64], reach: NDArray[np.int64],
                    b: Array) -> None:
    """Solve ``A x = b`` in place in ``b`` with the factors of :func:`banded_lu` (LAPACK ``dgbtrs``)."""
    n = ab.shape[1]
    kv = kl + ku
    for j in range(n - 1):  # L y = P b
        swap = pivots[j]
        if swap != j:
            b[j], b[swap] = b[swap], b[j]
        bj = b[j]
        for i in range(1, reach[j] - j + 1):
            b[j + i] -= ab[kv + i, j] * bj
    for j in range(n - 1, -1, -1):  # U x = y; U has up to kl + ku super-diagonals
        b[j] /= ab[kv, j]
        bj = b[j]
        for i in range(max(0, j - kv), j):
            b[i] -= ab[kv + i - j, j] * bj
