"""Two recordings of a line compared (issue 18 item 19): what changed between them.

Each recording's longitudinal level (the ``longitudinal_level_mm`` column) is D1-filtered
over its own samples (``trackvib.geometry.d1_filter``, the one filter of the quality), then
read linearly onto a common chainage grid over the overlap of the two: from the later start,
every ``grid_step_m`` (the coarser of the two sample intervals, assumed) up to the earlier end.
The difference is b - a on that grid (mm). The SD per window is ``sd_per_window`` (the quality's
function) of both D1 traces on that grid, on the line's fixed windows (``window_grid`` of the
line's sections, as the quality uses), so both get the same windows.

For display a long comparison is thinned (``max_points``): the grid is cut into buckets of
``display_step_m`` and each bucket keeps the samples where any of the three traces reaches
its minimum or maximum, so every peak survives; the largest difference is taken on the full
grid.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from trackvib.geometry import (
    D1_MAX_WAVELENGTH_M,
    Profile,
    d1_filter,
    sd_per_window,
    window_grid,
)
from trackvib.service.recordings.store import WINDOW_M

MIN_OVERLAP_M = 2 * D1_MAX_WAVELENGTH_M  # assumed: as a recording's own shortest length
MAX_POINTS = 12_000  # assumed: points per trace sent for display (a 3 km grid at 0.25 m)
KEEP_PER_BUCKET = 6  # min and max of each of the three traces


class CompareError(ValueError):
    """The two recordings cannot be compared: ``param`` is the query parameter at fault."""

    def __init__(self, param: str, msg: str):
        super().__init__(msg)
        self.param = param
        self.msg = msg


def overlap(a: Profile, b: Profile) -> tuple[float, float]:
    """The stretch both recordings cover (m); CompareError when it is shorter than
    MIN_OVERLAP_M."""
    lo = max(float(a.chainage_m[0]), float(b.chainage_m[0]))
    hi = min(float(a.chainage_m[-1]), float(b.chainage_m[-1]))
    if hi - lo < MIN_OVERLAP_M:
        got = f"they share {hi - lo:.1f} m" if hi > lo else "they do not overlap"
        raise CompareError(
            "b",
            f"the two recordings must overlap by at least {MIN_OVERLAP_M:g} m (two of the "
            f"longest D1 wavelengths): {got}",
        )
    return lo, hi


def thin_indices(traces: list[np.ndarray], max_points: int) -> tuple[np.ndarray, int]:
    """Indices of the grid to draw (sorted) and the bucket size in samples (1: all kept)."""
    n = traces[0].size
    if n <= max_points:
        return np.arange(n), 1
    # at most KEEP_PER_BUCKET per bucket, plus the two ends, within max_points
    bucket = math.ceil(n * KEEP_PER_BUCKET / (max_points - 2 * KEEP_PER_BUCKET - 2))
    keep = [np.array([0, n - 1])]
    for y in traces:
        m = (n // bucket) * bucket
        blocks = y[:m].reshape(-1, bucket)
        base = np.arange(blocks.shape[0]) * bucket
        keep += [base + blocks.argmin(axis=1), base + blocks.argmax(axis=1)]
        if m < n:
            tail = y[m:]
            keep += [np.array([m + tail.argmin(), m + tail.argmax()])]
    idx = np.unique(np.concatenate(keep))
    return idx, bucket


def _mm(values: np.ndarray) -> list[float]:
    return [round(float(v), 4) for v in values]


def compare(
    a: Profile,
    b: Profile,
    sections: list[dict[str, Any]],
    window_m: float = WINDOW_M,
    max_points: int = MAX_POINTS,
) -> dict[str, Any]:
    """The comparison of recording ``b`` with recording ``a`` (module text) on the SD windows
    of the line's ``sections`` (``start_m``, ``end_m``); chainages in m, levels in mm."""
    lo, hi = overlap(a, b)
    step = max(a.sample_interval_m, b.sample_interval_m)
    n = math.floor((hi - lo) / step + 1e-9) + 1
    x = lo + step * np.arange(n)
    d1 = []
    for p in (a, b):
        y_m = d1_filter(p.chainage_m, p.longitudinal_level_mm / 1000.0)
        d1.append(np.interp(x, p.chainage_m, y_m))  # m
    da, db = d1
    diff = db - da
    k = int(np.argmax(np.abs(diff)))
    grid = window_grid(
        [(float(s["start_m"]), float(s["end_m"])) for s in sections],
        window_m,
        data_from_m=lo,
        data_to_m=hi,
    )
    wa = sd_per_window(x, da, windows=grid)
    wb = sd_per_window(x, db, windows=grid)
    sd = [
        {
            "from_m": u.from_m,
            "to_m": u.to_m,
            "sd_a_mm": round(u.sd_m * 1000.0, 4),
            "sd_b_mm": round(v.sd_m * 1000.0, 4),
            "difference_mm": round((v.sd_m - u.sd_m) * 1000.0, 4),
        }
        for u, v in zip(wa, wb, strict=True)
    ]
    idx, bucket = thin_indices([da, db, diff], max_points)
    return {
        "from_m": lo,
        "to_m": hi,
        "grid_step_m": step,
        "display_step_m": step * bucket,
        "decimation": None
        if bucket == 1
        else f"min and max of each trace per {step * bucket:g} m bucket "
        f"({idx.size} of {n} grid points)",
        "chainage_m": [round(float(v), 6) for v in x[idx]],
        "d1_a_mm": _mm(da[idx] * 1000.0),
        "d1_b_mm": _mm(db[idx] * 1000.0),
        "difference_mm": _mm(diff[idx] * 1000.0),
        "largest_difference": {
            "chainage_m": round(float(x[k]), 6),
            "difference_mm": round(float(diff[k]) * 1000.0, 4),
        },
        "window_m": window_m,
        "sd": sd,
        "filter": "EN 13848-1 D1 band 3-25 m (trackvib.geometry.d1_filter) of each recording's "
        "left longitudinal level over its own samples, read linearly onto the common grid",
    }
