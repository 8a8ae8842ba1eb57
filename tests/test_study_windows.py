"""Window planning of a line study: the range covered exactly, margins from the decay length."""

import itertools
import math

import numpy as np
import pytest

from trackvib.solver.presets import track_preset, vehicle_preset
from trackvib.solver.resolve import END_MARGIN_M, RUN_IN_M, RUN_OUT_M
from trackvib.study import margins_for, plan_windows
from trackvib.study.windows import MAX_SETTLE_M

SOFT = {"ballast": {"stiffness_N_per_m": 3.0e7}, "subgrade": {"stiffness_N_per_m": 3.0e7}}
SECTIONS = [
    {"id": "A", "start_m": 0.0, "end_m": 600.0},
    {"id": "B", "start_m": 600.0, "end_m": 1000.0, "track": SOFT},
]


def decay_length(pad, ballast, subgrade, spacing, E, I):
    """1/beta with beta = (k / 4EI)^(1/4), k = the seat's springs in series per spacing."""
    k = 1.0 / (1.0 / pad + 1.0 / ballast + 1.0 / subgrade) / spacing
    return (4.0 * E * I / k) ** 0.25


def slowest_sprung_time_constant(car):
    """1 / (smallest decay rate) of a car's body and bogies (bounce and pitch each) on their
    springs with the wheels held: Zhai's vehicle (body on two bogies' secondary suspension at
    +-bogie_spacing/2, each bogie on its two wheels' primary suspension at +-wheelbase/2), s."""
    mc, jc = car["car_body"]["mass_kg"], car["car_body"]["pitch_inertia_kg_m2"]
    mb, jb = car["bogie"]["mass_kg"], car["bogie"]["pitch_inertia_kg_m2"]
    lc, lt = car["bogie_spacing_m"] / 2, car["wheelbase_m"] / 2
    # DOFs: body z, body pitch, bogie 1 z, bogie 1 pitch, bogie 2 z, bogie 2 pitch
    M = np.diag([mc, jc, mb, jb, mb, jb])

    def matrix(ks, kp):
        A = np.zeros((6, 6))
        for sign, zb, pb in ((1.0, 2, 3), (-1.0, 4, 5)):
            g = np.zeros(6)  # secondary spring elongation per DOF: z_c + sign lc th_c - z_b
            g[0], g[1], g[zb] = 1.0, sign * lc, -1.0
            A += ks * np.outer(g, g)
            for wsign in (1.0, -1.0):  # primary: z_b + wsign lt th_b - (held wheel)
                h = np.zeros(6)
                h[zb], h[pb] = 1.0, wsign * lt
                A += kp * np.outer(h, h)
        return A

    K = matrix(car["secondary"]["stiffness_N_per_m"], car["primary"]["stiffness_N_per_m"])
    C = matrix(car["secondary"]["damping_Ns_per_m"], car["primary"]["damping_Ns_per_m"])
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [-Mi @ K, -Mi @ C]])
    return 1.0 / (-np.linalg.eigvals(A).real).min()


def test_margins_follow_the_decay_length_and_the_vehicle():
    t = track_preset("zhai-2004")
    ld = decay_length(
        t["pad"]["stiffness_N_per_m"],
        SOFT["ballast"]["stiffness_N_per_m"],  # the soft section is the softest track
        SOFT["subgrade"]["stiffness_N_per_m"],
        t["sleeper"]["spacing_m"],
        t["rail"]["E_Pa"],
        t["rail"]["I_m4"],
    )
    car = vehicle_preset("manchester-coach")
    extent = car["bogie_spacing_m"] + car["wheelbase_m"]
    boundary = max(END_MARGIN_M, 4 * math.pi * ld)
    tau = slowest_sprung_time_constant(car)
    settle = max(RUN_IN_M, car["length_m"], min(3 * tau * 120 / 3.6, MAX_SETTLE_M))
    tail = max(RUN_OUT_M, 2 * math.pi * ld)
    m = margins_for("zhai-2004", SECTIONS, "manchester-coach", 120)
    assert m.decay_length_m == pytest.approx(ld, rel=1e-12)
    assert m.run_in_m == pytest.approx(boundary + extent + settle, rel=1e-12)
    assert m.run_out_m == pytest.approx(tail + extent + boundary, rel=1e-12)
    assert f"{ld:.3f} m" in m.basis
    # the base track alone has a shorter decay length
    base = margins_for("zhai-2004", SECTIONS[:1], "manchester-coach", 120)
    assert base.decay_length_m < m.decay_length_m


@pytest.mark.parametrize(("lo", "hi", "w"), [(0, 1000, 250), (12.3, 5012.3, 300), (5, 7, 250)])
def test_windows_cover_the_range_exactly(lo, hi, w):
    m = margins_for("zhai-2004", SECTIONS, "manchester-coach", 120)
    plan = plan_windows(lo, hi, m, w)
    ws = plan.windows
    assert len(ws) == math.ceil((hi - lo) / w)
    assert ws[0].from_m == lo and ws[-1].to_m == hi
    for a, b in itertools.pairwise(ws):
        assert a.to_m == b.from_m  # no gap, no overlap
    for i, win in enumerate(ws):
        assert win.index == i
        assert win.to_m - win.from_m <= w + 1e-9
        assert win.from_m - win.model_from_m >= m.run_in_m - 1e-9
        assert win.model_to_m - win.to_m >= m.run_out_m - 1e-9
        # the model ends are on the sleeper grid from chainage 0 (0.6 m)
        for x in (win.model_from_m, win.model_to_m):
            assert abs(x / 0.6 - round(x / 0.6)) < 1e-6
        assert win.model_from_m > win.from_m - m.run_in_m - 0.6


def test_bad_ranges_are_rejected():
    m = margins_for("zhai-2004", SECTIONS, "manchester-coach", 120)
    with pytest.raises(ValueError, match="greater than from_m"):
        plan_windows(10, 10, m)
    with pytest.raises(ValueError, match="window_m"):
        plan_windows(0, 10, m, 0)


def test_a_lightly_damped_body_caps_the_settling_run_and_says_so():
    car = vehicle_preset("cc2600")
    tau = slowest_sprung_time_constant(car)
    assert 3 * tau * 120 / 3.6 > MAX_SETTLE_M  # its body bounce is lightly damped
    m = margins_for("zhai-2004", SECTIONS, "cc2600", 120)
    assert m.settle_m == MAX_SETTLE_M
    assert "capped" in m.basis
    # at walking pace the same vehicle needs no cap
    slow = margins_for("zhai-2004", SECTIONS, "cc2600", 5)
    assert slow.settle_m == pytest.approx(max(car["length_m"], 3 * tau * 5 / 3.6))
    assert "capped" not in slow.basis


@pytest.mark.parametrize(("length", "expected"), [(400, 250), (2000, 500), (10_000, 1000)])
def test_the_default_window_is_a_quarter_of_the_range_within_its_bounds(length, expected):
    m = margins_for("zhai-2004", SECTIONS, "manchester-coach", 120)
    plan = plan_windows(0, length, m, slowest_speed_kmh=120)
    assert plan.window_m == expected
    assert len(plan.windows) == math.ceil(length / expected)


def test_a_slow_run_gets_windows_it_crosses_within_the_run_time_cap():
    from trackvib.study.windows import MAX_WINDOW_RUN_S

    m = margins_for("zhai-2004", SECTIONS, "manchester-coach", 20)
    plan = plan_windows(0, 10_000, m, slowest_speed_kmh=20)
    travel = plan.window_m + m.run_in_m + m.run_out_m
    assert travel / (20 / 3.6) == pytest.approx(MAX_WINDOW_RUN_S)
    assert plan.window_m < 1000
    # an asked window length is kept
    assert plan_windows(0, 10_000, m, 900, slowest_speed_kmh=20).window_m == 900
