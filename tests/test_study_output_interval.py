"""A study window's stored histories are decimated (service: 200 Hz); its maxima and envelopes,
which the study reads, are taken at every step and must not change with the output interval."""

from __future__ import annotations

import numpy as np
import pytest

from trackvib import study
from trackvib.service.core.solver_adapter import WINDOW_OUTPUT_INTERVAL_S
from trackvib.solver import simulate

TRACK = {"preset": "zhai-2004", "rail": {"elements_per_bay": 2}}
SECTIONS = [{"id": "A", "start_m": 0, "end_m": 30}]
WHEEL = {"type": "single_wheel", "mass_kg": 900, "static_load_kN": 100, "wheel_radius_m": 0.46}


@pytest.mark.slow  # two solver runs (seconds of CPU)
def test_output_interval_changes_no_maximum_or_envelope():
    margins = study.margins_for(TRACK, SECTIONS, WHEEL, 100)
    window = study.plan_windows(0, 30, margins, 30).windows[0]
    kw = dict(
        track=TRACK,
        sections=SECTIONS,
        vehicle=WHEEL,
        speed_kmh=100,
        irregularity={"spectrum": "fra-5", "seed": 2},
    )
    full = simulate(study.window_scenario(window, **kw)).to_dict()
    thin = simulate(
        study.window_scenario(window, extra={"output_interval_s": WINDOW_OUTPUT_INTERVAL_S}, **kw)
    ).to_dict()
    assert len(thin["histories"]["time_s"]) * 5 < len(full["histories"]["time_s"])
    # the same to the 8 significant digits the result is written with: the runs are cut into
    # chunks of whole output intervals, and the contact Newton starts a chunk from the last
    # compressions without their trend (kernel.py: ``older``), within its tolerance
    assert len(thin["sections"]) == len(full["sections"])
    for a, b in zip(thin["sections"], full["sections"], strict=True):
        assert a.keys() == b.keys()
        for key, value in a.items():
            if isinstance(value, float):
                assert value == pytest.approx(b[key], rel=1e-6), key
            else:
                assert value == b[key], key
    for key in ("rail_deflection_mm", "wheel_rail_force_max_kN", "ballast_pressure_kPa"):
        a, b = (np.array(e["envelopes"][key], dtype=float) for e in (thin, full))  # None: NaN
        assert np.isfinite(b).sum() > 10
        # the same to the 8 significant digits the result is written with
        np.testing.assert_allclose(a, b, rtol=1e-6, equal_nan=True)
