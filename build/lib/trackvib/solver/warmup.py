"""Compile (or load) the numba kernels once, so no real run pays for it.

The kernels are cached on disk (``numba.njit(cache=True)``, in ``__pycache__`` next to the
sources): ``trackvib warmup`` at install time fills that cache; each worker process also calls
``warm_up`` before it takes work, which then only loads the cache (~0.2 s)."""

from __future__ import annotations

import time

WARM_UP_SCENARIO = {
    "vehicle": {
        "type": "single_wheel",
        "mass_kg": 900.0,
        "static_load_kN": 50.0,
        "wheel_radius_m": 0.46,
    },
    "track": "zhai-2004",
    "track_length_m": 12.0,
    "speed_kmh": 10.0,
    "duration_s": 0.002,
    "time_step_s": 2.5e-4,
}


def warm_up() -> float:
    """Run a tiny scenario through every kernel; returns its wall time, s."""
    from .simulate import simulate

    t0 = time.perf_counter()
    simulate(WARM_UP_SCENARIO)
    return time.perf_counter() - t0
