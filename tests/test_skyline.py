"""The skyline Cholesky factorisation and solve against numpy on random SPD matrices with a
variable band (profile), the shape the track matrices have."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from trackvib.solver.compliance import inverse_columns
from trackvib.solver.skyline import factorize


def random_profile_spd(n: int, max_band: int, rng: np.random.Generator):
    """A symmetric positive definite matrix whose row i is non-zero from column first[i] to
    the diagonal (a random variable band), and that profile."""
    first = np.array([rng.integers(max(0, i - max_band), i + 1) for i in range(n)])
    A = np.zeros((n, n))
    for i in range(n):
        A[i, first[i] : i] = rng.uniform(-1.0, 1.0, i - first[i])
        if first[i] < i:
            A[i, first[i]] = rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.0)  # envelope edge
    A = A + A.T
    A[np.diag_indices(n)] = np.abs(A).sum(axis=1) + rng.uniform(0.1, 2.0, n)  # dominant
    return A, first


def dense_lower(factor) -> np.ndarray:
    """The skyline factor written out as a dense lower-triangular matrix."""
    n = factor.n
    L = np.zeros((n, n))
    for i in range(n):
        f = factor.first[i]
        L[i, f : i + 1] = factor.values[factor.ptr[i] : factor.ptr[i + 1]]
    return L


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_factor_profile_and_values_match_numpy_cholesky(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 60))
    A, first = random_profile_spd(n, max_band=int(rng.integers(1, 8)), rng=rng)
    factor = factorize(sp.csr_matrix(A))
    # the stored envelope is the first non-zero column of each row of the lower triangle
    assert np.array_equal(factor.first, first)
    assert np.array_equal(np.diff(factor.ptr), np.arange(n) - first + 1)
    # Cholesky has no fill outside the envelope, so the dense factor is numpy's
    L = dense_lower(factor)
    assert np.allclose(L, np.linalg.cholesky(A), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("seed", [4, 5, 6])
def test_solve_matches_numpy(seed):
    rng = np.random.default_rng(seed)
    n = 40
    A, _ = random_profile_spd(n, max_band=6, rng=rng)
    factor = factorize(sp.csr_matrix(A))
    b = rng.normal(size=n)
    b0 = b.copy()
    x = factor.solve(b)
    assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-10, atol=1e-12)
    assert np.allclose(A @ x, b, atol=1e-10)
    assert np.array_equal(b, b0)  # solve leaves its input alone
    B = rng.normal(size=(n, 3))
    X = factor.solve(B)
    assert np.allclose(X, np.linalg.solve(A, B), rtol=1e-10, atol=1e-12)


def test_duplicate_entries_are_summed_and_upper_triangle_ignored():
    rng = np.random.default_rng(7)
    A, _ = random_profile_spd(12, max_band=3, rng=rng)
    coo = sp.coo_matrix(A)
    # the same matrix given as two halves of every entry
    twice = sp.coo_matrix(
        (
            np.concatenate([coo.data / 2, coo.data / 2]),
            (np.concatenate([coo.row, coo.row]), np.concatenate([coo.col, coo.col])),
        ),
        shape=A.shape,
    )
    b = rng.normal(size=12)
    assert np.allclose(factorize(twice).solve(b), np.linalg.solve(A, b), rtol=1e-10)


def test_not_positive_definite_is_refused_with_the_row():
    A = np.array([[4.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 3.0]])  # singular 2x2 block
    with pytest.raises(np.linalg.LinAlgError, match="row 1"):
        factorize(sp.csr_matrix(A))


def skyline_order_solve(factor, b: np.ndarray, start: int = 0) -> np.ndarray:
    """L L^T x = b in plain Python on the factor's own L, in the skyline loops' order: each
    row of the forward substitution sums its terms from its first envelope column (or
    ``start``: b is zero before it) to the diagonal's left neighbour, each row of the back
    substitution (a column of L) from its farthest row up, and each multiplies by the
    diagonal's reciprocal."""
    L = dense_lower(factor)
    first = factor.first
    n = b.size
    x = b.astype(float).copy()
    for i in range(start, n):
        s = x[i]
        for k in range(max(first[i], start), i):
            s -= L[i, k] * x[k]
        x[i] = s * (1.0 / L[i, i])
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(n - 1, i, -1):
            if first[k] <= i:
                s -= L[k, i] * x[k]
        x[i] = s * (1.0 / L[i, i])
    return x


@pytest.mark.parametrize("n", [1, 2, 3, 5, 8, 9, 31, 64])
def test_band_solve_is_the_skyline_order_bit_for_bit(n):
    """The band solve takes rows four at a time, yet each row adds the same products in the
    same order as a row-by-row skyline solve: the same doubles, not only close ones."""
    rng = np.random.default_rng(100 + n)
    A, _ = random_profile_spd(n, max_band=min(7, n), rng=rng)
    factor = factorize(sp.csr_matrix(A))
    b = rng.normal(size=n)
    assert np.array_equal(factor.solve(b), skyline_order_solve(factor, b))


def test_inverse_columns_start_at_their_dof_bit_for_bit():
    """A compliance column's forward substitution starts at its DOF (the unit vector is zero
    before it) and gives the same doubles as the skyline order from there, inside the window
    it keeps."""
    rng = np.random.default_rng(11)
    n = 45
    A, _ = random_profile_spd(n, max_band=6, rng=rng)
    factor = factorize(sp.csr_matrix(A))
    dofs = np.array([0, 3, 4, 17, 30, 44])
    col_of_dof, col_first, col_ptr, values = inverse_columns(factor, dofs, n)
    for d in dofs:
        c = col_of_dof[d]
        e = np.zeros(n)
        e[d] = 1.0
        expected = skyline_order_solve(factor, e, start=int(d))
        got = values[col_ptr[c] : col_ptr[c + 1]]
        lo = col_first[c]
        assert np.array_equal(got, expected[lo : lo + got.size])
        assert np.allclose(expected, np.linalg.solve(A, e), rtol=1e-9, atol=1e-12)
