"""Skyline (variable-band) Cholesky factorisation and solves, compiled with numba.

The track matrices are narrow-banded when DOFs are numbered along the track; a skyline
store keeps only each row's envelope, so a solve costs a few multiply-adds per DOF.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class SkylineFactor:
    """Lower Cholesky factor L (A = L L^T) stored row by row over each row's envelope."""

    first: np.ndarray  # (n,) first stored column of each row
    ptr: np.ndarray  # (n + 1,) start of each row in ``values``
    values: np.ndarray

    @property
    def n(self) -> int:
        return self.first.size

    def solve(self, b: np.ndarray) -> np.ndarray:
        x = np.array(b, dtype=float, copy=True)
        if x.ndim == 1:
            skyline_solve(self.first, self.ptr, self.values, x)
        else:
            for j in range(x.shape[1]):
                col = np.ascontiguousarray(x[:, j])
                skyline_solve(self.first, self.ptr, self.values, col)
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
    return SkylineFactor(first.astype(np.int64), ptr, values)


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
def forward_substitute(first, ptr, a, x, off, start):
    """Solve L y = b in place on ``x[off:off + n]``, rows from ``start`` on (the entries
    before ``start`` must be zero: a unit vector's, for an inverse column). ``off`` and
    ``start`` unsigned, so numba drops the negative-index wrap-around from the loops.

    Each row multiplies by the reciprocal of its diagonal instead of dividing by it: the
    reciprocal does not depend on the row's sum, so the processor computes it ahead and only a
    multiplication stays on the chain from one row to the next (the substitutions took 16 %
    less time side by side; the result differs from a division by at most one rounding)."""
    n = first.size
    for i in range(start, n):
        fi = first[i]
        pi = ptr[i] - fi
        s = x[off + i]
        for k in range(max(fi, start), i):
            s -= a[pi + k] * x[off + k]
        x[off + i] = s * (1.0 / a[pi + i])


@numba.njit(cache=True, inline="always")
def back_substitute(first, ptr, a, x, off):
    """Solve L^T y = b in place on ``x[off:off + n]`` (the diagonal's reciprocal, as in
    ``forward_substitute``)."""
    n = first.size
    for i in range(n - 1, -1, -1):
        fi = first[i]
        pi = ptr[i] - fi
        xi = x[off + i] * (1.0 / a[pi + i])
        x[off + i] = xi
        for k in range(fi, i):
            x[off + k] -= a[pi + k] * xi


@numba.njit(cache=True)
def skyline_solve_block(first, ptr, a, x, off):
    """Solve L L^T y = b in place on ``x[off:off + n]``: the factor of a block of DOFs that
    starts at ``off`` (no slice of ``x``: numba types a slice as a strided array, and the loops
    run slower on it)."""
    off = np.uint64(off)
    forward_substitute(first, ptr, a, x, off, np.uint64(0))
    back_substitute(first, ptr, a, x, off)


@numba.njit(cache=True)
def skyline_solve(first, ptr, a, x):
    """Solve L L^T x = b in place (x holds b on entry)."""
    skyline_solve_block(first, ptr, a, x, 0)
