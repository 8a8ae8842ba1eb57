"""Assembly of the track's global sparse M, C, K and gravity vector from a mesh: rail beam
elements, pad / ballast / subgrade springs and dampers, sleeper and ballast masses, and the
ballast shear coupling between neighbouring blocks. Assembled once per run."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .beam import element_mass, element_stiffness, rayleigh_coefficients, shear_parameter
from .mesh import TrackMesh
from .presets import GRAVITY_M_PER_S2
from .properties import TrackProperties, Void

_TWO = np.array([[1.0, -1.0], [-1.0, 1.0]])  # a two-node spring's pattern
_ZERO2 = np.zeros((2, 2))
TICK_EVERY = 256  # distinct element matrices computed between two calls of ``tick``


class _Triplets:
    """Element matrices gathered as (row, column, value) triplets of K, M and C; DOF -1 (a
    fixed end) drops its rows and columns."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.k: list[np.ndarray] = []
        self.m: list[np.ndarray] = []
        self.c: list[np.ndarray] = []

    def add(self, idx, Ke, Me, Ce) -> None:
        idx = np.asarray(idx)
        keep = idx >= 0
        ii, jj = np.meshgrid(idx, idx, indexing="ij")
        sel = keep[:, None] & keep[None, :]
        self.rows.append(ii[sel])
        self.cols.append(jj[sel])
        self.k.append(np.asarray(Ke)[sel])
        self.m.append(np.asarray(Me)[sel])
        self.c.append(np.asarray(Ce)[sel])

    def add_many(self, idx: np.ndarray, Ke: np.ndarray, Me: np.ndarray, Ce: np.ndarray) -> None:
        """``add`` for many elements at once: ``idx`` (elements, n), matrices (elements, n,
        n); the triplets come in the order one ``add`` per element would give."""
        n = idx.shape[1]
        rows = np.repeat(idx, n, axis=1).reshape(-1, n, n)
        cols = np.tile(idx, (1, n)).reshape(-1, n, n)
        sel = (rows >= 0) & (cols >= 0)
        self.add_flat(rows[sel], cols[sel], Ke[sel], Me[sel], Ce[sel])

    def add_flat(self, rows, cols, k, m, c) -> None:
        """Triplets given as flat arrays (no DOF -1 among them)."""
        self.rows.append(rows)
        self.cols.append(cols)
        self.k.append(k)
        self.m.append(m)
        self.c.append(c)

    def to_csr(self, n: int) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
        """(K, M, C) as n x n CSR matrices (duplicates summed)."""
        r, c = np.concatenate(self.rows), np.concatenate(self.cols)

        def csr(v):
            return sp.csr_matrix((np.concatenate(v), (r, c)), shape=(n, n))

        return csr(self.k), csr(self.m), csr(self.c)


@dataclass(frozen=True)
class SeatSupport:
    """Per sleeper: pad, ballast and subgrade stiffness (N/m) and damping (N s/m) as
    assembled (ballast and subgrade stiffness scaled by the stiffness factor), and the
    sleeper-ballast and subgrade areas, m^2."""

    pad_k: np.ndarray
    pad_c: np.ndarray
    ballast_k: np.ndarray
    ballast_c: np.ndarray
    subgrade_k: np.ndarray
    subgrade_c: np.ndarray
    bearing_area_m2: np.ndarray
    subgrade_area_m2: np.ndarray


@dataclass(frozen=True)
class AssembledTrack:
    """Global sparse matrices (free DOFs), self-weight forces (N) and per-element data."""

    mass: sp.csr_matrix
    damping: sp.csr_matrix
    stiffness: sp.csr_matrix
    gravity_N: np.ndarray
    element_phi: np.ndarray  # shear parameter per element (0: Euler-Bernoulli)
    support: SeatSupport


def seat_support(
    mesh: TrackMesh,
    stiffness_factor: np.ndarray | None = None,
    support_factors: dict[str, np.ndarray] | None = None,
) -> SeatSupport:
    """The seats' spring and damper values; ``stiffness_factor`` (per sleeper) scales the
    ballast and subgrade stiffness (soft spots and transitions); ``support_factors`` (per
    sleeper, by field name: ``pad_k``, ``ballast_k``, ``subgrade_k``) scale one spring each
    (a random support field)."""
    support = _seat_support(mesh, stiffness_factor)
    if not support_factors:
        return support
    return dataclasses.replace(
        support,
        **{
            name: getattr(support, name) * np.asarray(f, dtype=float)
            for name, f in support_factors.items()
        },
    )


def _per_region(props: tuple[TrackProperties, ...], region: np.ndarray, value) -> np.ndarray:
    """``value(p)`` at each entry of ``region`` (region indices), computed once per region."""
    return np.array([value(p) for p in props], dtype=float)[region]


def _seat_support(mesh: TrackMesh, stiffness_factor: np.ndarray | None) -> SeatSupport:
    n = mesh.sleeper_x_m.size
    factor = np.ones(n) if stiffness_factor is None else np.asarray(stiffness_factor)

    def per_seat(value):
        return _per_region(mesh.region_props, mesh.seat_region, value)

    return SeatSupport(
        pad_k=per_seat(lambda p: p.pad_stiffness_N_per_m),
        pad_c=per_seat(lambda p: p.pad_damping_Ns_per_m),
        ballast_k=per_seat(lambda p: p.ballast_stiffness_N_per_m) * factor,
        ballast_c=per_seat(lambda p: p.ballast_damping_Ns_per_m),
        subgrade_k=per_seat(lambda p: 0.0 if p.rigid_subgrade else p.subgrade_stiffness_N_per_m)
        * factor,
        subgrade_c=per_seat(lambda p: 0.0 if p.rigid_subgrade else p.subgrade_damping_Ns_per_m),
        bearing_area_m2=per_seat(lambda p: p.bearing_area_m2),
        subgrade_area_m2=per_seat(lambda p: p.subgrade_area_m2),
    )


def element_kinds(mesh: TrackMesh) -> tuple[np.ndarray, list[tuple[TrackProperties, float]]]:
    """The index of each rail element among the distinct (properties, length) pairs, and
    those pairs: elements of one region and one length have the same matrices, bit for bit."""
    L = mesh.element_length_m
    _, length = np.unique(L, return_inverse=True)
    code = mesh.element_region * (int(length.max(initial=0)) + 1) + length.ravel()
    _, first, inv = np.unique(code, return_index=True, return_inverse=True)
    pairs = [(mesh.region_props[mesh.element_region[e]], L[e]) for e in first]
    return inv.ravel(), pairs


def add_rail_elements(
    mesh: TrackMesh, out: _Triplets, tick: Callable[[], None] | None = None
) -> np.ndarray:
    """Rail beam elements (Euler-Bernoulli or Timoshenko, Rayleigh damping); returns each
    element's shear parameter. The element matrices are computed once per distinct
    (properties, length) (``element_kinds``) and gathered; ``tick()`` is called after them
    and every TICK_EVERY distinct elements."""
    w, t = mesh.rail_w_dof, mesh.rail_t_dof
    inv, pairs = element_kinds(mesh)
    n_kinds = len(pairs)
    Ke, Me, Ce = (np.empty((n_kinds, 4, 4)) for _ in range(3))
    phi_k = np.empty(n_kinds)
    for g, (p, L) in enumerate(pairs):
        if tick is not None and g % TICK_EVERY == TICK_EVERY - 1:
            tick()
        EI = p.E_Pa * p.I_m4
        kGA = p.shear_coefficient * p.shear_modulus_Pa * p.area_m2 if p.timoshenko else None
        phi = shear_parameter(EI, kGA, L)
        phi_k[g] = phi
        rot_inertia = p.mass_kg_per_m * p.I_m4 / p.area_m2 if p.timoshenko else 0.0
        Ke[g] = element_stiffness(EI, L, phi)
        Me[g] = element_mass(p.mass_kg_per_m, rot_inertia, L, phi)
        alpha, beta = rayleigh_coefficients(p.damping_ratio, *p.damping_frequencies_Hz)
        Ce[g] = alpha * Me[g] + beta * Ke[g]
    if tick is not None:
        tick()
    idx = np.stack([w[:-1], t[:-1], w[1:], t[1:]], axis=1)
    out.add_many(idx, Ke[inv], Me[inv], Ce[inv])
    return phi_k[inv]


def add_seats(
    mesh: TrackMesh,
    support: SeatSupport,
    voids: tuple[Void, ...],
    out: _Triplets,
    gravity_N: np.ndarray,
    g: float,
    tick: Callable[[], None] | None = None,
) -> None:
    """Pads, sleeper masses, ballast springs (left out under voided sleepers), ballast blocks
    on the subgrade and the shear coupling between neighbouring blocks; their self-weight
    (acceleration ``g``, m/s^2) is added to ``gravity_N``. Vectorised over the sleepers, in
    the order a loop over them would add them (so the sums are the same, bit for bit);
    ``tick()`` is called once."""
    if tick is not None:
        tick()
    n_sl = mesh.sleeper_x_m.size
    w = mesh.rail_w_dof[mesh.sleeper_node]
    s, b = mesh.sleeper_dof, mesh.ballast_dof

    def per_seat(value):
        return _per_region(mesh.region_props, mesh.seat_region, value)

    sleeper_m = per_seat(lambda p: p.sleeper_mass_kg)
    ballast_m = per_seat(lambda p: p.ballast_mass_kg)
    shear_k = per_seat(lambda p: p.ballast_shear_stiffness_N_per_m)
    shear_c = per_seat(lambda p: p.ballast_shear_damping_Ns_per_m)
    voided = np.zeros(n_sl, dtype=bool)
    voided[[v.sleeper for v in voids]] = True
    has_b = b >= 0
    b_next = np.append(b[1:], -1)
    pair = has_b & (b_next >= 0)
    ks = np.zeros(n_sl)
    cs = np.zeros(n_sl)
    ks[:-1] = 0.5 * (shear_k[:-1] + shear_k[1:])
    cs[:-1] = 0.5 * (shear_c[:-1] + shear_c[1:])
    zero, one = np.zeros(n_sl), np.ones(n_sl)
    two = _TWO.ravel()

    def spring(i, j, k, c, keep):
        """A two-node spring per sleeper (4 entries), kept where ``keep``; DOF -1 drops."""
        rows = np.stack([i, i, j, j], axis=1)
        cols = np.stack([i, j, i, j], axis=1)
        ok = keep[:, None] & (rows >= 0) & (cols >= 0)
        return rows, cols, k[:, None] * two, np.zeros((n_sl, 4)), c[:, None] * two, ok

    def single(i, k, m, c, keep):
        col = i[:, None]
        return col, col, k[:, None], m[:, None], c[:, None], keep[:, None] & (col >= 0)

    parts = (
        spring(w, s, support.pad_k, support.pad_c, one > 0),
        single(s, zero, sleeper_m, zero, one > 0),
        spring(s, b, support.ballast_k, support.ballast_c, ~voided),
        single(b, support.subgrade_k, ballast_m, support.subgrade_c, has_b),
        spring(b, b_next, ks, cs, pair),
    )
    rows, cols, k, m, c, keep = (np.concatenate([p[f] for p in parts], axis=1) for f in range(6))
    out.add_flat(rows[keep], cols[keep], k[keep], m[keep], c[keep])
    gravity_N[s] += sleeper_m * g
    gravity_N[b[has_b]] += ballast_m[has_b] * g


def add_rail_weight(mesh: TrackMesh, gravity_N: np.ndarray, g: float) -> None:
    """Rail self-weight as consistent nodal loads (seed eq. 13), N. Each rail node takes the
    load of the element before it, then of the one after it (the order of a loop over the
    elements, so the sums are the same bit for bit)."""
    w, t = mesh.rail_w_dof, mesh.rail_t_dof
    q = _per_region(mesh.region_props, mesh.element_region, lambda p: p.mass_kg_per_m) * g
    L = mesh.element_length_m
    for dof, first, second in (
        (w, q * (L / 2), q * (L / 2)),
        (t, q * (L * L / 12), q * (-L * L / 12)),
    ):
        node = np.zeros(dof.size)
        node[1:] += second  # as the element's second node
        node[:-1] += first  # as its first node
        gravity_N[dof] += node


def assemble(
    mesh: TrackMesh,
    voids: tuple[Void, ...] = (),
    gravity: bool = True,
    stiffness_factor: np.ndarray | None = None,
    tick: Callable[[], None] | None = None,
    support_factors: dict[str, np.ndarray] | None = None,
) -> AssembledTrack:
    """Global M, C, K and the self-weight vector (zeros when ``gravity`` is off).
    ``tick()``, if given, is called after the rail's element matrices and before the seats
    (where the caller may stop the run by raising)."""
    triplets = _Triplets()
    el_phi = add_rail_elements(mesh, triplets, tick)
    support = seat_support(mesh, stiffness_factor, support_factors)
    gravity_N = np.zeros(mesh.n_dofs)
    g = GRAVITY_M_PER_S2 if gravity else 0.0
    add_seats(mesh, support, voids, triplets, gravity_N, g, tick)
    add_rail_weight(mesh, gravity_N, g)
    K, M, C = triplets.to_csr(mesh.n_dofs)
    return AssembledTrack(M, C, K, gravity_N, el_phi, support)
