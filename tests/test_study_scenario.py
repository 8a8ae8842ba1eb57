"""A window's scenario: sections and the rail profile at their true chainage, the same rail in
every window, and the solver's property-only sections."""

import numpy as np
import pytest

from trackvib.solver import irregularity as irr
from trackvib.solver.excitation import excitation_for
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import parse_scenario
from trackvib.solver.simulate import simulate
from trackvib.study import (
    RecordedProfile,
    combined,
    margins_for,
    plan_windows,
    window_scenario,
)
from trackvib.study.scenario import DURATION_GRID_S

SOFT = {"ballast": {"stiffness_N_per_m": 3.0e7}}
SECTIONS = [
    {"id": "A", "label": "stiff", "start_m": 1000.0, "end_m": 1150.0},
    {"id": "B", "label": "soft", "start_m": 1150.0, "end_m": 1400.0, "track": SOFT},
]
TRACK = {"preset": "zhai-2004", "rail": {"elements_per_bay": 1}}
VEHICLE = "manchester-coach"
FAST = {"time_step_s": 4e-4}


def plan():
    return plan_windows(1000.0, 1400.0, margins_for(TRACK, SECTIONS, VEHICLE, 120), 200.0)


def test_sections_are_clipped_to_the_own_stretch_and_the_margins():
    p = plan()
    w = p.windows[0]  # 1000-1200: A whole, B's first 50 m; B continues in the run-out
    sc = window_scenario(w, track=TRACK, sections=SECTIONS, vehicle=VEHICLE, speed_kmh=120)
    assert sc["track_start_m"] == w.model_from_m
    assert sc["track_length_m"] == pytest.approx(w.model_to_m - w.model_from_m)
    own = [s for s in sc["sections"] if s.get("assess", True)]
    assert [(s["id"], s["start_m"], s["end_m"]) for s in own] == [
        ("A", 1000.0, 1150.0),
        ("B", 1150.0, 1200.0),
    ]
    margin = [s for s in sc["sections"] if not s.get("assess", True)]
    assert [(s["id"], s["start_m"], s["end_m"]) for s in margin] == [("B", 1200.0, w.model_to_m)]
    assert margin[0]["track"] == SOFT
    # the solver reports only the own stretch, every piece assessed
    res = resolve(parse_scenario(sc))
    assert [(s.id, s.start_m, s.end_m) for s in res.sections] == [
        ("A", 1000.0, 1150.0),
        ("B", 1150.0, 1200.0),
    ]
    # ... and the soft margin piece is a region with its own ballast
    soft = [r for r in res.regions if r.start_m == 1200.0]
    assert soft and soft[0].props.ballast_stiffness_N_per_m == 3.0e7


def test_a_recorded_profile_is_cut_at_its_true_chainage():
    p = plan()
    x = np.arange(0.0, 3000.0, 0.25)
    z = 2.0 * np.sin(2 * np.pi * x / 17.0)  # mm
    rec = RecordedProfile(x, z)
    w = p.windows[1]
    sc = window_scenario(
        w, track=TRACK, sections=SECTIONS, vehicle=VEHICLE, speed_kmh=120, irregularity=rec
    )
    pairs = np.array(sc["irregularity"]["profile"])
    assert pairs[0, 0] <= w.model_from_m and pairs[-1, 0] >= w.model_to_m
    assert pairs[1, 0] > w.model_from_m and pairs[-2, 0] < w.model_to_m  # no more than needed
    np.testing.assert_allclose(pairs[:, 1], 2.0 * np.sin(2 * np.pi * pairs[:, 0] / 17.0))
    # the solver meets the recording's level at each wheel's chainage
    res = resolve(parse_scenario(sc | FAST))
    offset = excitation_for(res).contact_offset_m
    xw = res.wheel_positions_m()
    np.testing.assert_allclose(offset, 1e-3 * np.interp(xw, x, z), atol=1e-7)
    with pytest.raises(ValueError, match="recording covers only"):
        RecordedProfile(x[x > 1000.0], z[x > 1000.0]).cut(w.model_from_m - 500, w.model_to_m)


def test_a_psd_profile_is_the_same_rail_across_a_join():
    p = plan()
    spec = {"spectrum": "fra-5", "seed": 7}
    offs = []
    for w in p.windows:
        sc = window_scenario(
            w,
            track=TRACK,
            sections=SECTIONS,
            vehicle=VEHICLE,
            speed_kmh=120,
            irregularity=spec,
            extra=FAST,
        )
        res = resolve(parse_scenario(sc))
        offs.append((res.wheel_positions_m()[:, 0], excitation_for(res).contact_offset_m[:, 0]))
    (x1, z1), (x2, z2) = offs
    join = p.windows[0].to_m
    # the leading wheel of both windows passes the join and the stretch around it
    near = np.linspace(join - 20.0, join + 20.0, 401)
    assert x1.min() < near[0] and x1.max() > near[-1] and x2.min() < near[0]
    a, b = np.interp(near, x1, z1), np.interp(near, x2, z2)
    band = irr.SPECTRA["fra-5"]
    ref = irr.sample_profile(
        "fra-5", 7, band.default_min_wavelength_m, band.default_max_wavelength_m, near
    )
    rms = np.sqrt(np.mean(ref**2))
    assert rms > 0
    # both windows meet the one rail of the line, to the solver's 1 cm interpolation grid
    assert np.max(np.abs(a - ref)) < 0.02 * rms
    assert np.max(np.abs(b - ref)) < 0.02 * rms
    # a different seed is a different rail: the check could fail
    other = irr.sample_profile(
        "fra-5", 8, band.default_min_wavelength_m, band.default_max_wavelength_m, near
    )
    assert np.max(np.abs(other - ref)) > 0.5 * rms


def test_property_only_sections_apply_but_are_not_reported():
    base = {
        "vehicle": {"type": "moving_load", "loads_kN": [100]},
        "track": TRACK,
        "speed_kmh": 100,
        "track_start_m": 0.0,
        "track_length_m": 80.0,
        "time_step_s": 4e-4,
        "sections": [{"id": "A", "start_m": 20.0, "end_m": 40.0}],
    }
    soft = {"id": "S", "start_m": 40.0, "end_m": 60.0, "track": SOFT, "assess": False}
    plain = simulate(base).to_dict()
    with_soft = simulate(base | {"sections": [*base["sections"], soft]}).to_dict()
    assert [s["id"] for s in with_soft["sections"]] == ["A"]
    assert with_soft["inputs"]["sections"] == plain["inputs"]["sections"]
    # the automatic start and duration ignore the property-only section
    assert with_soft["inputs"]["start_position_m"] == plain["inputs"]["start_position_m"]
    assert with_soft["run"]["duration_s"] == plain["run"]["duration_s"]
    x = np.array(plain["envelopes"]["x_m"])
    inside = (x > 45.0) & (x < 55.0)
    w0 = np.array(plain["envelopes"]["rail_deflection_mm"])[inside]
    w1 = np.array(with_soft["envelopes"]["rail_deflection_mm"])[inside]
    assert np.all(w1 > 1.2 * w0)  # softer ballast there: larger deflection
    # a property-only piece may share the id of a reported section (a line section's margin)
    again = {**soft, "id": "A"}
    r = simulate(base | {"sections": [*base["sections"], again]}).to_dict()
    assert [s["id"] for s in r["sections"]] == ["A"]


def test_one_plan_for_every_run_of_a_study():
    coach = margins_for(TRACK, SECTIONS, VEHICLE, 120)
    loco = margins_for(TRACK, SECTIONS, "cc2600", 80)
    both = combined([coach, loco])
    assert both.run_in_m == max(coach.run_in_m, loco.run_in_m)
    assert both.run_out_m == max(coach.run_out_m, loco.run_out_m)
    w = plan_windows(1000.0, 1400.0, both, 200.0).windows[0]
    for vehicle, speed, own in ((VEHICLE, 120, coach), ("cc2600", 80, loco)):
        sc = window_scenario(w, track=TRACK, sections=SECTIONS, vehicle=vehicle, speed_kmh=speed)
        res = resolve(parse_scenario(sc | FAST))
        x = res.wheel_positions_m()
        # this run's own placement: last wheel boundary_m from the rail start, and tail_m
        # past the own stretch at the end
        assert x[0, -1] == pytest.approx(w.model_from_m + own.boundary_m)
        # (within a step and the whole milliseconds a window's run lasts)
        grid = DURATION_GRID_S + 4e-4
        assert x[-1, -1] == pytest.approx(w.to_m + own.tail_m, abs=speed / 3.6 * grid)
    # a window planned for the coach alone is too short for the locomotive
    short = plan_windows(1000.0, 1400.0, coach, 200.0).windows[0]
    with pytest.raises(ValueError, match="this run needs"):
        window_scenario(short, track=TRACK, sections=SECTIONS, vehicle="cc2600", speed_kmh=80)


@pytest.mark.parametrize("vehicle, speed", [(VEHICLE, 120), ("cc2600", 80)])
def test_the_windows_of_a_run_get_the_same_automatic_time_step(vehicle, speed):
    """Each window's run lasts a whole number of milliseconds, so the automatic time step
    divides it and is kept to the last bit (not shortened to divide each window's own
    duration): the windows' effective matrices are then equal on equal track, and shared."""
    margins = combined([margins_for(TRACK, SECTIONS, v, 120) for v in (VEHICLE, "cc2600")])
    windows = plan_windows(1000.0, 1400.0, margins, 100.0).windows
    steps = set()
    for w in windows:
        sc = window_scenario(w, track=TRACK, sections=SECTIONS, vehicle=vehicle, speed_kmh=speed)
        res = resolve(parse_scenario(sc))
        n = sc["duration_s"] / DURATION_GRID_S
        assert abs(n - round(n)) < 1e-9
        # the automatic step: that of the same run with the duration chosen by the solver
        auto = resolve(parse_scenario({**sc, "duration_s": None})).time_step_s
        assert res.time_step_s == auto
        steps.add(res.time_step_s)
    assert len(windows) == 4 and len(steps) == 1
