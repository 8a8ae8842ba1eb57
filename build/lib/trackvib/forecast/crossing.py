"""When a growing quantity first reaches a limit: linear interpolation on a time grid."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def crossing_time(t, values, limit: float | None) -> float | None:
    """First time at which ``values`` reaches ``limit``, linearly interpolated between samples.

    ``t`` increasing; ``t[0]`` if already reached at the start; None if never reached within
    ``t`` or ``limit`` is None.
    """
    if limit is None:
        return None
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    hit = np.flatnonzero(v >= limit)
    if hit.size == 0:
        return None
    i = int(hit[0])
    if i == 0:
        return float(t[0])
    v0, v1 = v[i - 1], v[i]
    return float(t[i - 1] + (limit - v0) / (v1 - v0) * (t[i] - t[i - 1]))


def years_to_levels(t, values, limits: Mapping[str, float | None]) -> dict[str, float | None]:
    """``{level: crossing_time}`` for each level of ``limits`` (ordered as given)."""
    return {level: crossing_time(t, values, lim) for level, lim in limits.items()}


def level_fields(years_to: Mapping[str, float | None]) -> dict[str, float | None]:
    """``{"years_to_<level>": value}``: the output field names (years_to_alert, ...)."""
    return {
        f"years_to_{level}": (None if v is None else round(v, 4)) for level, v in years_to.items()
    }
