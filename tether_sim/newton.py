"""Newton-Raphson for the implicit steps: the LUs with partial pivoting, and the Newton helpers.

One solver serves the tether alone and the coupled hull and tether (:mod:`tether_sim.step` assembles
their residual and Jacobian); it is compiled (:mod:`tether_sim.jit`) and allocates nothing per call.

The step factors its Jacobian with :func:`box_lu`: partial pivoting done node by node on the box
scheme's small dense blocks, read from the step's banded storage ``ab[ku + i - j, j] = A[i, j]``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .jit import compiled, inlined

Array = NDArray[np.float64]


BOX_BLOCK = 72
"""Floats of one node's stage in :func:`box_lu`'s factor storage: its 6 x 8 block (row-major; the first
four rows become rows of U) and the block's 6 x 4 multipliers (L)."""


def box_factor_size(n: int, extra: int) -> int:
    """Floats of factor storage :func:`box_lu` needs for ``n`` unknowns, ``extra`` of them after the tether's."""
    nodes = (n - extra) // 4
    return BOX_BLOCK * (nodes - 1) + (4 + extra) ** 2


@inlined
def _gather_row(ab: Array, kl: int, ku: int, i: int, first_col: int, width: int, block: Array,
                at: int) -> tuple[float, int]:
    """Row ``i`` of the banded matrix, columns ``first_col .. first_col + width - 1``, into ``block[at:]``
    (zero where the band does not reach); returns the sum of the magnitudes and the count of non-zeros."""
    n = ab.shape[1]
    kv = ab.shape[0] - kl - 1  # the diagonal's row
    lo = max(first_col, i - kl)
    hi = min(first_col + width - 1, i + ku, n - 1)
    total = 0.0
    nonzero = 0
    for col in range(first_col, first_col + width):
        value = ab[kv + i - col, col] if lo <= col <= hi else 0.0
        block[at + col - first_col] = value
        total += abs(value)
        nonzero += value != 0.0
    return total, nonzero


@inlined
def _eliminate_stage(factors: Array, offset: int, pivots: NDArray[np.int64], first_pivot: int) -> bool:
    """A node's stage of :func:`box_lu`: partial pivoting on the first 4 columns of the 6 x 8 block at ``offset``.

    The multipliers go to their own 6 x 4 block after it and each eliminated entry is set to exactly
    zero, so a row operation runs over the whole row of 8 (a fixed-length loop the compiler vectorises;
    the zeros stay zero and the other entries are those of the usual shorter loop).
    """
    lower = offset + 48
    for k in range(4):
        best = k
        size = abs(factors[offset + 9 * k])
        for i in range(k + 1, 6):
            a = abs(factors[offset + 8 * i + k])
            if a > size:
                size = a
                best = i
        pivots[first_pivot + k] = best
        if size == 0.0:
            return False
        if best != k:
            for c in range(8):
                a = factors[offset + 8 * k + c]
                factors[offset + 8 * k + c] = factors[offset + 8 * best + c]
                factors[offset + 8 * best + c] = a
        inverse = 1.0 / factors[offset + 9 * k]
        for i in range(k + 1, 6):
            factor = factors[offset + 8 * i + k] * inverse
            factors[lower + 4 * i + k] = factor
            for c in range(8):
                factors[offset + 8 * i + c] -= factor * factors[offset + 8 * k + c]
            factors[offset + 8 * i + k] = 0.0
    return True


@compiled
def _eliminate(block: Array, offset: int, size: int, pivots: NDArray[np.int64], first_pivot: int) -> bool:
    """Partial pivoting on a dense row-major ``size``-square block, in place (multipliers below the diagonal)."""
    for k in range(size):
        best = k
        largest = abs(block[offset + size * k + k])
        for i in range(k + 1, size):
            a = abs(block[offset + size * i + k])
            if a > largest:
                largest = a
                best = i
        pivots[first_pivot + k] = best
        if largest == 0.0:
            return False
        if best != k:  # the multipliers stay: the solve applies each swap just before its column
            for c in range(k, size):
                a = block[offset + size * k + c]
                block[offset + size * k + c] = block[offset + size * best + c]
                block[offset + size * best + c] = a
        inverse = 1.0 / block[offset + size * k + k]
        for i in range(k + 1, size):
            factor = block[offset + size * i + k] * inverse
            block[offset + size * i + k] = factor
            for c in range(k + 1, size):
                block[offset + size * i + c] -= factor * block[offset + size * k + c]
    return True


@compiled
def box_lu(ab: Array, kl: int, ku: int, extra: int, pivots: NDArray[np.int64], factors: Array) -> bool:
    """Factor the box scheme's matrix, given in banded storage ``ab`` (read only), into ``factors``.

    ``ab[ku + i - j, j] = A[i, j]`` (``kl + ku + 1`` rows), or LAPACK's ``gbtrf`` layout (``2 kl + ku + 1``
    rows, the first ``kl`` zero, ``ab[kl + ku + i - j, j] = A[i, j]``): the factors do not go into the
    band, so it needs no room for fill-in.

    The matrix (:mod:`tether_sim.step`): 4 unknowns per node, node by node, then ``extra`` more (the
    hull's); rows: 2 at the anchor (using node 0), 4 per box ``j`` (nodes ``j`` and ``j + 1``), then 2 at
    the top and ``extra`` more, which use only the last node and the extra unknowns. Gaussian
    elimination with partial pivoting visits it node by node: at node ``j`` the only rows not yet
    pivots that reach node ``j``'s columns are the two left over from node ``j - 1`` (at node 0, the
    anchor rows) and box ``j``'s four. So node ``j``'s stage eliminates 4 columns of a dense 6 x 8 block
    (node ``j``'s and ``j + 1``'s columns), and its two remaining rows pass on to node ``j + 1``; the last
    stage is a dense ``(4 + extra)``-square block. These are the operations, pivots and factors of
    partial pivoting on the whole matrix (LAPACK ``dgbtf2``), so its stability is partial pivoting's.

    Each block is filled in the row order partial pivoting then chooses on this matrix, so that its
    pivot search confirms the order rather than swapping rows: box ``j``'s tangential and normal
    momentum rows pivot node ``j``'s velocities ``u`` and ``v``, and the two rows left from the box below
    (its compatibility rows, eliminated) pivot ``phi`` and ``eps``; at the top, the top rows pivot ``u``
    and ``v``. (Measured: that is the choice in every stage of every step of a 3600 s heave run.) The
    search still runs and swaps when another row is larger, so the factors stay partial pivoting's;
    the two remaining rows are box ``j``'s compatibility rows.

    ``pivots`` (n integers): the block row chosen at each column; ``factors``: :func:`box_factor_size`
    floats. Returns False on a non-finite entry or an exactly zero pivot; raises ``ValueError`` if a row
    has a non-zero outside its stage's columns.
    """
    n = ab.shape[1]
    nodes = (n - extra) // 4
    if kl < 5 or ku < 5:
        raise ValueError("box_lu: a box's rows need a band of at least 5 sub- and 5 super-diagonals")
    kv = ab.shape[0] - kl - 1  # the diagonal's row: ku, or kl + ku in LAPACK's layout with room for fill-in
    total = 0.0  # of the magnitudes: not finite if an entry is not
    nonzero = 0  # entries taken into the blocks; every non-zero of ab must be one of them
    # block rows of a stage: [box row 0, box row 1, left row 1, left row 0, box row 2, box row 3]
    for j in range(nodes - 1):
        offset = BOX_BLOCK * j
        col = 4 * j
        if j == 0:
            for r in range(2):
                part, count = _gather_row(ab, kl, ku, r, 0, 8, factors, offset + 24 - 8 * r)
                total += part
                nonzero += count
        else:
            previous = offset - BOX_BLOCK
            for q in range(4):
                factors[offset + 24 + q] = factors[previous + 36 + q]  # row 4 of the stage below
                factors[offset + 16 + q] = factors[previous + 44 + q]  # its row 5
                factors[offset + 28 + q] = 0.0
                factors[offset + 20 + q] = 0.0
        for r in range(4):  # box j's rows: columns 4 j .. 4 j + 7 lie in the band (kl, ku >= 5)
            at = offset + 8 * r + (16 if r >= 2 else 0)
            for q in range(8):
                value = ab[kv + 2 + r - q, col + q]
                factors[at + q] = value
                total += abs(value)
                nonzero += value != 0.0
        if not _eliminate_stage(factors, offset, pivots, col):
            return False
    # the last node and the extra unknowns: [top row 0, top row 1, left row 1, left row 0, extra rows]
    m = 4 + extra
    offset = BOX_BLOCK * (nodes - 1)
    col = 4 * (nodes - 1)
    previous = offset - BOX_BLOCK
    for q in range(m):
        factors[offset + 3 * m + q] = factors[previous + 36 + q] if q < 4 else 0.0
        factors[offset + 2 * m + q] = factors[previous + 44 + q] if q < 4 else 0.0
    for r in range(m):
        if r != 2 and r != 3:
            part, count = _gather_row(ab, kl, ku, col + 2 + (r if r < 2 else r - 2), col, m, factors, offset + m * r)
            total += part
            nonzero += count
    band_nonzero = 0
    for d in range(ab.shape[0]):
        for c in range(n):
            band_nonzero += ab[d, c] != 0.0
    if band_nonzero != nonzero:
        raise ValueError("a Jacobian entry lies outside the box scheme's block structure (see newton.box_lu)")
    if not math.isfinite(total):
        return False
    return _eliminate(factors, offset, m, pivots, col)


@compiled
def box_lu_solve(n: int, extra: int, pivots: NDArray[np.int64], factors: Array, b: Array) -> None:
    """Solve ``A x = b`` in place in ``b`` with the factors of :func:`box_lu`.

    Node ``j``'s stage works on ``b[4 j : 4 j + 6]``: the two entries its predecessor left (the anchor
    rows' at node 0) and box ``j``'s four, put in its block's row order; it leaves ``y_j`` (of ``L y = P b``)
    in the first four and its two remaining entries where the next stage starts.
    """
    nodes = (n - extra) // 4
    m = 4 + extra
    for j in range(nodes):  # forward
        base = 4 * j
        left_0, left_1 = b[base], b[base + 1]
        b[base], b[base + 1] = b[base + 2], b[base + 3]
        b[base + 2], b[base + 3] = left_1, left_0
        if j == nodes - 1:
            break
        offset = BOX_BLOCK * j
        for k in range(4):
            swap = pivots[base + k]
            if swap != k:
                b[base + k], b[base + swap] = b[base + swap], b[base + k]
            bk = b[base + k]
            for i in range(k + 1, 6):
                b[base + i] -= factors[offset + 48 + 4 * i + k] * bk
    offset = BOX_BLOCK * (nodes - 1)
    base = 4 * (nodes - 1)
    for k in range(m):
        swap = pivots[base + k]
        if swap != k:
            b[base + k], b[base + swap] = b[base + swap], b[base + k]
        bk = b[base + k]
        for i in range(k + 1, m):
            b[base + i] -= factors[offset + m * i + k] * bk
    for k in range(m - 1, -1, -1):  # backward: the last stage, then node by node
        s = b[base + k]
        for c in range(k + 1, m):
            s -= factors[offset + m * k + c] * b[base + c]
        b[base + k] = s / factors[offset + m * k + k]
    for j in range(nodes - 2, -1, -1):
        offset = BOX_BLOCK * j
        base = 4 * j
        for k in range(3, -1, -1):
            s = b[base + k]
            for c in range(k + 1, 8):
                s -= factors[offset + 8 * k + c] * b[base + c]
            b[base + k] = s / factors[offset + 9 * k]


@compiled
def scaled_max(values: Array, weights: Array) -> tuple[float, int]:
    """``max |values * weights|`` and where it is (the first non-finite entry wins, as infinity)."""
    largest = -1.0
    where = 0
    for i in range(values.size):
        v = abs(values[i] * weights[i])
        if not np.isfinite(v):
            return np.inf, i
        if v > largest:
            largest = v
            where = i
    return largest, where


__all__ = [
    "BOX_BLOCK",
    "box_factor_size",
    "box_lu",
    "box_lu_solve",
    "scaled_max",
]
