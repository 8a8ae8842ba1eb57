"""The compiled time-stepping loop: Newmark on the linear track and vehicle, Newton-Raphson
on the few nonlinear unknowns (wheel-rail Hertz contacts, voided-sleeper gaps).

Per step the linear parts are solved once with the contact forces left out; the nonlinear
unknowns are then found from compliances: the vehicle's (a constant dense inverse) and the
track's (entries of the inverse effective matrix, precomputed column by column over each
column's non-negligible window). The track is corrected by the contact forces times those
columns, so the effective matrix is factorised once for the whole run.

The inputs come grouped in named tuples (numba passes them as typed tuples of arrays);
``integration.py`` builds them.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np
from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic

from .skyline import band_solve_block

# The phases of a step that ``integrate_steps(..., timers=...)`` times (``timers[k]``: CPU
# cycles spent in phase k): the products of the Newmark right-hand side (by diagonals), the
# substitutions on the factor's band, the vehicle's dense products, the compliance columns
# (the contact matrix read from them and the track corrected by them), the contact Newton,
# and the rest (Newmark update, envelopes, outputs).
PHASES = ("products", "substitutions", "vehicle", "compliance columns", "contact Newton", "rest")


@intrinsic
def _cycles(typingctx):
    """The CPU's cycle counter (LLVM ``readcyclecounter``: the TSC on x86-64)."""

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(64), [])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.uint64(), codegen


@numba.njit(cache=True)
def read_cycles():
    """The cycle counter the timers count in (to convert them to seconds)."""
    return _cycles()


@numba.njit(cache=True)
def _add_column(u, d, scale, col_of_dof, col_first, col_ptr, col_val):
    c = col_of_dof[d]
    # unsigned indices: numba then drops the wrap-around of negative indices, and the loop
    # vectorises (4.8 against 1.2 us a step on the reference case)
    r0 = np.uint64(col_first[c])
    p0 = np.uint64(col_ptr[c])
    for k in range(np.uint64(col_ptr[c + 1] - col_ptr[c])):
        u[r0 + k] += scale * col_val[p0 + k]


@numba.njit(cache=True)
def _solve_small(J, x):
    """Solve J y = x in place (x becomes y; J is overwritten): Gaussian elimination with
    partial pivoting, for the few Newton unknowns (cheaper than a LAPACK call per step)."""
    n = x.size
    for k in range(n):
        p = k
        big = abs(J[k, k])
        for i in range(k + 1, n):
            if abs(J[i, k]) > big:
                big = abs(J[i, k])
                p = i
        if p != k:
            for j in range(n):
                J[k, j], J[p, j] = J[p, j], J[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = J[i, k] / J[k, k]
            for j in range(k + 1, n):
                J[i, j] -= f * J[k, j]
            x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= J[k, j] * x[j]
        x[k] = s / J[k, k]


class NewmarkConstants(NamedTuple):
    """Newmark integration constants for a time step ``dt``, s (``newmark_constants``)."""

    dt: float
    a0: float
    a1: float
    a2: float
    a3: float
    a4: float
    a5: float
    gamma: float


class NewtonSettings(NamedTuple):
    """Newton-Raphson tolerance on the compressions, m, and the iteration limit."""

    tol: float
    maxit: int


class TrackMatrices(NamedTuple):
    """The linear track: M and C by diagonals, the gravity force vector (N), the effective
    matrix's factor in band form (``SkylineFactor``'s ``lower``, ``diag_inv``), and the
    self-weight displacements ``u_ref`` (m) that the outputs are measured from.

    The diagonals (``integration.diagonals``): ``dia_offsets`` (ascending); a diagonal d with
    ``dia_dense[d] = s >= 0`` is stored whole, ``dia_mc[s, 0, i]`` and ``dia_mc[s, 1, i]`` being
    M and C at row i, column i + dia_offsets[d]; the others (``dia_dense[d] = -1``) by their
    entries: rows ``dia_rows[k]`` (ascending), M and C ``dia_vals[k, 0]``, ``dia_vals[k, 1]``,
    for k in ``dia_ptr[d]:dia_ptr[d + 1]``.

    The right-hand side of a step is M times the displacement predictor plus C times the
    velocity predictor. A whole diagonal is one plain loop over consecutive rows that the
    compiler vectorises; the row sums add the same terms in the same order as a row-by-row
    (CSR) product, diagonals (columns) ascending, so the result is the same bit for bit (a
    whole diagonal's zero where a row has no entry adds an exact zero, and a sparse
    diagonal's rows without an entry are the terms that would add one)."""

    dia_offsets: np.ndarray
    dia_dense: np.ndarray
    dia_mc: np.ndarray
    dia_ptr: np.ndarray
    dia_rows: np.ndarray
    dia_vals: np.ndarray
    force_T: np.ndarray
    band_lower: np.ndarray
    diag_inv: np.ndarray
    u_ref: np.ndarray


class Compliance(NamedTuple):
    """Windowed columns of the inverse effective track matrix (``compliance.inverse_columns``)."""

    col_of_dof: np.ndarray
    col_first: np.ndarray
    col_ptr: np.ndarray
    col_val: np.ndarray


class VehicleMatrices(NamedTuple):
    """The vehicle: mass, damping, inverse effective stiffness, constant forces (N), wheel DOFs
    (-1: prescribed load), Hertz constants (N/m^1.5) and prescribed loads (N) per wheel."""

    MV: np.ndarray
    CV: np.ndarray
    KVinv: np.ndarray
    FV: np.ndarray
    wheel_dof: np.ndarray
    hertz_C: np.ndarray
    prescribed_P: np.ndarray


class Contacts(NamedTuple):
    """Per step and wheel: the rail DOFs and shape-function values at the contact, the profile
    offset (m, down +), the section index (-1 outside every section) and the nearest sleeper
    (the bin of the wheel-rail force envelope)."""

    c_dofs: np.ndarray
    c_N: np.ndarray
    c_offset: np.ndarray
    c_section: np.ndarray
    c_sleeper: np.ndarray


class Voids(NamedTuple):
    """Voided sleepers: sleeper and ballast DOFs (-1: fixed), gap (m), ballast stiffness (N/m)
    and damping (N s/m)."""

    void_s: np.ndarray
    void_b: np.ndarray
    void_gap: np.ndarray
    void_k: np.ndarray
    void_c: np.ndarray


class SleeperSupport(NamedTuple):
    """Per sleeper: rail, sleeper and ballast DOFs, pad / ballast / subgrade stiffness (N/m) and
    damping (N s/m), and the void index (-1: not voided), for the envelopes."""

    sl_w: np.ndarray
    sl_s: np.ndarray
    sl_b: np.ndarray
    pad_k: np.ndarray
    pad_c: np.ndarray
    bal_k: np.ndarray
    bal_c: np.ndarray
    sub_k: np.ndarray
    sub_c: np.ndarray
    sl_void: np.ndarray


class ActiveRange(NamedTuple):
    """The stretch of track the steps integrate: DOFs ``dof_lo:dof_hi`` and sleepers
    ``sleeper_lo:sleeper_hi`` (``active.py``). Every other DOF holds its displacement with zero
    velocity and acceleration; its coupling to the active DOFs is in ``TrackMatrices.force_T``
    and the factor is that of the active block. The whole track: ``(0, n_dofs, 0, sleepers)``."""

    dof_lo: int
    dof_hi: int
    sleeper_lo: int
    sleeper_hi: int


class State(NamedTuple):
    """Displacements, velocities, accelerations and forces at one time (updated in place):
    track u, v, a; vehicle u, v, a; wheel-rail forces P (N); sleeper-ballast forces at voided
    sleepers (N); compressions of the nonlinear elements (Newton's unknowns, m)."""

    uT: np.ndarray
    vT: np.ndarray
    aT: np.ndarray
    uV: np.ndarray
    vV: np.ndarray
    aV: np.ndarray
    P: np.ndarray
    fvoid: np.ndarray
    delta: np.ndarray


class Outputs(NamedTuple):
    """Histories written every ``out_every`` steps: wheel forces, vehicle u/v/a, and the
    monitored points (rail DOFs and shape values, sleeper and ballast DOFs) with their u/v/a."""

    out_every: int
    out_P: np.ndarray
    out_V: np.ndarray
    mon_dofs: np.ndarray
    mon_N: np.ndarray
    mon_s: np.ndarray
    mon_b: np.ndarray
    out_mon: np.ndarray


class Envelopes(NamedTuple):
    """Running extremes: per-sleeper envelopes, per-section wheel force max/min, overall force
    extremes, and the true rail maxima (rail nodes by section slot, see ``integrate_steps``)."""

    env: np.ndarray
    sec_Pmax: np.ndarray
    sec_Pmin: np.ndarray
    extremes: np.ndarray
    rail_dofs: np.ndarray
    rail_ptr: np.ndarray
    rail_max: np.ndarray
    # (2, sleepers): max and min of any wheel's contact force binned by its nearest sleeper
    force_env: np.ndarray
    # (2, sections): where each section's max / min force happened, as step * wheels + wheel
    sec_P_at: np.ndarray


@numba.njit(cache=True, inline="always")
def _sleeper_envelopes(uT, vT, u_ref, fvoid, support, env, k_lo, k_hi):
    """Fold the state into the per-sleeper envelopes of sleepers k_lo:k_hi: 0 rail max,
    1 rail min, 2 sleeper, 3 ballast (displacements from self-weight, m), 4 pad force,
    5 sleeper-ballast force, 6 subgrade force (N)."""
    sl_w, sl_s, sl_b, pad_k, pad_c, bal_k, bal_c, sub_k, sub_c, sl_void = support
    for k in range(k_lo, k_hi):
        w_, s_, b_ = sl_w[k], sl_s[k], sl_b[k]
        uw = uT[w_] - u_ref[w_]
        us = uT[s_] - u_ref[s_]
        ub = uT[b_] - u_ref[b_] if b_ >= 0 else 0.0
        if uw > env[0, k]:
            env[0, k] = uw
        if uw < env[1, k]:
            env[1, k] = uw
        if us > env[2, k]:
            env[2, k] = us
        if ub > env[3, k]:
            env[3, k] = ub
        fp = pad_k[k] * (uT[w_] - uT[s_]) + pad_c[k] * (vT[w_] - vT[s_])
        if fp > env[4, k]:
            env[4, k] = fp
        bu = uT[b_] if b_ >= 0 else 0.0
        bv = vT[b_] if b_ >= 0 else 0.0
        if sl_void[k] >= 0:
            fb = fvoid[sl_void[k]]
        else:
            fb = bal_k[k] * (uT[s_] - bu) + bal_c[k] * (vT[s_] - bv)
        if fb > env[5, k]:
            env[5, k] = fb
        fs = sub_k[k] * bu + sub_c[k] * bv if b_ >= 0 else fb
        if fs > env[6, k]:
            env[6, k] = fs


@numba.njit(cache=True, inline="always")
def _rail_maxima(uT, u_ref, rail_dofs, rail_ptr, rail_max):
    """Fold the rail nodes ``rail_dofs`` (by section slot, ``rail_ptr``) into ``rail_max``."""
    for sec in range(rail_max.size):
        best = rail_max[sec]
        for i in range(rail_ptr[sec], rail_ptr[sec + 1]):
            d = rail_dofs[i]
            uw = uT[d] - u_ref[d]
            if uw > best:
                best = uw
        rail_max[sec] = best


@numba.njit(cache=True, inline="always")
def _diagonal_pass(rhs, mc, pu, pv, o, i0, i1):
    """``rhs[i] += M[i, i + o] pu[i + o] + C[i, i + o] pv[i + o]`` for rows i0:i1, from one
    whole diagonal (``mc``: its M and C). Unsigned indices, so the loop vectorises."""
    if i0 >= i1:
        return
    o_u = np.uint64(o)
    m_d = mc[0]
    c_d = mc[1]
    for i in range(np.uint64(i0), np.uint64(i1)):
        rhs[i] += m_d[i] * pu[i + o_u] + c_d[i] * pv[i + o_u]


@numba.njit(cache=True, inline="always")
def _diagonal_pair(rhs, mc1, mc2, pu, pv, o1, o2, i0, i1):
    """Two ``_diagonal_pass`` es in one, the first diagonal's term added first (the same sums)."""
    if i0 >= i1:
        return
    u1 = np.uint64(o1)
    u2 = np.uint64(o2)
    m1 = mc1[0]
    c1 = mc1[1]
    m2 = mc2[0]
    c2 = mc2[1]
    for i in range(np.uint64(i0), np.uint64(i1)):
        r = rhs[i] + (m1[i] * pu[i + u1] + c1[i] * pv[i + u1])
        rhs[i] = r + (m2[i] * pu[i + u2] + c2[i] * pv[i + u2])


def record_held(
    state: State,
    track: TrackMatrices,
    support: SleeperSupport,
    envelopes: Envelopes,
    sleeper_ranges: list[tuple[int, int]],
) -> None:
    """Fold the present state of the sleepers ``lo:hi`` of each range and of the rail nodes in
    ``envelopes.rail_dofs`` into the envelopes: for track the moving window held all along
    (never integrated, so never recorded by the steps)."""
    for lo, hi in sleeper_ranges:
        _sleeper_envelopes(
            state.uT, state.vT, track.u_ref, state.fvoid, tuple(support), envelopes.env, lo, hi
        )
    _rail_maxima(state.uT, track.u_ref, envelopes.rail_dofs, envelopes.rail_ptr, envelopes.rail_max)


def integrate_steps(
    step_begin: int,
    step_end: int,
    nm: NewmarkConstants,
    newton: NewtonSettings,
    track: TrackMatrices,
    comp: Compliance,
    veh: VehicleMatrices,
    contacts: Contacts,
    voids: Voids,
    support: SleeperSupport,
    state: State,
    outputs: Outputs,
    envelopes: Envelopes,
    active: ActiveRange,
    timers: np.ndarray | None = None,
) -> tuple[int, int, int]:
    """Advance ``state`` from step_begin to step_end (see ``_integrate_steps``).

    The groups go to the compiled loop as plain tuples: numba's dispatcher types a plain
    tuple of arrays in C, a named tuple in Python (about 10 against 50 us a call).

    ``timers`` (profiling only: a uint64 array of ``len(PHASES)``) accumulates the cycles of
    each phase of a step; without it (None) numba compiles the loop with the counters pruned,
    so the normal path carries none of them."""
    return _integrate_steps(
        step_begin,
        step_end,
        tuple(nm),
        tuple(newton),
        tuple(track),
        tuple(comp),
        tuple(veh),
        tuple(contacts),
        tuple(voids),
        tuple(support),
        tuple(state),
        tuple(outputs),
        tuple(envelopes),
        tuple(active),
        timers,
    )


@numba.njit(cache=True)
def _integrate_steps(
    step_begin,
    step_end,
    nm,
    newton,
    track,
    comp,
    veh,
    contacts,
    voids,
    support,
    state,
    outputs,
    envelopes,
    active,
    timers,
):
    """Advance the state from step_begin to step_end; the groups are the fields of the named
    tuples above, in their order (arrays updated in place: state, outputs, envelopes).

    Returns (status, most Newton iterations in a step, total Newton iterations).

    ``rail_max[i]`` accumulates the peak rail deflection of section i (the last entry: outside
    every section) at the rail nodes ``rail_dofs[rail_ptr[i]:rail_ptr[i + 1]]`` (the nodes
    above the sleepers are in ``env[0]`` already) and at every wheel's contact point (the beam
    shape functions ``c_N`` used for the contact).

    Only the active range (``ActiveRange``) is integrated: the linear solve, the Newmark update
    and the per-sleeper envelopes run over it; the inactive DOFs enter as zero predictors.

    status is -1 on success, else the index of the step whose Newton iteration failed.

    ``timers``: None, or the cycles per phase (``PHASES``); the ``timers is not None`` branches
    are pruned at compile time for None.
    """
    dt, a0, a1, a2, a3, a4, a5, gamma = nm
    tol, maxit = newton
    dia_offsets, dia_dense, dia_mc, dia_ptr, dia_rows, dia_vals = track[:6]
    force_T, band_lower, diag_inv, u_ref = track[6:]
    col_of_dof, col_first, col_ptr, col_val = comp
    MV, CV, KVinv, FV, wheel_dof, hertz_C, prescribed_P = veh
    c_dofs, c_N, c_offset, c_section, c_sleeper = contacts
    void_s, void_b, void_gap, void_k, void_c = voids
    uT, vT, aT, uV, vV, aV, P, fvoid, delta = state
    out_every, out_P, out_V, mon_dofs, mon_N, mon_s, mon_b, out_mon = outputs
    env, sec_Pmax, sec_Pmin, extremes, rail_dofs, rail_ptr, rail_max, force_env, sec_P_at = (
        envelopes
    )
    # unsigned bounds: numba then knows the loop indices are not negative and drops the
    # wrap-around of negative indices from the loops (12 % of a step on the reference case)
    act_lo, act_hi = active[0], active[1]
    lo, hi = np.uint64(act_lo), np.uint64(act_hi)
    k_lo, k_hi = np.uint64(active[2]), np.uint64(active[3])

    nT = uT.size
    nV = uV.size
    nW = P.size
    nVoid = fvoid.size
    hw = np.flatnonzero(wheel_dof >= 0)
    nH = hw.size
    nl = nH + nVoid
    # displacement and velocity predictors: zero outside the active range (see ActiveRange)
    pu_T = np.zeros(nT)
    pv_T = np.zeros(nT)
    rhs = np.empty(nT)
    uV0 = np.empty(nV)
    rhsV = np.empty(nV)
    pu = np.empty(nV)
    pv = np.empty(nV)
    bd = np.full((nl, 4), -1, dtype=np.int64)
    bc = np.zeros((nl, 4))
    cc = np.zeros((nl, 4, 3), dtype=np.int64)
    d0 = np.empty(nl)
    A = np.empty((nl, nl))
    J = np.empty((nl, nl))
    g = np.empty(nl)
    step = np.empty(nl)
    phi = np.empty(nl)
    dphi = np.empty(nl)
    dprev = np.empty(nVoid)
    older = delta.copy()  # converged compressions one step further back
    vprev = np.empty(nVoid)
    aprev = np.empty(nVoid)
    # each diagonal stored by its entries: those whose row and column are both active
    sparse_lo = np.zeros(dia_offsets.size, dtype=np.int64)
    sparse_hi = np.zeros(dia_offsets.size, dtype=np.int64)
    for d in range(dia_offsets.size):
        o = dia_offsets[d]
        rows_d = dia_rows[dia_ptr[d] : dia_ptr[d + 1]]
        sparse_lo[d] = dia_ptr[d] + np.searchsorted(rows_d, max(act_lo, act_lo - o))
        sparse_hi[d] = dia_ptr[d] + np.searchsorted(rows_d, min(act_hi, act_hi - o))
    it_max = 0
    it_total = 0

    for n in range(step_begin, step_end):
        m = n + 1  # index of the new time level
        if timers is not None:
            c0 = _cycles()
        # ---- linear track with contact forces left out
        for i in range(lo, hi):
            pu_T[i] = a0 * uT[i] + a2 * vT[i] + a3 * aT[i]
            pv_T[i] = a1 * uT[i] + a4 * vT[i] + a5 * aT[i]
        for i in range(lo, hi):
            rhs[i] = force_T[i]
        d = 0
        while d < dia_offsets.size:
            # the rows i of the active range whose column i + o is in it too (the predictors
            # are zero outside it); unsigned indices, as above, so the loop vectorises (a
            # negative offset wraps around modulo 2^64 and the sum lands on the column)
            o = dia_offsets[d]
            s_ = dia_dense[d]
            if s_ < 0:
                o_u = np.uint64(o)
                for k in range(sparse_lo[d], sparse_hi[d]):
                    i = np.uint64(dia_rows[k])
                    rhs[i] += dia_vals[k, 0] * pu_T[i + o_u] + dia_vals[k, 1] * pv_T[i + o_u]
                d += 1
                continue
            i0 = max(act_lo, act_lo - o)
            i1 = min(act_hi, act_hi - o)
            if d + 1 < dia_offsets.size and dia_dense[d + 1] >= 0:
                # two whole diagonals in one pass (rhs read and written once): the rows both
                # reach add the first's term, then the second's, as two passes would
                o2 = dia_offsets[d + 1]
                j0 = max(act_lo, act_lo - o2)  # j0 <= i0 and j1 <= i1: o2 > o
                j1 = min(act_hi, act_hi - o2)
                _diagonal_pass(rhs, dia_mc[dia_dense[d + 1]], pu_T, pv_T, o2, j0, min(i0, j1))
                _diagonal_pair(rhs, dia_mc[s_], dia_mc[dia_dense[d + 1]], pu_T, pv_T, o, o2, i0, j1)
                _diagonal_pass(rhs, dia_mc[s_], pu_T, pv_T, o, max(i0, j1), i1)
                d += 2
                continue
            _diagonal_pass(rhs, dia_mc[s_], pu_T, pv_T, o, i0, i1)
            d += 1
        for w in range(nW):
            if wheel_dof[w] < 0:
                for q in range(4):
                    rhs[c_dofs[m, w, q]] += c_N[m, w, q] * prescribed_P[w]
        if timers is not None:
            c1 = _cycles()
            timers[0] += c1 - c0
        band_solve_block(band_lower, diag_inv, rhs, lo)
        if timers is not None:
            c2 = _cycles()
            timers[1] += c2 - c1
        # ---- vehicle with contact forces left out
        for j in range(nV):  # predictors once per step, not once per row
            pu[j] = a0 * uV[j] + a2 * vV[j] + a3 * aV[j]
            pv[j] = a1 * uV[j] + a4 * vV[j] + a5 * aV[j]
        for i in range(nV):
            s = FV[i]
            for j in range(nV):
                s += MV[i, j] * pu[j]
                s += CV[i, j] * pv[j]
            rhsV[i] = s
        for i in range(nV):
            s = 0.0
            for j in range(nV):
                s += KVinv[i, j] * rhsV[j]
            uV0[i] = s
        if timers is not None:
            c3 = _cycles()
            timers[2] += c3 - c2
        # ---- nonlinear unknowns: compressions of wheel contacts and void gaps
        for jj in range(nH):
            w = hw[jj]
            s = uV0[wheel_dof[w]] - c_offset[m, w]
            for q in range(4):
                bd[jj, q] = c_dofs[m, w, q]
                bc[jj, q] = c_N[m, w, q]
                s -= c_N[m, w, q] * rhs[c_dofs[m, w, q]]
            d0[jj] = s
        for v in range(nVoid):
            jj = nH + v
            sd, bdof = void_s[v], void_b[v]
            bd[jj, 0] = sd
            bc[jj, 0] = -1.0
            bd[jj, 1] = bdof
            bc[jj, 1] = 1.0 if bdof >= 0 else 0.0
            ub = rhs[bdof] if bdof >= 0 else 0.0
            d0[jj] = rhs[sd] - ub - void_gap[v]
            dprev[v] = uT[sd] - (uT[bdof] if bdof >= 0 else 0.0)
            vprev[v] = vT[sd] - (vT[bdof] if bdof >= 0 else 0.0)
            aprev[v] = aT[sd] - (aT[bdof] if bdof >= 0 else 0.0)
        # each unknown's compliance columns, looked up once a step: where each starts in the
        # values, its first row and its length (0: no column, or a zero shape value)
        for ii in range(nl):
            for r in range(4):
                q_ = bd[ii, r]
                c = col_of_dof[q_] if q_ >= 0 and bc[ii, r] != 0.0 else -1
                if c < 0:
                    cc[ii, r, 2] = 0
                else:
                    cc[ii, r, 0] = col_ptr[c]
                    cc[ii, r, 1] = col_first[c]
                    cc[ii, r, 2] = col_ptr[c + 1] - col_ptr[c]
        for jj in range(nl):
            for ii in range(nl):
                s = 0.0
                for q in range(4):
                    p_ = bd[jj, q]
                    if p_ < 0 or bc[jj, q] == 0.0:
                        continue
                    for r in range(4):
                        # inv(Keff)[p_, bd[ii, r]]: zero outside the column's window
                        off = p_ - cc[ii, r, 1]
                        if off >= 0 and off < cc[ii, r, 2]:
                            s += bc[jj, q] * bc[ii, r] * col_val[cc[ii, r, 0] + off]
                if jj < nH and ii < nH:
                    s += KVinv[wheel_dof[hw[jj]], wheel_dof[hw[ii]]]
                A[jj, ii] = s
        if timers is not None:
            c4 = _cycles()
            timers[3] += c4 - c3
        # Newton-Raphson on g(d) = d - d0 + A phi(d) = 0, starting from the compressions
        # extrapolated linearly from the last two steps (while in contact)
        for jj in range(nl):
            guess = delta[jj]
            if delta[jj] > 0.0 and older[jj] > 0.0:
                guess = 2.0 * delta[jj] - older[jj]
            older[jj] = delta[jj]
            delta[jj] = guess
        converged = nl == 0
        it = 0
        while not converged:
            for jj in range(nl):
                dj = delta[jj]
                if jj < nH:
                    if dj > 0.0:
                        sq = np.sqrt(dj)
                        phi[jj] = hertz_C[hw[jj]] * dj * sq
                        dphi[jj] = 1.5 * hertz_C[hw[jj]] * sq
                    else:
                        phi[jj] = 0.0
                        dphi[jj] = 0.0
                else:
                    v = jj - nH
                    f = 0.0
                    if dj > 0.0:
                        rel = dj + void_gap[v]
                        vel = a1 * (rel - dprev[v]) - a4 * vprev[v] - a5 * aprev[v]
                        f = void_k[v] * dj + void_c[v] * vel
                    if f > 0.0:
                        phi[jj] = f
                        dphi[jj] = void_k[v] + void_c[v] * a1
                    else:
                        phi[jj] = 0.0
                        dphi[jj] = 0.0
            gnorm = 0.0
            for jj in range(nl):
                s = delta[jj] - d0[jj]
                for ii in range(nl):
                    s += A[jj, ii] * phi[ii]
                g[jj] = s
                a = abs(s)
                if a > gnorm or a != a:  # a NaN residual sticks: it must never pass as converged
                    gnorm = a
            if gnorm < tol:
                converged = True
                break
            if it >= maxit or gnorm != gnorm:
                break
            for jj in range(nl):
                for ii in range(nl):
                    J[jj, ii] = A[jj, ii] * dphi[ii]
                J[jj, jj] += 1.0
            for jj in range(nl):
                step[jj] = -g[jj]
            _solve_small(J, step)
            for jj in range(nl):
                delta[jj] += step[jj]
            it += 1
        if not converged:
            return m, it, it_total
        it_total += it
        if it > it_max:
            it_max = it
        if timers is not None:
            c5 = _cycles()
            timers[4] += c5 - c4
        # ---- contact and void forces; correct track and vehicle
        for w in range(nW):
            if wheel_dof[w] < 0:
                P[w] = prescribed_P[w]
        for jj in range(nH):
            P[hw[jj]] = phi[jj]
        for v in range(nVoid):
            fvoid[v] = phi[nH + v]
        for jj in range(nl):
            f = phi[jj]
            if f == 0.0:
                continue
            for q in range(4):
                if bd[jj, q] >= 0 and bc[jj, q] != 0.0:
                    _add_column(
                        rhs, bd[jj, q], f * bc[jj, q], col_of_dof, col_first, col_ptr, col_val
                    )
        for jj in range(nH):
            f = phi[jj]
            wd = wheel_dof[hw[jj]]
            for i in range(nV):
                uV0[i] -= f * KVinv[i, wd]
        if timers is not None:
            c6 = _cycles()
            timers[3] += c6 - c5
        # ---- Newmark update (rhs now holds the new track displacements)
        for i in range(lo, hi):
            a_new = a0 * (rhs[i] - uT[i]) - a2 * vT[i] - a3 * aT[i]
            vT[i] = vT[i] + dt * ((1.0 - gamma) * aT[i] + gamma * a_new)
            aT[i] = a_new
            uT[i] = rhs[i]
        for i in range(nV):
            a_new = a0 * (uV0[i] - uV[i]) - a2 * vV[i] - a3 * aV[i]
            vV[i] = vV[i] + dt * ((1.0 - gamma) * aV[i] + gamma * a_new)
            aV[i] = a_new
            uV[i] = uV0[i]
        _sleeper_envelopes(uT, vT, u_ref, fvoid, support, env, k_lo, k_hi)
        # true peak rail deflection: rail nodes between sleepers and every contact point
        _rail_maxima(uT, u_ref, rail_dofs, rail_ptr, rail_max)
        for w in range(nW):
            uw = 0.0
            for q in range(4):
                d = c_dofs[m, w, q]
                uw += c_N[m, w, q] * (uT[d] - u_ref[d])
            sec = c_section[m, w]
            if sec < 0:
                sec = rail_max.size - 1
            if uw > rail_max[sec]:
                rail_max[sec] = uw
        for w in range(nW):
            f = P[w]
            if f > extremes[0]:
                extremes[0] = f
            if f < extremes[1]:
                extremes[1] = f
            sec = c_section[m, w]
            if sec >= 0:
                if f > sec_Pmax[sec]:
                    sec_Pmax[sec] = f
                    sec_P_at[0, sec] = m * nW + w
                if f < sec_Pmin[sec]:
                    sec_Pmin[sec] = f
                    sec_P_at[1, sec] = m * nW + w
            k = c_sleeper[m, w]
            if k >= 0:
                if f > force_env[0, k]:
                    force_env[0, k] = f
                if f < force_env[1, k]:
                    force_env[1, k] = f
        # ---- outputs
        if m % out_every == 0:
            o = m // out_every
            for w in range(nW):
                out_P[o, w] = P[w]
            for i in range(nV):
                out_V[o, 0, i] = uV[i]
                out_V[o, 1, i] = vV[i]
                out_V[o, 2, i] = aV[i]
            for p_ in range(mon_s.size):
                sw = 0.0
                sv = 0.0
                sa = 0.0
                for q in range(4):
                    d = mon_dofs[p_, q]
                    sw += mon_N[p_, q] * (uT[d] - u_ref[d])
                    sv += mon_N[p_, q] * vT[d]
                    sa += mon_N[p_, q] * aT[d]
                out_mon[o, p_, 0] = sw
                out_mon[o, p_, 1] = sv
                out_mon[o, p_, 2] = sa
                d = mon_s[p_]
                out_mon[o, p_, 3] = uT[d] - u_ref[d]
                out_mon[o, p_, 4] = vT[d]
                out_mon[o, p_, 5] = aT[d]
                d = mon_b[p_]
                if d >= 0:
                    out_mon[o, p_, 6] = uT[d] - u_ref[d]
                    out_mon[o, p_, 7] = vT[d]
                    out_mon[o, p_, 8] = aT[d]
        if timers is not None:
            timers[5] += _cycles() - c6
    return -1, it_max, it_total
