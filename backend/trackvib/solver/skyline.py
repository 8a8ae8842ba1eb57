"""Skyline (variable-band) Cholesky factorisation, and its solves in a fixed-band form,
compiled with numba.

The track matrices are narrow-banded when DOFs are numbered along the track. The factor is
computed over each row's envelope (the skyline), then copied into a fixed-width band for the
solves (zeros where a row's envelope is narrower), so that every row does the same work and
the loops have one trip count. A substitution's rows depend on each other one after another:
row i needs the row just solved. The solves take the rows four at a time: the four rows'
terms in the columns solved before them (all known) are summed side by side, four independent
chains of operations the processor runs in parallel, and only the few terms inside the group
are left one after another. Each row still sums its own terms in the skyline loop's order, from
the farthest column to the nearest, and a zero term leaves a difference unchanged, so the
result is the skyline solve's bit for bit (``tests/test_skyline.py``); on the reference track
(2,002 DOFs, at most 10 entries left of the diagonal, 3.6 on average) a solve takes about half
the time of the skyline loops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

# rows a substitution takes at a time, and the zero columns the band carries in front so that
# the group's rows read it with one shared column index
GROUP = 4
PAD = GROUP - 1


@dataclass(frozen=True)
class SkylineFactor:
    """Lower Cholesky factor L (A = L L^T): stored row by row over each row's envelope
    (``first``, ``ptr``, ``values``), and as a band for the solves: with ``w`` the widest row's
    entries left of the diagonal (at least 1), ``lower[i, PAD + d] = L[i, i - w + d]`` for
    d < w, zero outside L and in the first ``PAD`` columns, and ``diag_inv[i] = 1 / L[i, i]``."""

    first: np.ndarray  # (n,) first stored column of each row
    ptr: np.ndarray  # (n + 1,) start of each row in ``values``
    values: np.ndarray
    lower: np.ndarray  # (n, PAD + w)
    diag_inv: np.ndarray  # (n,)

    @property
    def n(self) -> int:
        return self.first.size

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.array(b, dtype=float, copy=True)
        if x.ndim == 1:
            band_solve_block(self.lower, self.diag_inv, x, 0)
        else:
            for j in range(x.shape[1]):
                col = np.ascontiguousarray(x[:, j])
                band_solve_block(self.lower, self.diag_inv, col, 0)
                x[:, j] = col
        return x


def factorize(A: sp.spmatrix) -> SkylineFactor:
    """Cholesky factor of a symmetric positive definite sparse matrix."""
    A = sp.csr_matrix(A)
    A.sum_duplicates()
    lower = sp.tril(A, format="csr")
    n = A.shape[0]
    first = np.arange(n)
    rows = np.repeat(np.arange(n), np.diff(lower.indptr))
    np.minimum.at(first, rows, lower.indices)
    width = np.arange(n) - first + 1
    ptr = np.concatenate([[0], np.cumsum(width)]).astype(np.int64)
    values = np.zeros(ptr[-1])
    values[ptr[rows] + lower.indices - first[rows]] = lower.data
    ok = _skyline_cholesky(first.astype(np.int64), ptr, values)
    if ok >= 0:
        raise np.linalg.LinAlgError(f"matrix is not positive definite (row {ok})")
    return SkylineFactor(first.astype(np.int64), ptr, values, *band(first, ptr, values))


def band(first: np.ndarray, ptr: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``SkylineFactor``'s band (lower, diag_inv) from its skyline storage."""
    n = first.size
    width = np.arange(n) - first  # entries left of the diagonal
    w = max(1, int(width.max(initial=0)))
    row = np.repeat(np.arange(n), width)
    # each entry's place in its row, 0 at the row's first column
    place = np.arange(row.size) - np.repeat(np.cumsum(width) - width, width)
    col = first[row] + place
    lower = np.zeros((n, PAD + w))
    lower[row, PAD + w - (row - col)] = values[ptr[row] + place]
    diag_inv = 1.0 / values[ptr[1:] - 1] if n else np.zeros(0)
    return lower, diag_inv


@numba.njit(cache=True)
def _skyline_cholesky(first, ptr, a):
    n = first.size
    for i in range(n):
        fi = first[i]
        pi = ptr[i] - fi
        for j in range(fi, i + 1):
            fj = first[j]
            pj = ptr[j] - fj
            s = a[pi + j]
            k0 = fi if fi > fj else fj
            for k in range(k0, j):
                s -= a[pi + k] * a[pj + k]
            if j < i:
                a[pi + j] = s / a[pj + j]
            else:
                if s <= 0.0:
                    return i
                a[pi + i] = np.sqrt(s)
    return -1


@numba.njit(cache=True, inline="always")
def _forward_row(lower, diag_inv, x, off, i):
    """Row i (unsigned) of ``band_forward`` alone: its terms from the farthest column inside
    the matrix to the nearest."""
    w = np.uint64(lower.shape[1] - PAD)
    p = np.uint64(PAD)
    s = x[off + i]
    for d in range(w - min(i, w), w):
        s -= lower[i, p + d] * x[off + i - w + d]
    x[off + i] = s * diag_inv[i]


@numba.njit(cache=True, inline="always")
def _back_row(lower, diag_inv, x, off, i):
    """Row i of ``band_back`` alone: its terms from the farthest row of L^T inside the matrix
    to the nearest."""
    n = lower.shape[0]
    w = lower.shape[1] - PAD
    s = x[off + np.uint64(i)]
    for d in range(max(i + w - n + 1, 0), w):
        s -= lower[i + w - d, PAD + d] * x[off + np.uint64(i + w - d)]
    x[off + np.uint64(i)] = s * diag_inv[i]


@numba.njit(cache=True)
def band_forward(lower, diag_inv, x, off, start):
    """Solve L y = b in place on ``x[off:off + n]``, rows from ``start`` on (the entries
    before ``start`` must be zero: a unit vector's, for an inverse column). ``off`` and
    ``start`` unsigned, so numba drops the negative-index wrap-around from the loops.

    Rows four at a time (the module's docstring); the first ``w`` rows, whose band reaches
    before row 0, and the last few one at a time. Each multiplies by the diagonal's
    reciprocal, which the processor computes ahead of the row's sum."""
    n = np.uint64(lower.shape[0])
    w = np.uint64(lower.shape[1] - PAD)
    p = np.uint64(PAD)
    i = start
    while i < n and i < w:
        _forward_row(lower, diag_inv, x, off, i)
        i += np.uint64(1)
    while i + np.uint64(GROUP) <= n:
        i1, i2, i3 = i + np.uint64(1), i + np.uint64(2), i + np.uint64(3)
        s0 = x[off + i]
        s1 = x[off + i1]
        s2 = x[off + i2]
        s3 = x[off + i3]
        base = off + i - w
        for t in range(w):  # the columns i - w .. i - 1, solved before the group
            xk = x[base + t]
            s0 -= lower[i, p + t] * xk
            s1 -= lower[i1, p - np.uint64(1) + t] * xk
            s2 -= lower[i2, p - np.uint64(2) + t] * xk
            s3 -= lower[i3, t] * xk
        e = p + w  # the band index one past the diagonal's left neighbour
        x0 = s0 * diag_inv[i]
        s1 -= lower[i1, e - np.uint64(1)] * x0
        x1 = s1 * diag_inv[i1]
        s2 -= lower[i2, e - np.uint64(2)] * x0
        s2 -= lower[i2, e - np.uint64(1)] * x1
        x2 = s2 * diag_inv[i2]
        s3 -= lower[i3, e - np.uint64(3)] * x0
        s3 -= lower[i3, e - np.uint64(2)] * x1
        s3 -= lower[i3, e - np.uint64(1)] * x2
        x3 = s3 * diag_inv[i3]
        x[off + i] = x0
        x[off + i1] = x1
        x[off + i2] = x2
        x[off + i3] = x3
        i += np.uint64(GROUP)
    while i < n:
        _forward_row(lower, diag_inv, x, off, i)
        i += np.uint64(1)


@numba.njit(cache=True)
def band_back(lower, diag_inv, x, off):
    """Solve L^T y = b in place on ``x[off:off + n]`` (as ``band_forward``, from the last row
    up: each row's terms from the farthest row of L^T to the nearest). Row i of L^T is column
    i of L, read from the band as ``lower[i + w - d, PAD + d]``: the rows the loop reads slide
    with it, so they stay in cache, and the factor needs no second band."""
    n = lower.shape[0]
    w = lower.shape[1] - PAD
    i = n - 1
    while i >= 0 and i + w >= n:
        _back_row(lower, diag_inv, x, off, i)
        i -= 1
    while i >= GROUP - 1:
        ui = np.uint64(i)
        i1, i2, i3 = ui - np.uint64(1), ui - np.uint64(2), ui - np.uint64(3)
        uw = np.uint64(w)
        p = np.uint64(PAD)
        s0 = x[off + ui]
        s1 = x[off + i1]
        s2 = x[off + i2]
        s3 = x[off + i3]
        for t in range(uw):  # the rows of L^T i + w down to i + 1, solved before the group
            k = ui + uw - t
            xk = x[off + k]
            s0 -= lower[k, p + t] * xk
            s1 -= lower[k, p - np.uint64(1) + t] * xk
            s2 -= lower[k, p - np.uint64(2) + t] * xk
            s3 -= lower[k, t] * xk
        e = p + uw
        x0 = s0 * diag_inv[ui]
        s1 -= lower[ui, e - np.uint64(1)] * x0
        x1 = s1 * diag_inv[i1]
        s2 -= lower[ui, e - np.uint64(2)] * x0
        s2 -= lower[i1, e - np.uint64(1)] * x1
        x2 = s2 * diag_inv[i2]
        s3 -= lower[ui, e - np.uint64(3)] * x0
        s3 -= lower[i1, e - np.uint64(2)] * x1
        s3 -= lower[i2, e - np.uint64(1)] * x2
        x3 = s3 * diag_inv[i3]
        x[off + ui] = x0
        x[off + i1] = x1
        x[off + i2] = x2
        x[off + i3] = x3
        i -= GROUP
    while i >= 0:
        _back_row(lower, diag_inv, x, off, i)
        i -= 1


@numba.njit(cache=True)
def band_solve_block(lower, diag_inv, x, off):
    """Solve L L^T y = b in place on ``x[off:off + n]``: the factor of a block of DOFs that
    starts at ``off`` (no slice of ``x``: numba types a slice as a strided array, and the loops
    run slower on it)."""
    off = np.uint64(off)
    band_forward(lower, diag_inv, x, off, np.uint64(0))
    band_back(lower, diag_inv, x, off)
