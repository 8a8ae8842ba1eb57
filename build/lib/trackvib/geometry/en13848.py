"""EN 13848 longitudinal level in the D1 wavelength band, its standard deviation per window and
its isolated defects (mean-to-peak).

Source: EN 13848-1:2019 (Railway applications - Track - Track geometry quality - Part 1:
Characterisation of track geometry), the wavelength range D1: 3 m < lambda <= 25 m for
longitudinal level; EN 13848-5 for isolated defects as mean-to-peak values and EN 13848-6 for
the standard deviation over a fixed length (200 m here, the window the contract names).

The standard fixes the band, not one digital filter. The filter here is **assumed**: a
4th-order Butterworth band-pass with its -3 dB corners at 1/25 and 1/3 cycles per metre,
applied forward and backward (``scipy.signal.sosfiltfilt``), so it has no phase shift (a
defect stays at its chainage) and its gain is |H(f)|^2 (exactly 0.5 at the corners, about 1
mid-band). A profile whose samples are not evenly spaced is first resampled linearly onto an
even grid at its median interval and the filtered level is read back at the given chainages
(assumed). ``d1_response`` gives the gain, so a test can predict what the filter does.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass

import numpy as np

D1_MIN_WAVELENGTH_M = 3.0  # EN 13848-1, D1 band lower limit (lambda > 3 m)
D1_MAX_WAVELENGTH_M = 25.0  # EN 13848-1, D1 band upper limit (lambda <= 25 m)
FILTER_ORDER = 4  # assumed (per pass; forward + backward doubles the roll-off)
UNIFORM_RTOL = 1e-6  # sample intervals within this of the median count as evenly spaced


@functools.lru_cache(maxsize=32)
def _sos(dx_m: float) -> np.ndarray:
    """Second-order sections of the D1 band-pass at the sample interval ``dx_m`` (m)."""
    nyquist = 0.5 / dx_m  # cycles per metre
    if nyquist <= 1.0 / D1_MIN_WAVELENGTH_M:
        raise ValueError(
            f"sample interval {dx_m:g} m too coarse for the D1 band: needs < "
            f"{D1_MIN_WAVELENGTH_M / 2:g} m"
        )
    from scipy import signal  # imported where used: the service starts without it

    band = [1.0 / D1_MAX_WAVELENGTH_M, 1.0 / D1_MIN_WAVELENGTH_M]
    return signal.butter(FILTER_ORDER, band, btype="bandpass", fs=1.0 / dx_m, output="sos")


def d1_response(wavelength_m: np.ndarray | float, dx_m: float) -> np.ndarray:
    """Amplitude gain of ``d1_filter`` (forward-backward: |H|^2) at the given wavelengths (m)
    for a profile sampled every ``dx_m`` metres."""
    from scipy import signal

    f = 1.0 / np.atleast_1d(np.asarray(wavelength_m, dtype=float))
    _, h = signal.sosfreqz(_sos(dx_m), worN=f, fs=1.0 / dx_m)
    return np.abs(h) ** 2


def _median_step(chainage_m: np.ndarray) -> float:
    return float(np.median(np.diff(chainage_m)))


def d1_filter(chainage_m: np.ndarray, level_m: np.ndarray) -> np.ndarray:
    """The longitudinal level in the EN 13848-1 D1 band (3 m < lambda <= 25 m), in metres, at
    the same chainages as ``level_m``. ``chainage_m`` strictly increasing (m).

    Zero-phase 4th-order Butterworth band-pass applied forward and backward (assumed, see the
    module text); edges padded by odd extension over up to three longest wavelengths."""
    x = np.asarray(chainage_m, dtype=float)
    y = np.asarray(level_m, dtype=float)
    if x.shape != y.shape or x.ndim != 1 or x.size < 8:
        raise ValueError("chainage_m and level_m must be 1-D, the same length, >= 8 samples")
    dx = _median_step(x)
    uniform = np.allclose(np.diff(x), dx, rtol=UNIFORM_RTOL, atol=0.0)
    if uniform:
        grid, yg = x, y
    else:
        n = int(np.floor((x[-1] - x[0]) / dx)) + 1
        grid = x[0] + dx * np.arange(n)
        yg = np.interp(grid, x, y)
    from scipy import signal

    pad = min(yg.size - 1, int(np.ceil(3 * D1_MAX_WAVELENGTH_M / dx)))
    out = signal.sosfiltfilt(_sos(dx), yg, padtype="odd", padlen=pad)
    return out if uniform else np.interp(x, grid, out)


@dataclass(frozen=True)
class WindowSD:
    """Standard deviation of the D1 level over one window (m)."""

    from_m: float
    to_m: float
    sd_m: float
    samples: int


HALF = 0.5  # a remainder shorter than half a window joins its neighbour (assumed)
MIN_COVER = 0.5  # a window is reported when the data cover at least half of it (assumed)


def _cut(a: float, b: float, origin_m: float, window_m: float) -> list[tuple[float, float]]:
    """``a``..``b`` cut at the multiples of ``window_m`` from ``origin_m``; a first or last
    piece shorter than half a window joins its neighbour."""
    tol = 1e-9 * window_m
    k = math.ceil((a - origin_m) / window_m - 1e-9)
    edges = [a]
    while (e := origin_m + k * window_m) < b - tol:
        if e > a + tol:
            edges.append(e)
        k += 1
    edges.append(b)
    if len(edges) > 2 and edges[1] - edges[0] < HALF * window_m - tol:
        edges.pop(1)
    if len(edges) > 2 and edges[-1] - edges[-2] < HALF * window_m - tol:
        edges.pop(-2)
    return list(itertools.pairwise(edges))


def window_grid(
    stretches: list[tuple[float, float]],
    window_m: float = 200.0,
    data_from_m: float | None = None,
    data_to_m: float | None = None,
    origin_m: float = 0.0,
) -> list[tuple[float, float]]:
    """The fixed SD windows (m) of a line, the same for every recording of it.

    Each stretch (a line section, ``start``..``end``, not overlapping) is cut every
    ``window_m`` from its own start, so a window never spans two sections; a remainder
    shorter than half a window joins the window before it (assumed). Where
    ``data_from_m``..``data_to_m`` (a recording) reaches outside the stretches, the grid
    there is the multiples of ``window_m`` from ``origin_m`` (the line's chainage 0), cut
    at the stretches' ends."""
    if window_m <= 0:
        raise ValueError("window_m must be positive")
    spans = sorted((float(a), float(b)) for a, b in stretches if b > a)
    gaps: list[tuple[float, float]] = []
    if data_from_m is not None and data_to_m is not None:
        lo = origin_m + math.floor((data_from_m - origin_m) / window_m + 1e-9) * window_m
        hi = origin_m + math.ceil((data_to_m - origin_m) / window_m - 1e-9) * window_m
        ends = [lo, *[e for ab in spans for e in ab], hi]
        for a, b in zip(ends[::2], ends[1::2], strict=True):
            a, b = max(a, lo), min(b, hi)
            if b > a and b > data_from_m and a < data_to_m:
                gaps.append((a, b))
    out = [w for a, b in spans for w in _cut(a, b, a, window_m)]
    out += [w for a, b in gaps for w in _cut(a, b, origin_m, window_m)]
    return sorted(out)


def sd_per_window(
    chainage_m: np.ndarray,
    d1_m: np.ndarray,
    window_m: float = 200.0,
    windows: list[tuple[float, float]] | None = None,
) -> list[WindowSD]:
    """Population standard deviation (ddof 0) of ``d1_m`` over each window (EN 13848-6 uses
    fixed lengths; 200 m by the contract). ``windows``: the fixed grid of the line
    (:func:`window_grid`); without it, windows of ``window_m`` from the first chainage. A
    window holds its samples from its start up to (not including) the next window's start;
    it is reported when its samples cover at least half of it (assumed)."""
    x = np.asarray(chainage_m, dtype=float)
    y = np.asarray(d1_m, dtype=float)
    if windows is None:
        windows = window_grid([(float(x[0]), float(x[-1]))], window_m)
    dx = _median_step(x) if x.size > 1 else 0.0
    out: list[WindowSD] = []
    for i, (a, b) in enumerate(windows):
        closed = i == len(windows) - 1 or windows[i + 1][0] != b
        mask = (x >= a) & ((x <= b) if closed else (x < b))
        if not mask.any():
            continue
        xs = x[mask]
        if xs[-1] - xs[0] + dx < MIN_COVER * (b - a) - 1e-9:
            continue
        out.append(WindowSD(float(a), float(b), float(np.std(y[mask])), int(mask.sum())))
    return out


@dataclass(frozen=True)
class IsolatedDefect:
    """One stretch where |D1| reaches the threshold: its peak (mean-to-peak, m, signed:
    negative for a dip) at ``chainage_m`` and its extent ``from_m``..``to_m``."""

    chainage_m: float
    from_m: float
    to_m: float
    value_m: float

    @property
    def magnitude_m(self) -> float:
        return abs(self.value_m)


def isolated_defects(
    chainage_m: np.ndarray, d1_m: np.ndarray, threshold_m: float
) -> list[IsolatedDefect]:
    """Every run of consecutive samples with |D1| >= ``threshold_m`` (m), as one defect at its
    largest |D1|. The D1 signal has zero mean (the band-pass removes it), so its value is the
    mean-to-peak value of EN 13848-5; a run is split where D1 changes sign (a dip and the hump
    beside it are two defects)."""
    x = np.asarray(chainage_m, dtype=float)
    y = np.asarray(d1_m, dtype=float)
    if threshold_m <= 0:
        raise ValueError("threshold_m must be positive")
    over = np.abs(y) >= threshold_m
    sign = np.sign(y)
    # a new run starts where "over" switches on or the sign flips while over
    start = over & ~np.concatenate(([False], over[:-1] & (sign[:-1] == sign[1:])))
    ids = np.cumsum(start) * over
    out: list[IsolatedDefect] = []
    for k in range(1, int(ids.max(initial=0)) + 1):
        idx = np.flatnonzero(ids == k)
        peak = idx[np.argmax(np.abs(y[idx]))]
        out.append(
            IsolatedDefect(float(x[peak]), float(x[idx[0]]), float(x[idx[-1]]), float(y[peak]))
        )
    return out
