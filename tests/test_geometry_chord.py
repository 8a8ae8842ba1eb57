"""The 62 ft mid-chord offset (trackvib.geometry.chord, 49 CFR 213.63) on an analytic profile:
a single cosine dip, whose offset is known in closed form (issue 25 item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from trackvib.geometry import CHORD_62FT_M, mid_chord_offset

DEPTH_MM, LAMBDA_M, AT_M = 60.0, 10.0, 100.0  # the dip: depth, length, centre


def _dip(x: np.ndarray) -> np.ndarray:
    """z = -d/2 (1 + cos(2 pi u / lambda)) for |u| < lambda/2, u = x - centre, 0 elsewhere
    (mm, dip-negative): the brief's -d/2 (1 - cos(2 pi x / lambda)) shifted by half a length."""
    u = x - AT_M
    z = -0.5 * DEPTH_MM * (1 + np.cos(2 * np.pi * u / LAMBDA_M))
    return np.where(np.abs(u) < LAMBDA_M / 2, z, 0.0)


def _closed_form(x: np.ndarray) -> np.ndarray:
    """MCO = z(x) - (z(x - L/2) + z(x + L/2)) / 2 with the analytic z (no samples)."""
    h = CHORD_62FT_M / 2
    return _dip(x) - 0.5 * (_dip(x - h) + _dip(x + h))


def test_62ft_chord_is_exact():
    assert abs(CHORD_62FT_M - 18.8976) < 1e-12


def test_mco_of_a_cosine_dip_matches_its_closed_form():
    x = np.arange(0.0, 200.0 + 1e-9, 0.05)
    mco = mid_chord_offset(x, _dip(x))
    ok = ~np.isnan(mco)
    # undefined exactly where the chord reaches outside the recording
    h = CHORD_62FT_M / 2
    assert np.array_equal(~ok, (x - h < x[0] - 1e-6) | (x + h > x[-1] + 1e-6))
    # the chord ends fall between samples: linear interpolation of a smooth dip, error
    # below the second difference over one step (d (2 pi / lambda)^2 dx^2 / 8)
    tol = DEPTH_MM * (2 * np.pi / LAMBDA_M) ** 2 * 0.05**2 / 8 + 1e-9
    assert np.max(np.abs(mco[ok] - _closed_form(x[ok]))) <= tol
    # at the dip centre the chord ends sit on the level rail: the offset is -d (dip-negative)
    centre = int(np.argmin(np.abs(x - AT_M)))
    assert mco[centre] == pytest.approx(-DEPTH_MM, abs=1e-9)
    assert np.nanmax(np.abs(mco)) == pytest.approx(DEPTH_MM, abs=1e-9)
    # with the dip under a chord end the middle point is level: +d/2 there
    assert np.nanmax(mco) == pytest.approx(DEPTH_MM / 2, abs=tol)


def test_mco_of_a_straight_grade_is_zero_and_bad_input_is_refused():
    x = np.linspace(0.0, 50.0, 501)
    assert np.nanmax(np.abs(mid_chord_offset(x, 3.0 * x + 7.0))) < 1e-9
    with pytest.raises(ValueError):
        mid_chord_offset(x, x[:-1])
    with pytest.raises(ValueError):
        mid_chord_offset(x, x, chord_m=0.0)
