"""From a study's envelope answer to the (runs, sleepers) arrays the models take."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from trackvib.forecast.errors import ForecastError


def pressures_from_envelope(
    runs: Sequence[Mapping], quantity: str
) -> tuple[np.ndarray, np.ndarray]:
    """``(chainage_m, values (runs, sleepers))`` from GET /studies/{id}/envelope's ``runs``.

    ``runs``: ``[{"run": i, "chainage_m": [...], "values": [...]}]`` (any order, each run once,
    indices 0..n-1); every run is put on run 0's chainage by linear interpolation (None values,
    where a window did not cover, are interpolated from their neighbours). ``quantity`` names
    the envelope (``ballast_pressure_kPa`` / ``subgrade_pressure_kPa``) for the error's loc.
    """
    if not runs:
        raise ForecastError(
            [{"loc": [quantity], "msg": "the study has no envelope for this quantity"}]
        )
    by_run = {}
    for i, r in enumerate(runs):
        x = np.asarray(r.get("chainage_m", []), dtype=float)
        v = np.asarray([np.nan if a is None else a for a in r.get("values", [])], dtype=float)
        ok = np.isfinite(v)
        if x.shape != v.shape or ok.sum() < 2 or not np.all(np.diff(x) > 0):
            raise ForecastError(
                [{"loc": [quantity, i], "msg": "chainage_m must increase with one value each"}]
            )
        by_run[int(r.get("run", i))] = (x, x[ok], v[ok])
    if sorted(by_run) != list(range(len(by_run))):
        raise ForecastError(
            [{"loc": [quantity], "msg": "the runs must be numbered 0 to n-1, once each"}]
        )
    x0 = by_run[0][0]
    return x0, np.stack([np.interp(x0, by_run[k][1], by_run[k][2]) for k in range(len(by_run))])
