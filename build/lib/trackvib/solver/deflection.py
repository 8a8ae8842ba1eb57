"""Quasi-static loaded deflection: the track's static solve under one point load moved along
the chainage, and its sensitivity to the support stiffness of each rail seat.

The track is assembled once (``assemble_track``, per rail, as every run). For each load
position x_i the rail deflection under a static point load F is w_i = N_i^T K^-1 N_i F, with
N_i the rail's shape functions at x_i. One seat spring of stiffness k between DOFs a and b
adds k d d^T to K (d = e_a - e_b, b may be the fixed ground), so

    dw_i / dk = -(d^T v_i)^2 / F,   v_i = K^-1 N_i F,

and the solve that gives the deflections gives their sensitivities too (no finite
differences). The loads are grouped into blocks along the track (``block_m``); each block is
solved on the track within ``margin_m`` of it (the DOFs beyond held at zero), with one
banded Cholesky factorisation and the block's loads as right-hand sides. A deflection
decays within a few sleeper bays (the rail on its seats and the coupled ballast blocks), so
the error of the cut is far below measurement noise at the default margin (assumed, 15 m;
``tests/test_calibration_deflection.py`` compares it with the whole-track sparse solve).
Voided sleepers (a unilateral contact) are not modelled here: the solve is linear.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from .beam import element_stiffness, shear_parameter
from .mesh import dof_numbering, rail_nodes, region_index, sleeper_positions
from .properties import Region
from .track import TrackModel

# The seat springs whose stiffness the deflection depends on, in series from rail to ground:
# name -> the TrackModel array holding its value per seat.
SEAT_SPRINGS: dict[str, str] = {
    "pad.stiffness_N_per_m": "pad_k",
    "ballast.stiffness_N_per_m": "ballast_k",
    "subgrade.stiffness_N_per_m": "subgrade_k",
}
DEFAULT_MARGIN_M = 15.0  # track modelled beyond a block of loads, m (assumed, see above)
# Length of track whose loads share one factorisation, m (chosen): a solve costs about the
# block's DOFs per load, so short blocks (the margins dominate) are the cheapest.
DEFAULT_BLOCK_M = 10.0


@dataclass(frozen=True)
class StaticTrack:
    """The track's stiffness alone (free DOFs, N/m), its mesh and its seat springs: what a
    static solve needs. The same mesh, numbering and K as ``track.assemble_track`` (which
    also builds M, C and the self-weight, element by element), assembled vectorised."""

    length_m: float
    node_x_m: np.ndarray
    element_nodes: np.ndarray
    element_length_m: np.ndarray
    element_phi: np.ndarray
    rail_w_dof: np.ndarray
    rail_t_dof: np.ndarray
    sleeper_x_m: np.ndarray
    sleeper_node: np.ndarray
    sleeper_dof: np.ndarray
    ballast_dof: np.ndarray
    pad_k: np.ndarray
    ballast_k: np.ndarray
    subgrade_k: np.ndarray
    stiffness: sp.csr_matrix

    locate = TrackModel.locate  # rail DOFs and shape functions at chainages (same mesh)

    @property
    def n_dofs(self) -> int:
        return self.stiffness.shape[0]


def _rail_triplets(node_x: np.ndarray, regions: list[Region], w: np.ndarray, t: np.ndarray):
    """Rail beam element stiffness triplets, one element matrix per distinct (region,
    length); returns (rows, cols, values, phi per element)."""
    L = np.diff(node_x)
    reg = region_index(regions, 0.5 * (node_x[1:] + node_x[:-1]))
    keys = np.stack([reg.astype(float), np.round(L, 12)], axis=1)
    uniq, inv = np.unique(keys, axis=0, return_inverse=True)
    inv = inv.ravel()
    Ke = np.empty((uniq.shape[0], 4, 4))
    phi_u = np.empty(uniq.shape[0])
    for g, (r, length) in enumerate(uniq):
        p = regions[int(r)].props
        EI = p.E_Pa * p.I_m4
        kGA = p.shear_coefficient * p.shear_modulus_Pa * p.area_m2 if p.timoshenko else None
        phi_u[g] = shear_parameter(EI, kGA, length)
        Ke[g] = element_stiffness(EI, length, phi_u[g])
    idx = np.stack([w[:-1], t[:-1], w[1:], t[1:]], axis=1)  # (elements, 4)
    rows = np.repeat(idx, 4, axis=1).ravel()
    cols = np.tile(idx, (1, 4)).ravel()
    return rows, cols, Ke[inv].ravel(), phi_u[inv]


def _spring_triplets(a: np.ndarray, b: np.ndarray, k: np.ndarray):
    """Triplets of springs k between DOFs a and b (b = -1: the fixed ground)."""
    g = b >= 0
    rows = [a, a[g], b[g], b[g]]
    cols = [a, b[g], a[g], b[g]]
    vals = [k, -k[g], -k[g], k[g]]
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def static_track(length_m: float, regions: list[Region]) -> StaticTrack:
    """Mesh the track as ``mesh.build_mesh`` does and assemble its stiffness matrix (rail
    beams, pads, ballast springs, subgrade springs, ballast shear coupling), vectorised."""
    sleepers = sleeper_positions(length_m, regions)
    node_x, sleeper_node = rail_nodes(length_m, sleepers, regions)
    seat = [regions[i].props for i in region_index(regions, sleepers)]
    rigid = np.array([p.rigid_subgrade for p in seat], dtype=bool)
    w, t, s, b, n = dof_numbering(node_x.size, sleeper_node, ~rigid)
    pad_k = np.array([p.pad_stiffness_N_per_m for p in seat])
    ballast_k = np.array([p.ballast_stiffness_N_per_m for p in seat])
    subgrade_k = np.where(rigid, 0.0, [p.subgrade_stiffness_N_per_m for p in seat])
    shear = np.array([p.ballast_shear_stiffness_N_per_m for p in seat])
    rr, rc, rv, phi = _rail_triplets(node_x, regions, w, t)
    parts = [
        (rr, rc, rv),
        _spring_triplets(w[sleeper_node], s, pad_k),
        _spring_triplets(s, b, ballast_k),
    ]
    parts.append(_spring_triplets(b[~rigid], np.full(int((~rigid).sum()), -1), subgrade_k[~rigid]))
    pair = (b[:-1] >= 0) & (b[1:] >= 0)
    ks = 0.5 * (shear[:-1] + shear[1:])[pair]
    parts.append(_spring_triplets(b[:-1][pair], b[1:][pair], ks))
    K = sp.csr_matrix(
        (
            np.concatenate([p[2] for p in parts]),
            (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])),
        ),
        shape=(n, n),
    )
    n_el = node_x.size - 1
    return StaticTrack(
        length_m,
        node_x,
        np.stack([np.arange(n_el), np.arange(1, n_el + 1)], axis=1),
        np.diff(node_x),
        phi,
        w,
        t,
        sleepers,
        sleeper_node,
        s,
        b,
        pad_k,
        ballast_k,
        subgrade_k,
        K,
    )


def seat_spring_dofs(track: StaticTrack, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Per seat, the two DOFs (a, b) the spring ``name`` joins; b = -1 for the fixed ground.
    Raises ValueError when the track has no such spring (a rigid subgrade)."""
    w = track.rail_w_dof[track.sleeper_node]
    s, b = track.sleeper_dof, track.ballast_dof
    if name == "pad.stiffness_N_per_m":
        return w, s
    if name == "ballast.stiffness_N_per_m":
        return s, b
    if name == "subgrade.stiffness_N_per_m":
        if np.any(b < 0):
            raise ValueError("the track has a rigid subgrade: there is no subgrade spring to fit")
        return b, np.full(b.shape, -1, dtype=np.int64)
    raise ValueError(f"unknown seat spring {name!r}; known: {', '.join(SEAT_SPRINGS)}")


def upper_band(K: sp.spmatrix) -> tuple[np.ndarray, int]:
    """Upper band storage of a symmetric sparse matrix, ab[u + i - j, j] = K[i, j] (i <= j),
    as scipy.linalg.solveh_banded takes it; returns (ab, u)."""
    coo = sp.triu(K).tocoo()
    u = int((coo.col - coo.row).max()) if coo.nnz else 0
    ab = np.zeros((u + 1, K.shape[0]))
    np.add.at(ab, (u + coo.row - coo.col, coo.col), coo.data)
    return ab, u


@dataclass(frozen=True)
class Block:
    """Loads solved together: their indices, the DOF range [lo, hi) modelled, the seats in
    it, and the loads' rail DOFs (local) and shape-function values."""

    loads: np.ndarray
    lo: int
    hi: int
    seats: np.ndarray
    load_dofs: np.ndarray  # (loads, 4) local DOF indices
    load_shape: np.ndarray  # (loads, 4)


class LoadedDeflection:
    """The static deflection under a point load at each of ``x_m`` (chainage, m) on the track
    of ``regions`` from ``start_m`` over ``length_m``, as a function of one seat spring's
    stiffness per seat (``spring``, a key of SEAT_SPRINGS). The track is assembled once;
    ``solve`` factorises it per stiffness vector."""

    def __init__(
        self,
        regions: list[Region],
        length_m: float,
        x_m: np.ndarray,
        load_N: float,
        spring: str,
        margin_m: float = DEFAULT_MARGIN_M,
        block_m: float = DEFAULT_BLOCK_M,
    ) -> None:
        if not load_N > 0:
            raise ValueError(f"the load must be above 0 N, got {load_N!r}")
        self.track = track = static_track(length_m, regions)
        self.x_m = np.asarray(x_m, dtype=float)
        lo_x, hi_x = track.node_x_m[0], track.node_x_m[-1]
        if self.x_m.size == 0 or self.x_m.min() < lo_x or self.x_m.max() > hi_x:
            raise ValueError(f"the load positions must lie on the track, {lo_x:g} to {hi_x:g} m")
        self.load_N = float(load_N)
        self.spring = spring
        self.a, self.b = seat_spring_dofs(track, spring)
        self.base_k = np.asarray(getattr(track, SEAT_SPRINGS[spring]), dtype=float).copy()
        ab, self.u = upper_band(track.stiffness)
        self._remove(ab, self.base_k)
        self.ab_rest = ab  # K without the fitted spring
        self.blocks = self._blocks(margin_m, block_m)

    @property
    def seat_x_m(self) -> np.ndarray:
        return self.track.sleeper_x_m

    def _add(self, ab: np.ndarray, k: np.ndarray, sign: float = 1.0) -> None:
        """Add (sign +1) or remove (-1) the springs k (per seat) into the band ``ab``."""
        u, a, b = self.u, self.a, self.b
        np.add.at(ab, (np.full(a.size, u), a), sign * k)
        g = b >= 0
        np.add.at(ab, (np.full(int(g.sum()), u), b[g]), sign * k[g])
        i, j = np.minimum(a[g], b[g]), np.maximum(a[g], b[g])
        np.add.at(ab, (u + i - j, j), -sign * k[g])

    def _remove(self, ab: np.ndarray, k: np.ndarray) -> None:
        self._add(ab, k, -1.0)

    def _blocks(self, margin_m: float, block_m: float) -> list[Block]:
        tr = self.track
        order = np.argsort(self.x_m, kind="stable")
        xs = self.x_m[order]
        bins = np.floor((xs - xs[0]) / block_m).astype(np.int64)
        cut = np.concatenate([[0], np.flatnonzero(np.diff(bins)) + 1, [xs.size]])
        dofs, shape = tr.locate(self.x_m)
        out = []
        n_nodes = tr.node_x_m.size
        for lo_i, hi_i in itertools.pairwise(cut):
            loads = order[lo_i:hi_i]
            n_lo = max(0, int(np.searchsorted(tr.node_x_m, xs[lo_i] - margin_m)) - 1)
            n_hi = min(n_nodes - 1, int(np.searchsorted(tr.node_x_m, xs[hi_i - 1] + margin_m)))
            lo = int(tr.rail_w_dof[n_lo])
            hi = int(tr.rail_w_dof[n_hi + 1]) if n_hi + 1 < n_nodes else tr.n_dofs
            seats = np.flatnonzero((tr.sleeper_node >= n_lo) & (tr.sleeper_node <= n_hi))
            out.append(Block(loads, lo, hi, seats, dofs[loads] - lo, shape[loads]))
        return out

    def solve(
        self, k: np.ndarray, sensitivity: bool = True, groups: np.ndarray | None = None
    ) -> tuple[np.ndarray, sp.csr_matrix | None]:
        """Deflection under the load at each position (m, down +) with the spring stiffness
        ``k`` per seat (N/m), and (if ``sensitivity``) its derivative as a sparse matrix
        (positions x seats, m per N/m): dw_i/dk_seat, or, with ``groups`` (a group index per
        seat, non-decreasing along the track), dw_i/dk_group when every seat of a group takes
        the group's value (positions x groups)."""
        k = np.asarray(k, dtype=float)
        ab = self.ab_rest.copy()
        self._add(ab, k)
        w = np.zeros(self.x_m.size)
        rows, cols, vals = [], [], []
        F = self.load_N
        for blk in self.blocks:
            m = blk.loads.size
            rhs = np.zeros((blk.hi - blk.lo, m))
            at = (blk.load_dofs, np.arange(m)[:, None])
            np.add.at(rhs, at, F * blk.load_shape)
            v = sla.solveh_banded(ab[:, blk.lo : blk.hi], rhs, check_finite=False)
            w[blk.loads] = np.einsum("lk,lk->l", blk.load_shape, v[at])
            if sensitivity:
                d = v[self.a[blk.seats] - blk.lo]
                b = self.b[blk.seats]
                inside = b >= 0
                d[inside] -= v[b[inside] - blk.lo]
                sens = -(d.T**2) / F  # (loads, seats)
                col = blk.seats
                if groups is not None:
                    g = groups[blk.seats]
                    g0 = int(g.min())
                    hot = np.zeros((g.size, int(g.max()) - g0 + 1))
                    hot[np.arange(g.size), g - g0] = 1.0
                    sens, col = sens @ hot, np.arange(g0, g0 + hot.shape[1])
                rows.append(np.repeat(blk.loads, col.size))
                cols.append(np.tile(col, m))
                vals.append(sens.ravel())
        if not sensitivity:
            return w, None
        n_col = self.seat_x_m.size if groups is None else int(groups.max()) + 1
        S = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(self.x_m.size, n_col),
        )
        return w, S
