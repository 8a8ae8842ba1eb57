"""The EN 13848 D1 filter, SD per window, isolated defects and recording validation
(trackvib.geometry). References are computed here from formulas and the filter's own
frequency response."""

from __future__ import annotations

import numpy as np
import pytest

from trackvib.geometry import (
    RecordingError,
    d1_filter,
    d1_response,
    isolated_defects,
    parse_csv,
    profile_from_arrays,
    sd_per_window,
    window_grid,
)

DX = 0.25  # m, a recording car's usual sampling
X = np.arange(0.0, 1000.0 + DX / 2, DX)
INNER = (X > 150) & (X < 850)  # away from the edges (the padding there is approximate)


def _amplitude(y: np.ndarray) -> float:
    return float(np.max(np.abs(y[INNER])))


@pytest.mark.parametrize("wavelength_m", [6.0, 10.0, 15.0])
def test_a_sine_inside_the_d1_band_keeps_its_amplitude(wavelength_m):
    a = 4e-3  # 4 mm
    out = d1_filter(X, a * np.sin(2 * np.pi * X / wavelength_m))
    gain = float(d1_response(wavelength_m, DX)[0])
    # a 4th-order Butterworth band-pass 1/25..1/3 cycles/m, squared (forward-backward): in the
    # middle of the band (6..15 m) |H|^2 > 0.97, so the amplitude is kept within 3 %
    assert gain > 0.97
    assert _amplitude(out) == pytest.approx(a * gain, rel=5e-3)
    assert _amplitude(out) == pytest.approx(a, rel=0.03)
    # zero phase: the filtered sine is in step with the input (its peak at the same chainage)
    crest = np.argmax(np.where(INNER, out, -np.inf))
    assert np.cos(2 * np.pi * X[crest] / wavelength_m - np.pi / 2) > 0.999


@pytest.mark.parametrize("wavelength_m", [1.0, 70.0])
def test_a_sine_outside_the_band_is_attenuated_as_the_response_says(wavelength_m):
    a = 4e-3
    out = d1_filter(X, a * np.sin(2 * np.pi * X / wavelength_m))
    gain = float(d1_response(wavelength_m, DX)[0])
    assert gain < 0.01  # 1 m: more than two octaves above 1/3 c/m; 70 m: below 1/25 c/m
    assert _amplitude(out) == pytest.approx(a * gain, rel=0.05, abs=2e-7)
    assert _amplitude(out) < 0.01 * a


def test_the_band_corners_are_the_en13848_limits():
    # -3 dB per pass at the corners, so the forward-backward gain there is exactly 1/2
    assert d1_response([3.0, 25.0], DX) == pytest.approx([0.5, 0.5], rel=1e-6)


def test_uneven_sampling_is_resampled_and_filtered_alike():
    rng = np.random.default_rng(1)
    x = np.sort(X + rng.uniform(-0.05, 0.05, X.size))
    x[0], x[-1] = X[0], X[-1]
    a, lam = 3e-3, 12.0
    out = d1_filter(x, a * np.sin(2 * np.pi * x / lam))
    ref = a * float(d1_response(lam, DX)[0]) * np.sin(2 * np.pi * x / lam)
    inner = (x > 150) & (x < 850)
    assert np.max(np.abs(out[inner] - ref[inner])) < 0.02 * a


def test_sd_of_a_sine_is_amplitude_over_root_two_per_window():
    a, lam = 2e-3, 10.0  # 200 m holds 20 whole periods
    y = a * np.sin(2 * np.pi * X / lam)
    windows = sd_per_window(X, y, 200.0)
    assert [(w.from_m, w.to_m) for w in windows] == [(k * 200.0, k * 200.0 + 200) for k in range(5)]
    for w in windows:
        assert w.sd_m == pytest.approx(a / np.sqrt(2), rel=2e-3)


def test_sd_windows_keep_a_long_remainder_and_merge_a_short_one():
    x = np.arange(0.0, 530.0, DX)
    assert [w.to_m for w in sd_per_window(x, np.zeros_like(x))][-2:] == [400.0, x[-1]]
    x = np.arange(0.0, 450.0, DX)
    assert [w.to_m for w in sd_per_window(x, np.zeros_like(x))] == [200.0, x[-1]]


def test_an_isolated_cosine_dip_is_found_at_its_chainage_with_its_depth():
    depth, length, centre = 12e-3, 8.0, 503.0  # a 12 mm dip over 8 m (inside the D1 band)
    u = (X - centre) / length
    raw = np.where(np.abs(u) <= 0.5, -0.5 * depth * (1 + np.cos(2 * np.pi * u)), 0.0)
    d1 = d1_filter(X, raw)
    # reference: the dip through the filter's gain applied in the frequency domain
    f = np.fft.rfftfreq(X.size, DX)
    gain = np.zeros_like(f)
    gain[1:] = d1_response(1.0 / f[1:], DX)
    ref = np.fft.irfft(np.fft.rfft(raw) * gain, X.size)
    found = isolated_defects(X, d1, 0.5 * depth)
    assert len(found) == 1
    dip = found[0]
    assert dip.chainage_m == pytest.approx(centre, abs=DX)
    assert dip.value_m < 0
    assert dip.magnitude_m == pytest.approx(-ref.min(), rel=0.01)
    assert 0.6 * depth < dip.magnitude_m < depth  # the band-pass takes off the dip's mean
    assert dip.from_m < centre < dip.to_m and dip.to_m - dip.from_m < length


def test_isolated_defects_split_at_a_sign_change():
    y = np.array([0, 2, 3, 2, -2, -4, -1, 0, 0], dtype=float) * 1e-3
    x = np.arange(y.size, dtype=float)
    found = isolated_defects(x, y, 1.5e-3)
    assert [(d.chainage_m, d.value_m) for d in found] == [(2.0, 3e-3), (5.0, -4e-3)]
    assert (found[0].from_m, found[0].to_m) == (1.0, 3.0)


# ---- recording validation ------------------------------------------------------------------


def _good(n: int = 800) -> tuple[np.ndarray, np.ndarray]:
    x = np.arange(n) * DX
    return x, 3.0 * np.sin(2 * np.pi * x / 11.0)


def test_a_good_csv_parses():
    x, y = _good()
    text = "chainage_m,longitudinal_level_mm,longitudinal_level_right_mm\n" + "\n".join(
        f"{a},{b},{-b}" for a, b in zip(x, y, strict=True)
    )
    p = parse_csv(text)
    assert p.samples == x.size and p.sample_interval_m == pytest.approx(DX)
    assert np.allclose(p.longitudinal_level_right_mm, -y)
    assert p.columns == ["chainage_m", "longitudinal_level_mm", "longitudinal_level_right_mm"]


def _error(fn, *args, **kw) -> RecordingError:
    with pytest.raises(RecordingError) as info:
        fn(*args, **kw)
    return info.value


def test_bad_recordings_name_the_column():
    x, y = _good()
    back = x.copy()
    back[100] = back[98]
    assert _error(profile_from_arrays, back, y).column == "chainage_m"
    gap = x.copy()
    gap[400:] += 20.0
    err = _error(profile_from_arrays, gap, y)
    assert (err.column, err.row) == ("chainage_m", 400) and "gap" in err.msg
    spike = y.copy()
    spike[300] += 40.0
    err = _error(profile_from_arrays, x, spike)
    assert (err.column, err.row) == ("longitudinal_level_mm", 300) and "spike" in err.msg
    err = _error(profile_from_arrays, x, y / 1000.0)  # metres in the mm column
    assert err.column == "longitudinal_level_mm" and "metres" in err.msg
    err = _error(profile_from_arrays, x, y * 1000.0)  # micrometres
    assert err.column == "longitudinal_level_mm" and "micrometres" in err.msg
    err = _error(profile_from_arrays, x / 1000.0, y)  # km
    assert err.column == "chainage_m" and "km" in err.msg
    err = _error(profile_from_arrays, x, y, y[:-1])
    assert err.column == "longitudinal_level_right_mm"
    err = _error(parse_csv, "chainage_m,level_mm\n0,1\n")
    assert err.column == "level_mm"
    err = _error(parse_csv, "chainage_m,longitudinal_level_mm\n0,1\n0.25,abc\n")
    assert (err.column, err.row) == ("longitudinal_level_mm", 1)


def test_window_grid_is_fixed_by_the_stretch_not_by_the_data():
    """Windows of a section start at the section's start, every 200 m; a remainder shorter
    than half a window joins the window before it. Outside the sections the grid is the
    multiples of 200 m from chainage 0, cut at the sections' ends."""
    assert window_grid([(12000.0, 12530.0)]) == [
        (12000.0, 12200.0),
        (12200.0, 12400.0),
        (12400.0, 12530.0),
    ]
    assert window_grid([(150.0, 600.0)]) == [(150.0, 350.0), (350.0, 600.0)]
    # a recording from 37.5 to 1100 m over a line of one section 100..980 m
    got = window_grid([(100.0, 980.0)], data_from_m=37.5, data_to_m=1100.0)
    assert got == [
        (0.0, 100.0),  # before the section: the 200 m grid from 0, cut at the section
        (100.0, 300.0),
        (300.0, 500.0),
        (500.0, 700.0),
        (700.0, 980.0),  # 80 m left over: joins the window before
        (980.0, 1200.0),  # 980..1000 is too short: joins 1000..1200
    ]


def test_sd_on_a_fixed_grid_does_not_depend_on_the_first_sample():
    rng = np.random.default_rng(7)
    lam = rng.uniform(4.0, 20.0, 12)
    amp = rng.uniform(0.5e-3, 2e-3, 12)
    ph = rng.uniform(0, 2 * np.pi, 12)

    def level(x):
        env = 1.0 + 0.8 * np.sin(2 * np.pi * x / 700.0)  # the SD varies along the line
        return env * sum(
            a * np.sin(2 * np.pi * x / w + p) for a, w, p in zip(amp, lam, ph, strict=True)
        )

    windows = window_grid([(0.0, 600.0), (600.0, 1000.0)])
    sd = {}
    for first in (0.0, 37.5):
        x = X[first <= X]
        got = sd_per_window(x, d1_filter(x, level(x)), windows=windows)
        sd[first] = {(w.from_m, w.to_m): w.sd_m for w in got}
    for key in [(200.0, 400.0), (400.0, 600.0), (600.0, 800.0), (800.0, 1000.0)]:
        assert sd[37.5][key] == pytest.approx(sd[0.0][key], rel=1e-4), key
