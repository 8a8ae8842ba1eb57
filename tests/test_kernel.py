"""The compiled kernel on tiny hand-built systems, against a Newmark step written out here
with dense numpy: a linear track under a prescribed moving load, and a Hertz wheel on it."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from trackvib.solver.integration import diagonals
from trackvib.solver.kernel import (
    ActiveRange,
    Compliance,
    Contacts,
    Envelopes,
    NewmarkConstants,
    NewtonSettings,
    Outputs,
    SleeperSupport,
    State,
    TrackMatrices,
    VehicleMatrices,
    Voids,
    integrate_steps,
)
from trackvib.solver.skyline import factorize

DT = 1e-4  # s
GAMMA, BETA = 0.5, 0.25  # average acceleration
N_T = 8  # track DOFs
STEPS = 4


def newmark(dt: float) -> NewmarkConstants:
    g, b = GAMMA, BETA
    return NewmarkConstants(
        dt,
        1 / (b * dt * dt),
        g / (b * dt),
        1 / (b * dt),
        1 / (2 * b) - 1,
        g / b - 1,
        dt * (g / (2 * b) - 1),
        g,
    )


def tiny_track(rng, damped: bool):
    """A random chain-like SPD stiffness (N/m), a positive mass (kg) and damping (N s/m)."""
    K = np.zeros((N_T, N_T))
    for i in range(N_T - 1):  # springs between neighbours and to ground
        k = rng.uniform(1e6, 5e6)
        K[np.ix_([i, i + 1], [i, i + 1])] += k * np.array([[1, -1], [-1, 1]])
    K[np.diag_indices(N_T)] += rng.uniform(1e5, 1e6, N_T)
    M = np.diag(rng.uniform(10.0, 50.0, N_T))
    M[0, 1] = M[1, 0] = 2.0  # a consistent-mass-like coupling
    M[2, 5] = M[5, 2] = 1.5  # a coupling alone on its diagonal (stored by its entries)
    i = np.arange(N_T - 2)
    M[i, i + 2] = M[i + 2, i] = 0.5  # five whole diagonals: the kernel takes them in pairs
    C = 1e-4 * K + 0.5 * M if damped else np.zeros((N_T, N_T))
    return K, M, C


def kernel_track(K, M, C, nm, force):
    factor = factorize(sp.csr_matrix(K + nm.a0 * M + nm.a1 * C))
    tm = TrackMatrices(
        *diagonals(sp.csr_matrix(M), sp.csr_matrix(C)),
        force.copy(),
        factor.lower,
        factor.diag_inv,
        np.zeros(N_T),
    )
    return tm


def full_compliance(Keff, dofs):
    """Every column of inv(Keff) for the given DOFs, unwindowed."""
    inv = np.linalg.inv(Keff)
    col_of_dof = -np.ones(N_T, dtype=np.int64)
    col_of_dof[dofs] = np.arange(len(dofs))
    first = np.zeros(len(dofs), dtype=np.int64)
    ptr = (np.arange(len(dofs) + 1) * N_T).astype(np.int64)
    values = np.concatenate([inv[:, d] for d in dofs])
    return Compliance(col_of_dof, first, ptr, values)


def contact_path(n_wheels: int):
    """Each wheel acts on DOFs 2..5 with fixed shape values (the kernel only reads them)."""
    dofs = np.tile(np.array([2, 3, 4, 5], dtype=np.int64), (STEPS + 1, n_wheels, 1))
    shape = np.tile(np.array([0.6, 0.05, 0.4, -0.03]), (STEPS + 1, n_wheels, 1))
    return dofs, shape


def common(n_wheels: int, nV: int):
    support = SleeperSupport(
        np.array([2], dtype=np.int64),
        np.array([6], dtype=np.int64),
        np.array([7], dtype=np.int64),
        *(np.zeros(1) for _ in range(6)),
        -np.ones(1, dtype=np.int64),
    )
    voids = Voids(
        np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), *(np.zeros(0) for _ in range(3))
    )
    outputs = Outputs(
        1,
        np.zeros((STEPS + 1, n_wheels)),
        np.zeros((STEPS + 1, 3, nV)),
        np.array([[0, 1, 2, 3]], dtype=np.int64),
        np.array([[0.5, 0.0, 0.5, 0.0]]),
        np.array([6], dtype=np.int64),
        np.array([7], dtype=np.int64),
        np.zeros((STEPS + 1, 1, 9)),
    )
    env = np.full((7, 1), -np.inf)
    env[1] = np.inf
    envelopes = Envelopes(
        env,
        np.zeros(0),
        np.zeros(0),
        np.array([-np.inf, np.inf]),
        np.arange(0, N_T, 2, dtype=np.int64),
        np.array([0, N_T // 2], dtype=np.int64),
        np.full(1, -np.inf),
        np.array([[-np.inf], [np.inf]]),  # wheel-rail force envelope, one sleeper
        np.full((2, 0), -1, dtype=np.int64),  # no section
    )
    return support, voids, outputs, envelopes


def dense_newmark_step(K, M, C, F, u, v, a, nm):
    """u, v, a at the next time level from K u + C v + M a = F there (dense)."""
    Keff = K + nm.a0 * M + nm.a1 * C
    rhs = F + M @ (nm.a0 * u + nm.a2 * v + nm.a3 * a) + C @ (nm.a1 * u + nm.a4 * v + nm.a5 * a)
    u1 = np.linalg.solve(Keff, rhs)
    a1 = nm.a0 * (u1 - u) - nm.a2 * v - nm.a3 * a
    v1 = v + nm.dt * ((1 - GAMMA) * a + GAMMA * a1)
    return u1, v1, a1


def test_linear_steps_under_a_prescribed_load_match_dense_newmark():
    rng = np.random.default_rng(11)
    for damped in (False, True):
        K, M, C = tiny_track(rng, damped)
        nm = newmark(DT)
        gravity = rng.uniform(0.0, 100.0, N_T)
        P = 5e4  # N, prescribed (no Hertz contact: wheel_dof -1)
        c_dofs, c_N = contact_path(1)
        veh = VehicleMatrices(
            np.zeros((0, 0)),
            np.zeros((0, 0)),
            np.zeros((0, 0)),
            np.zeros(0),
            np.array([-1], dtype=np.int64),
            np.zeros(1),
            np.array([P]),
        )
        contacts = Contacts(
            c_dofs,
            c_N,
            np.zeros((STEPS + 1, 1)),
            -np.ones((STEPS + 1, 1), np.int64),
            np.zeros((STEPS + 1, 1), np.int64),
        )
        comp = Compliance(  # no Hertz contact, no void: no compliance columns
            -np.ones(N_T, dtype=np.int64),
            np.zeros(0, dtype=np.int64),
            np.zeros(1, dtype=np.int64),
            np.zeros(0),
        )
        u0, v0 = rng.normal(0, 1e-4, N_T), rng.normal(0, 1e-3, N_T)
        F = gravity.copy()
        F[c_dofs[0, 0]] += c_N[0, 0] * P
        a0 = np.linalg.solve(M, F - K @ u0 - C @ v0)  # consistent start
        state = State(
            u0.copy(),
            v0.copy(),
            a0.copy(),
            *(np.zeros(0) for _ in range(3)),
            np.zeros(1),
            np.zeros(0),
            np.zeros(0),
        )
        support, voids, outputs, envelopes = common(1, 0)
        status, it_max, it_total = integrate_steps(
            0,
            STEPS,
            nm,
            NewtonSettings(1e-12, 10),
            kernel_track(K, M, C, nm, gravity),
            comp,
            veh,
            contacts,
            voids,
            support,
            state,
            outputs,
            envelopes,
            ActiveRange(0, N_T, 0, support.sl_w.size),
        )
        assert status == -1 and it_max == 0 and it_total == 0
        u, v, a = u0, v0, a0
        peak = -np.inf
        for _ in range(STEPS):
            u, v, a = dense_newmark_step(K, M, C, F, u, v, a, nm)
            peak = max(peak, u[2])
        scale = np.abs(u).max()
        assert np.allclose(state.uT, u, rtol=1e-10, atol=1e-12 * scale)
        assert np.allclose(state.vT, v, rtol=1e-9, atol=1e-9 * np.abs(v).max())
        assert np.allclose(state.aT, a, rtol=1e-8, atol=1e-8 * np.abs(a).max())
        assert state.P[0] == P
        # outputs and envelopes: the monitored point halfway between DOFs 0 and 2
        assert np.isclose(outputs.out_mon[STEPS, 0, 0], 0.5 * (u[0] + u[2]), rtol=1e-10)
        assert np.isclose(outputs.out_mon[STEPS, 0, 3], u[6], rtol=1e-10)
        assert np.isclose(envelopes.env[0, 0], peak, rtol=1e-10)
        assert np.all(outputs.out_P[1:, 0] == P)


def test_hertz_wheel_step_satisfies_hertz_law_and_the_coupled_newmark_equations():
    rng = np.random.default_rng(12)
    K, M, C = tiny_track(rng, damped=True)
    nm = newmark(DT)
    gravity = np.zeros(N_T)
    m_w, C_H, g = 600.0, 1e11, 9.81  # wheel mass kg, Hertz constant N/m^1.5
    c_dofs, c_N = contact_path(1)
    MV, CV, KV = np.array([[m_w]]), np.zeros((1, 1)), np.zeros((1, 1))
    FV = np.array([m_w * g])
    KVeff = KV + nm.a0 * MV + nm.a1 * CV
    veh = VehicleMatrices(
        MV,
        CV,
        np.linalg.inv(KVeff),
        FV,
        np.array([0], dtype=np.int64),
        np.array([C_H]),
        np.zeros(1),
    )
    offset = np.full((STEPS + 1, 1), 1e-6)  # m, down +
    contacts = Contacts(
        c_dofs, c_N, offset, -np.ones((STEPS + 1, 1), np.int64), np.zeros((STEPS + 1, 1), np.int64)
    )
    Keff = K + nm.a0 * M + nm.a1 * C
    comp = full_compliance(Keff, np.unique(c_dofs[0, 0]))
    # start: wheel pressed 50 um into the rail, moving down at 0.01 m/s
    uV0, vV0 = np.array([5e-5]), np.array([0.01])
    state = State(
        np.zeros(N_T),
        np.zeros(N_T),
        np.zeros(N_T),
        uV0.copy(),
        vV0.copy(),
        np.array([g]),
        np.zeros(1),
        np.zeros(0),
        np.array([5e-5]),
    )
    support, voids, outputs, envelopes = common(1, 1)
    tol = 1e-13
    status, it_max, _ = integrate_steps(
        0,
        1,
        nm,
        NewtonSettings(tol, 30),
        kernel_track(K, M, C, nm, gravity),
        comp,
        veh,
        contacts,
        voids,
        support,
        state,
        outputs,
        envelopes,
        ActiveRange(0, N_T, 0, support.sl_w.size),
    )
    assert status == -1 and it_max >= 1
    P = state.P[0]
    dofs, N = c_dofs[1, 0], c_N[1, 0]
    delta = state.uV[0] - N @ state.uT[dofs] - offset[1, 0]
    assert delta > 0
    assert np.isclose(P, C_H * delta**1.5, rtol=1e-6)  # Hertz: P = C_H delta^1.5
    # the track and the wheel each made a Newmark step under +P and -P
    F = gravity.copy()
    F[dofs] += N * P
    u, v, a = dense_newmark_step(K, M, C, F, np.zeros(N_T), np.zeros(N_T), np.zeros(N_T), nm)
    assert np.allclose(state.uT, u, rtol=1e-9, atol=1e-12 * np.abs(u).max())
    assert np.allclose(state.vT, v, rtol=1e-7, atol=1e-9 * np.abs(v).max())
    assert np.allclose(state.aT, a, rtol=1e-6, atol=1e-8 * np.abs(a).max())
    uw, vw, aw = dense_newmark_step(KV, MV, CV, FV - P, uV0, vV0, np.array([g]), nm)
    assert np.allclose(state.uV, uw, rtol=1e-10)
    assert np.allclose(state.vV, vw, rtol=1e-8)
    assert np.allclose(state.aV, aw, rtol=1e-7)
    assert outputs.out_P[1, 0] == P
    assert envelopes.extremes[0] == P


@pytest.mark.slow  # compiles the kernel a second time (the timers' signature): seconds of CPU
def test_profiling_timers_count_every_phase_and_change_no_result():
    """``integrate_steps(..., timers)`` (the ``--profile`` of bench/solver_bench.py) gives the
    same state as the normal loop, bit for bit, and counts cycles in each phase."""
    from trackvib.solver.kernel import PHASES

    rng = np.random.default_rng(5)
    K, M, C = tiny_track(rng, damped=True)
    nm = newmark(DT)
    c_dofs, c_N = contact_path(1)
    m_w, C_H = 600.0, 1e11
    MV, CV = np.array([[m_w]]), np.zeros((1, 1))
    veh = VehicleMatrices(
        MV, CV, np.linalg.inv(nm.a0 * MV), np.array([m_w * 9.81]),
        np.array([0], dtype=np.int64), np.array([C_H]), np.zeros(1),
    )  # fmt: skip
    contacts = Contacts(
        c_dofs,
        c_N,
        np.full((STEPS + 1, 1), 1e-6),
        -np.ones((STEPS + 1, 1), np.int64),
        np.zeros((STEPS + 1, 1), np.int64),
    )
    comp = full_compliance(K + nm.a0 * M + nm.a1 * C, np.unique(c_dofs[0, 0]))
    runs = []
    for timers in (None, np.zeros(len(PHASES), dtype=np.uint64)):
        state = State(
            np.zeros(N_T), np.zeros(N_T), np.zeros(N_T), np.array([5e-5]), np.array([0.01]),
            np.array([9.81]), np.zeros(1), np.zeros(0), np.array([5e-5]),
        )  # fmt: skip
        support, voids, outputs, envelopes = common(1, 1)
        status, it_max, _ = integrate_steps(
            0, STEPS, nm, NewtonSettings(1e-13, 30), kernel_track(K, M, C, nm, np.zeros(N_T)),
            comp, veh, contacts, voids, support, state, outputs, envelopes,
            ActiveRange(0, N_T, 0, support.sl_w.size), timers,
        )  # fmt: skip
        assert status == -1 and it_max >= 1
        runs.append((state, outputs, timers))
    (plain, out_plain, _), (timed, out_timed, timers) = runs
    for a, b in zip(plain, timed, strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(out_plain.out_P, out_timed.out_P)
    assert np.all(timers > 0), dict(zip(PHASES, timers, strict=True))


def test_diagonals_hold_every_entry_of_m_and_c_once():
    """M and C by diagonals (the kernel's right-hand side) rebuild both matrices exactly,
    duplicates summed as a CSR matrix sums them, and have a diagonal for every offset that
    either uses: the well-filled diagonals stored whole, the sparse ones by their entries."""
    rng = np.random.default_rng(5)
    n = 12
    rows = rng.integers(0, n, 60)
    cols = np.clip(rows + rng.integers(-3, 4, 60), 0, n - 1)
    rows = np.concatenate([rows, [1]])  # one entry alone on its diagonal: stored by entries
    cols = np.concatenate([cols, [1 + 8]])
    M = sp.coo_matrix((rng.normal(size=61), (rows, cols)), shape=(n, n))  # with duplicates
    C = sp.coo_matrix((rng.normal(size=5), (rows[:5], rows[:5])), shape=(n, n))
    offsets, dense, whole, ptr, entry_rows, entry_vals = diagonals(M, C)
    assert set(offsets) == set((cols - rows).tolist()) | {0}
    assert np.all(np.diff(offsets) > 0)
    assert dense[offsets == 0] >= 0 and dense[offsets == 8] == -1
    for k, A in enumerate((M, C)):
        rebuilt = np.zeros((n, n))
        for d, o in enumerate(offsets):
            if dense[d] >= 0:
                assert ptr[d] == ptr[d + 1]
                i = np.arange(max(0, -o), min(n, n - o))
                rebuilt[i, i + o] = whole[dense[d], k, i]
            else:
                i = entry_rows[ptr[d] : ptr[d + 1]]
                assert np.all(np.diff(i) > 0)
                rebuilt[i, i + o] += entry_vals[ptr[d] : ptr[d + 1], k]
        expected = sp.csr_matrix(A)
        expected.sum_duplicates()
        assert np.array_equal(rebuilt, expected.toarray())
