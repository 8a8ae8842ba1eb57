"""Track compliances: windowed columns of the inverse effective matrix at the DOFs where the
nonlinear forces (wheel contacts, void gaps) act."""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np

from . import share
from .kernel import Compliance
from .model import Model
from .skyline import SkylineFactor, band_back, band_forward
from .statics import void_arrays

COLUMN_CUTOFF = 1e-14  # relative size below which an inverse-matrix entry is dropped


def inverse_columns(
    factor: SkylineFactor,
    dofs: np.ndarray,
    n: int,
    progress: Callable[[float], None] | None = None,
    offset: int = 0,
):
    """Windowed columns of the inverse effective matrix for the given DOFs.

    ``factor`` is that of the block of DOFs ``offset:offset + factor.n`` (the whole matrix by
    default) of an ``n``-DOF track; ``dofs`` are track DOFs inside it. One compiled solve per
    column, ``progress(fraction of the columns done)`` every 256 columns. Returns (column of
    each DOF or -1, first row of each column, start of each column in the values, values),
    rows in the track's numbering."""
    dofs = np.asarray(dofs, dtype=np.int64)
    col_of_dof = -np.ones(n, dtype=np.int64)
    col_of_dof[dofs] = np.arange(dofs.size)
    firsts, lengths, chunks = [], [], []
    for j0 in range(0, dofs.size, 256):
        if progress is not None and j0:
            progress(j0 / dofs.size)
        f, ln, v = _columns(
            factor.lower, factor.diag_inv, dofs[j0 : j0 + 256] - offset, COLUMN_CUTOFF
        )
        firsts.append(f + offset)
        lengths.append(ln)
        chunks.append(v)
    if not dofs.size:
        return col_of_dof, np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(0)
    lengths = np.concatenate(lengths)
    ptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    return col_of_dof, np.concatenate(firsts), ptr, np.concatenate(chunks)


@numba.njit(cache=True)
def _columns(lower, diag_inv, dofs, cutoff):
    """Columns ``dofs`` of (L L^T)^-1 from the factor L in band form, each cut where its entries
    fall below ``cutoff`` times its largest: (first rows, lengths, values one after another).

    The forward substitution starts at the column's DOF (the unit vector is zero before it),
    otherwise the arithmetic of ``SkylineFactor.solve``."""
    n = diag_inv.size
    m = dofs.size
    firsts = np.zeros(m, dtype=np.int64)
    lengths = np.zeros(m, dtype=np.int64)
    values = np.empty(max(16, 64 * m))
    used = 0
    x = np.zeros(n)
    for j in range(m):
        d = dofs[j]
        x[:] = 0.0
        x[d] = 1.0
        band_forward(lower, diag_inv, x, np.uint64(0), np.uint64(d))
        band_back(lower, diag_inv, x, np.uint64(0))
        big = 0.0
        for i in range(n):
            if abs(x[i]) > big:
                big = abs(x[i])
        lo = 0
        while abs(x[lo]) <= cutoff * big:
            lo += 1
        hi = n
        while abs(x[hi - 1]) <= cutoff * big:
            hi -= 1
        if used + hi - lo > values.size:
            grown = np.empty(2 * (used + hi - lo))
            grown[:used] = values[:used]
            values = grown
        values[used : used + hi - lo] = x[lo:hi]
        firsts[j] = lo
        lengths[j] = hi - lo
        used += hi - lo
    return firsts, lengths, values[:used].copy()


def shared_columns(
    factor: SkylineFactor,
    dofs: np.ndarray,
    n: int,
    key: str | None,
    progress: Callable[[float], None] | None = None,
    offset: int = 0,
):
    """``inverse_columns``, with the columns already computed for the factor ``key``
    (``share``: the factor's content key) taken from the shared store and only the others
    solved. Each column is solved alone from its unit vector, so the result is bit for bit
    ``inverse_columns``'s. A None key (or sharing off) solves them all.

    The store keeps the columns in the block's own numbering (DOFs and first rows less
    ``offset``): a block equal in content to another one elsewhere on the track, or on another
    window's, has the same factor and shares its columns too."""
    if key is None or not share.STORE.enabled:
        return inverse_columns(factor, dofs, n, progress, offset)
    dofs = np.asarray(dofs, dtype=np.int64)
    local = dofs - offset
    stored = share.STORE.get("columns", key)
    if stored is None:  # none solved yet: solve them all, keep a frozen copy
        out = inverse_columns(factor, dofs, n, progress, offset)
        _, firsts, ptr, values = out
        order = np.argsort(local, kind="stable")
        kept = (
            local[order],
            firsts[order] - offset,
            ptr[:-1][order],
            np.diff(ptr)[order],
            values.copy(),
        )
        share.STORE.put("columns", key, share.freeze(kept), share.n_bytes(kept))
        return out
    have, firsts, starts, lengths, values = stored  # sorted by DOF
    at = np.minimum(np.searchsorted(have, local), max(have.size - 1, 0))
    missing = dofs[have[at] != local] if have.size else dofs
    if missing.size:  # solve the others, add them to the store
        _, m_first, m_ptr, m_values = inverse_columns(factor, missing, n, progress, offset)
        merged = _merge(stored, missing - offset, m_first - offset, m_ptr, m_values)
        share.STORE.put("columns", key, share.freeze(merged), share.n_bytes(merged))
        have, firsts, starts, lengths, values = merged
        at = np.searchsorted(have, local)
    col_of_dof = -np.ones(n, dtype=np.int64)
    col_of_dof[dofs] = np.arange(dofs.size)
    if not dofs.size:
        return col_of_dof, np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(0)
    ln = lengths[at]
    ptr = np.concatenate([[0], np.cumsum(ln)]).astype(np.int64)
    gather = np.repeat(starts[at] - ptr[:-1], ln) + np.arange(ptr[-1])
    return col_of_dof, firsts[at] + offset, ptr, values[gather]


def _merge(stored: tuple, dofs: np.ndarray, firsts: np.ndarray, ptr: np.ndarray, values):
    """The stored columns (DOFs sorted, first rows, starts, lengths, values) with the columns
    of ``dofs`` added (``inverse_columns``'s first rows, starts and values)."""
    have, s_first, s_start, s_len, s_values = stored
    all_dofs = np.concatenate([have, dofs])
    order = np.argsort(all_dofs, kind="stable")
    return (
        all_dofs[order],
        np.concatenate([s_first, firsts])[order],
        np.concatenate([s_start, ptr[:-1] + s_values.size])[order],
        np.concatenate([s_len, np.diff(ptr)])[order],
        np.concatenate([s_values, values]),
    )


def nonlinear_dofs(model: Model) -> np.ndarray:
    """Track DOFs where a nonlinear force acts: under every Hertz wheel at any step, and the
    sleeper and ballast DOFs of the voided sleepers (sorted, unique)."""
    veh = model.res.vehicle
    wheel_rows = np.flatnonzero(veh.wheel_dof >= 0)
    contact_dofs = (
        np.unique(model.contact_dofs[:, wheel_rows].ravel())
        if wheel_rows.size
        else np.zeros(0, dtype=np.int64)
    )
    void_s, void_b, *_ = void_arrays(model.track, model.excitation.voids)
    return np.unique(np.concatenate([contact_dofs, void_s, void_b[void_b >= 0]])).astype(np.int64)


def track_compliance(
    model: Model,
    factor: SkylineFactor,
    progress: Callable[[float], None] | None = None,
    key: str | None = None,
) -> Compliance:
    """The kernel's compliance columns for ``model`` (``key``: the factor's, to share them:
    ``shared_columns``)."""
    n = model.track.n_dofs
    return Compliance(*shared_columns(factor, nonlinear_dofs(model), n, key, progress))
