"""A window's rail profile outside the recording (issue 18, item 8): a recording that covers
exactly the studied sections leaves the first window's run-in and the last one's run-out
without measured geometry. There the profile is the stated one: ``flat`` (zero at the model
end, a raised-cosine taper to the recording's edge value, so no step) or ``mirrored`` (the
recording reflected about its edge sample). The stretch is named, and it never reaches into
a window's own (assessed) stretch."""

import math

import numpy as np
import pytest

from trackvib.solver.excitation import excitation_for
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import parse_scenario
from trackvib.solver.simulate import simulate
from trackvib.study import (
    RUN_IN_PROFILES,
    RecordedProfile,
    margins_for,
    plan_windows,
    unmeasured_stretches,
    window_scenario,
)

TRACK = {"preset": "zhai-2004", "rail": {"elements_per_bay": 1}}
SECTIONS = [
    {"id": "A", "label": "first", "start_m": 1000.0, "end_m": 1200.0},
    {"id": "B", "label": "last", "start_m": 1200.0, "end_m": 1400.0},
]
VEHICLE = "manchester-coach"
FAST = {"time_step_s": 4e-4}
X0, X1 = 1000.0, 1400.0  # the recording covers exactly the sections


def level_mm(x):
    """The recorded level, mm: not zero at either end, so a flat run-in must blend."""
    return 3.0 + 2.0 * np.sin(2 * np.pi * np.asarray(x) / 17.0)


def recording(outside=None, x0=X0, x1=X1, step=0.25):
    x = np.arange(x0, x1 + step / 2, step)
    return RecordedProfile(x, level_mm(x), outside)


def plan():
    return plan_windows(X0, X1, margins_for(TRACK, SECTIONS, VEHICLE, 120), 200.0)


def scenario(w, rec):
    return window_scenario(
        w, track=TRACK, sections=SECTIONS, vehicle=VEHICLE, speed_kmh=120, irregularity=rec
    )


def profile_of(sc):
    pairs = np.array(sc["irregularity"]["profile"])
    return pairs[:, 0], pairs[:, 1]


def flat_taper_mm(x, model_end_m, edge_m, edge_mm):
    """The stated flat run-in: 0 at the model end, edge_mm at the recording's edge, a
    raised cosine between (computed here from its definition)."""
    s = (np.asarray(x) - model_end_m) / (edge_m - model_end_m)
    return edge_mm * 0.5 * (1.0 - np.cos(np.pi * s))


def test_the_run_in_profiles_are_one_list():
    assert RUN_IN_PROFILES == ("flat", "mirrored")


def test_flat_run_in_tapers_from_zero_to_the_recording_without_a_step():
    p = plan()
    first, last = p.windows[0], p.windows[-1]
    assert first.model_from_m < X0 and last.model_to_m > X1  # the margins leave the recording
    rec = recording("flat")
    for w, model_end, edge in ((first, first.model_from_m, X0), (last, last.model_to_m, X1)):
        sc = scenario(w, rec)
        x, z = profile_of(sc)
        assert x[0] <= w.model_from_m and x[-1] >= w.model_to_m  # the whole model stretch
        assert np.all(np.diff(x) > 0)
        outside = (x < X0) | (x > X1)
        assert outside.any()
        # as stated: the taper outside the recording, the recording inside it
        np.testing.assert_allclose(
            z[outside], flat_taper_mm(x[outside], model_end, edge, level_mm(edge)), atol=1e-9
        )
        np.testing.assert_allclose(z[~outside], level_mm(x[~outside]), atol=1e-9)
        end = np.argmin(np.abs(x - model_end))
        assert x[end] == pytest.approx(model_end) and z[end] == 0.0  # flat (zero) at the end
        # continuous: no jump between neighbouring samples larger than the taper's steepest
        # slope (pi/2 edge/L) or the recording's (2 pi/17 * 2 mm/m) over the sample spacing
        taper_slope = math.pi / 2 * level_mm(edge) / abs(edge - model_end)
        slope = max(taper_slope, 2 * np.pi / 17 * 2.0)
        assert np.all(np.abs(np.diff(z)) <= slope * np.diff(x) + 1e-9)
        # the solver meets that profile at every wheel, at every step (to its 1 cm grid)
        res = resolve(parse_scenario(sc | FAST))
        xw = res.wheel_positions_m()
        assert xw.min() < X0 or xw.max() > X1  # the wheels do run over the taper
        np.testing.assert_allclose(
            excitation_for(res).contact_offset_m, 1e-3 * np.interp(xw, x, z), atol=1e-8
        )


def test_mirrored_run_in_reflects_the_recording_about_its_edge():
    p = plan()
    first, last = p.windows[0], p.windows[-1]
    rec = recording("mirrored")
    x, z = profile_of(scenario(first, rec))
    d = np.linspace(0.0, X0 - first.model_from_m, 2001)
    recorded = rec.chainage_m, rec.level_mm  # the samples, interpolated as the solver does
    np.testing.assert_allclose(np.interp(X0 - d, x, z), np.interp(X0 + d, *recorded), atol=1e-9)
    x, z = profile_of(scenario(last, rec))
    d = np.linspace(0.0, last.model_to_m - X1, 2001)
    np.testing.assert_allclose(np.interp(X1 + d, x, z), np.interp(X1 - d, *recorded), atol=1e-9)
    # continuous at the edge: the neighbours of the edge sample are mirror images
    i = int(np.flatnonzero(x == X1)[0])
    assert z[i - 1] == pytest.approx(z[i + 1]) and z[i] == pytest.approx(level_mm(X1))


def test_a_recording_shorter_than_the_run_in_is_mirrored_again_and_again():
    """A 30 m recording and a 140 m run-in: the even periodic extension (period 60 m)."""
    p = plan_windows(1000.0, 1030.0, margins_for(TRACK, [], VEHICLE, 120), 30.0)
    w = p.windows[0]
    assert 1000.0 - w.model_from_m > 2 * 30.0
    rec = recording("mirrored", 1000.0, 1030.0)
    x, z = profile_of(window_scenario(w, track=TRACK, sections=[], vehicle=VEHICLE,
                                      speed_kmh=120, irregularity=rec))  # fmt: skip
    u = np.linspace(w.model_from_m, w.model_to_m, 5001)
    t = np.mod(u - 1000.0, 60.0)
    t = np.where(t > 30.0, 60.0 - t, t)  # distance folded back into the recording
    expected = np.interp(1000.0 + t, rec.chainage_m, rec.level_mm)
    np.testing.assert_allclose(np.interp(u, x, z), expected, atol=1e-9)


def test_the_unmeasured_stretches_lie_in_the_margins_only():
    p = plan()
    rec = recording("flat")
    first, last = p.windows[0], p.windows[-1]
    assert rec.unmeasured(first.model_from_m, first.model_to_m) == [(first.model_from_m, X0)]
    assert rec.unmeasured(last.model_from_m, last.model_to_m) == [(X1, last.model_to_m)]
    stretches = unmeasured_stretches(rec, p.windows)
    assert stretches == [(first.model_from_m, X0), (X1, last.model_to_m)]
    for a, b in stretches:  # outside every window's own (assessed) stretch
        assert all(b <= w.from_m or a >= w.to_m for w in p.windows)
    # a recording that covers the models leaves nothing unmeasured
    assert unmeasured_stretches(recording("flat", 0.0, 3000.0), p.windows) == []


@pytest.mark.parametrize("outside", [None, *RUN_IN_PROFILES])
def test_an_own_stretch_outside_the_recording_is_refused(outside):
    """Measured geometry is never made up inside a window's own stretch: its sections are
    assessed there."""
    w = plan().windows[0]  # own stretch 1000-1200 m
    with pytest.raises(ValueError, match="recording covers only"):
        scenario(w, recording(outside, 1010.0, 1400.0))


def test_without_a_run_in_profile_the_recording_must_cover_the_model():
    w = plan().windows[0]
    with pytest.raises(ValueError, match="recording covers only"):
        scenario(w, recording(None))
    with pytest.raises(ValueError, match="run_in_profile"):
        RecordedProfile(np.array([0.0, 1.0]), np.array([0.0, 0.0]), "tilted")


SINGLE_WHEEL = {"type": "single_wheel", "mass_kg": 1000, "static_load_kN": 100,
                "wheel_radius_m": 0.46}  # fmt: skip


def test_the_flat_taper_makes_no_impact_where_a_step_would():
    """A recording standing 4 mm low everywhere (a constant level: no dynamic load on its own)
    studied with the flat run-in: from 5 m before the recording's edge to the section's end,
    the wheel-rail force is as on a smooth rail, and so is the section's maximum; the same
    recording entered through a step from zero (0 to 4 mm over one 0.25 m sample) is an
    impact there."""
    secs = [{"id": "A", "start_m": 1000.0, "end_m": 1030.0}]
    w = plan_windows(1000.0, 1030.0, margins_for(TRACK, secs, SINGLE_WHEEL, 120), 30.0).windows[0]
    x = np.arange(1000.0, 1030.0001, 0.25)
    rec = RecordedProfile(x, np.full(x.size, 4.0), "flat")

    def peaks_kN(irregularity) -> tuple[float, float]:
        """(largest force with the wheel in 995-1030 m, the section's maximum), kN."""
        sc = window_scenario(w, track=TRACK, sections=secs, vehicle=SINGLE_WHEEL,
                             speed_kmh=120, irregularity=irregularity, extra=FAST)  # fmt: skip
        out = simulate(sc).to_dict()
        f = np.array(out["histories"]["wheel_rail_force_kN"][0])
        xw = np.array(out["histories"]["wheel_position_m"][0])
        near = (xw >= 995.0) & (xw <= 1030.0)
        return float(f[near].max()), out["sections"][0]["max_wheel_rail_force_kN"]

    step = np.column_stack(
        [np.r_[w.model_from_m, 999.75, x, w.model_to_m], np.r_[0.0, 0.0, np.full(x.size, 4.0), 4.0]]
    )
    smooth = peaks_kN(None)  # the sleeper-passing variation alone
    tapered = peaks_kN(rec)
    stepped = peaks_kN({"profile": step.tolist()})
    assert smooth[0] == pytest.approx(100.0, rel=0.05)
    for got, ref in zip(tapered, smooth, strict=True):
        # 0.2 % of the static load: what is left near the edge of the wheel's start on the
        # taper's slope (the run-in's static start); the section itself agrees to 0.02 %
        assert got == pytest.approx(ref, abs=0.002 * 100.0)
    assert stepped[0] > smooth[0] + 0.3 * 100.0
