"""Shared builders for the physics tests: each returns plain scenario dicts."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from trackvib.solver.engine import Excitation, build_model, initial_state
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import load_scenario
from trackvib.solver.simulate import build_excitation

G = 9.81


def winkler_track(
    EI: float,
    mass_kg_per_m: float,
    seat_stiffness_N_per_m: float,
    spacing_m: float,
    elements_per_bay: int = 4,
    damped: bool = False,
    sleeper_mass_kg: float = 1.0,
    pad_stiffness_N_per_m: float = 1e9,
) -> dict:
    """A rail on discrete springs of a given series seat stiffness, over rigid ground.

    The pad and ballast springs are chosen so that their series stiffness is exactly
    ``seat_stiffness_N_per_m``; without damping unless asked.
    """
    k_ballast = 1.0 / (1.0 / seat_stiffness_N_per_m - 1.0 / pad_stiffness_N_per_m)
    E = 210e9
    c = 1e3 if damped else 0.0
    return {
        "rail": {
            "E_Pa": E,
            "I_m4": EI / E,
            "area_m2": 7.7e-3,
            "mass_kg_per_m": mass_kg_per_m,
            "beam": "euler-bernoulli",
            "elements_per_bay": elements_per_bay,
            "damping_ratio": 0.01 if damped else 0.0,
            "damping_frequencies_Hz": [20, 2000],
        },
        "pad": {"stiffness_N_per_m": pad_stiffness_N_per_m, "damping_Ns_per_m": c},
        "sleeper": {
            "mass_kg": sleeper_mass_kg,
            "spacing_m": spacing_m,
            "effective_length_m": 0.95,
            "width_m": 0.26,
        },
        "ballast": {
            "mass_kg": 0.0,
            "stiffness_N_per_m": k_ballast,
            "damping_Ns_per_m": c,
            "shear_stiffness_N_per_m": 0.0,
            "shear_damping_Ns_per_m": 0.0,
            "depth_m": 0.3,
            "stress_angle_deg": 35.0,
        },
        "subgrade": {"rigid": True},
    }


def undamped(track_preset_params: dict) -> dict:
    """A copy of full track parameters with every damper and the rail damping removed."""
    t = copy.deepcopy(track_preset_params)
    t["rail"]["damping_ratio"] = 0.0
    t["pad"]["damping_Ns_per_m"] = 0.0
    t["ballast"]["damping_Ns_per_m"] = 0.0
    t["ballast"]["shear_damping_Ns_per_m"] = 0.0
    if not t["subgrade"].get("rigid"):
        t["subgrade"]["damping_Ns_per_m"] = 0.0
    return t


def winkler_beta(k_N_per_m2: float, EI: float) -> float:
    """beta = (k / 4EI)^(1/4), 1/m."""
    return (k_N_per_m2 / (4 * EI)) ** 0.25


def zimmermann_deflection(x: np.ndarray, P: float, k: float, EI: float) -> np.ndarray:
    """w(x) = (P beta / 2k) e^(-beta|x|)(cos beta|x| + sin beta|x|), m."""
    b = winkler_beta(k, EI)
    ax = np.abs(x) * b
    return P * b / (2 * k) * np.exp(-ax) * (np.cos(ax) + np.sin(ax))


def model_and_state(scenario: dict):
    """Assembled model and initial state of a scenario (no time stepping)."""
    res = resolve(load_scenario(scenario))
    exc: Excitation = build_excitation(res)
    model = build_model(res, exc)
    return res, model, initial_state(model)


def hertz_constant_zhai(radius_m: float) -> float:
    """C_H = G^-1.5 with Zhai's G = 4.57e-8 R^-0.149 (written out here, not imported)."""
    return (4.57e-8 * radius_m ** (-0.149)) ** -1.5


def wait_for(
    what: str, predicate: Callable[[], Any], timeout: float = 120.0, interval: float = 0.1
) -> Any:
    """Poll until predicate() is truthy; fail (not hang) after a generous timeout."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(interval)


def coverage_repro(prefix: str = "") -> dict:
    """Issue 8's first-use scenario: 150 m, S1 0-60, S2 60-140, S9 140-150 (very soft ballast,
    a 3 mm dip at 145 m), a coach at 120 km/h for 2 s; the wheels never reach S9. Section ids
    carry ``prefix`` so that suites sharing a database keep their sections apart."""
    return {
        "vehicle": "manchester-coach",
        "track": "zhai-2004",
        "track_length_m": 150,
        "speed_kmh": 120,
        "duration_s": 2,
        "sections": [
            {"id": f"{prefix}S1", "start_m": 0, "end_m": 60},
            {"id": f"{prefix}S2", "start_m": 60, "end_m": 140},
            {
                "id": f"{prefix}S9",
                "label": "very soft",
                "start_m": 140,
                "end_m": 150,
                "track": {"ballast": {"stiffness_N_per_m": 2e6}},
            },
        ],
        "defects": [{"type": "rail_dip", "position_m": 145, "length_m": 1.0, "depth_mm": 3}],
    }


_OPENAPI: list[dict[str, Any]] = []  # the document the first app of this process built


def share_openapi(app) -> None:
    """Let ``app`` serve (a copy of) the OpenAPI document the first app of this test process
    built, instead of building its own: FastAPI and pydantic walk every route and model for it,
    ~1.5 s of CPU per app. Sound because the document depends on the code alone: the routes
    are the module-level routers of ``api/router.py`` and no setting changes a route or a
    model (compared for the settings the tests vary on 2026-12-21: body limits, allowed hosts,
    CORS origins, auth off). The app still serves it through its own /openapi.json route."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            if not _OPENAPI:
                _OPENAPI.append(copy.deepcopy(build()))
            app.openapi_schema = copy.deepcopy(_OPENAPI[0])
        return app.openapi_schema

    app.openapi = openapi
