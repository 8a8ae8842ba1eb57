"""Static track solutions: the linear track under given forces, with unilateral void gaps."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .errors import SolverError
from .track import TrackModel, Void

if TYPE_CHECKING:
    from scipy.sparse.linalg import SuperLU


def void_arrays(track: TrackModel, voids: tuple[Void, ...]):
    """Per void: sleeper DOF, ballast DOF (-1: fixed), gap (m), ballast stiffness (N/m) and
    damping (N s/m)."""
    s = np.array([track.sleeper_dof[v.sleeper] for v in voids], dtype=np.int64)
    b = np.array([track.ballast_dof[v.sleeper] for v in voids], dtype=np.int64)
    gap = np.array([v.gap_m for v in voids], dtype=float)
    k = np.array([track.ballast_k[v.sleeper] for v in voids], dtype=float)
    c = np.array([track.ballast_c[v.sleeper] for v in voids], dtype=float)
    return s, b, gap, k, c


def stiffness_factor(stiffness: sp.spmatrix) -> SuperLU | None:
    """The sparse LU factor of a track stiffness matrix: the factorisation ``spsolve`` does
    (``splu`` with its ordering, the same solution bit for bit), for the static solves of a
    run to share; None if the matrix is singular (``static_track`` then solves as before)."""
    import scipy.sparse.linalg as spla  # where used: a run without a static start skips it

    try:
        return spla.splu(sp.csc_matrix(stiffness), permc_spec="COLAMD")
    except RuntimeError:
        return None


def static_track(
    track: TrackModel,
    force: np.ndarray,
    tol: float = 1e-12,
    factor: SuperLU | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Static track displacements under ``force`` with unilateral void gaps (active set).
    ``factor``: the stiffness's (``stiffness_factor``), when the caller has it; used only
    without voids.

    Returns (displacements, void forces)."""
    import scipy.sparse.linalg as spla  # where used: a run without a static start skips it

    voids = track.voids
    if not voids and factor is not None:
        return factor.solve(force), np.zeros(0)
    K = track.stiffness.tocsc()
    if not voids:
        return spla.spsolve(K, force), np.zeros(0)
    s, b, gap, k, _ = void_arrays(track, voids)
    active = np.ones(len(voids), dtype=bool)
    for _ in range(4 * len(voids) + 10):
        rows, cols, vals = [], [], []
        f = force.copy()
        for i in np.flatnonzero(active):
            idx = [s[i]] + ([b[i]] if b[i] >= 0 else [])
            sgn = [1.0, -1.0][: len(idx)]
            for p, sp_ in zip(idx, sgn, strict=True):
                for q, sq in zip(idx, sgn, strict=True):
                    rows.append(p)
                    cols.append(q)
                    vals.append(k[i] * sp_ * sq)
            f[s[i]] += k[i] * gap[i]
            if b[i] >= 0:
                f[b[i]] -= k[i] * gap[i]
        Ka = K + sp.csc_matrix((vals, (rows, cols)), shape=K.shape)
        u = spla.spsolve(Ka.tocsc(), f)
        rel = u[s] - np.where(b >= 0, u[np.maximum(b, 0)], 0.0) - gap
        new_active = rel > tol * max(1.0, np.abs(gap).max())
        if np.array_equal(new_active, active):
            return u, np.where(active, k * rel, 0.0)
        active = new_active
    raise SolverError("static equilibrium with voided sleepers did not settle", time_s=0.0)
