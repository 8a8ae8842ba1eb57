"""Local defects, one module per type; ``KINDS`` is the registry that drives the scenario's
defect union, the checks against the resolved model, the excitation and the API's list.

To add a defect type: write its module here (model, check, profile or track change, a
``KIND = DefectKind(...)``) and add it to ``KINDS`` below; see docs/architecture.md. What the
result page draws of it (``inputs.defects[i].drawing``) comes from ``drawing_for`` below.
"""

from __future__ import annotations

import re
from typing import Annotated, Union

import numpy as np
from pydantic import Field

from . import (
    corrugations,
    rail_dips,
    soft_spots,
    stiffness_transitions,
    voided_sleepers,
    wheel_flats,
)
from .base import DefectKind, DrawTrack, TrackContext, decimate
from .corrugations import Corrugation, corrugation
from .rail_dips import RailDip, rail_dip
from .soft_spots import SoftSpot
from .stiffness_transitions import StiffnessTransition, transition_factor
from .voided_sleepers import VoidedSleeper
from .wheel_flats import WheelFlat, wheel_flat, wheel_flat_depth_m, wheel_flat_span_m

# The registry, in the order the scenario's union lists them.
KINDS: tuple[DefectKind, ...] = (
    rail_dips.KIND,
    wheel_flats.KIND,
    corrugations.KIND,
    voided_sleepers.KIND,
    soft_spots.KIND,
    stiffness_transitions.KIND,
)
BY_TYPE: dict[str, DefectKind] = {k.type: k for k in KINDS}
BY_MODEL: dict[type, DefectKind] = {k.model: k for k in KINDS}

# The scenario's ``defects`` items: a union discriminated by ``type``.
Defect = Annotated[Union[tuple(k.model for k in KINDS)], Field(discriminator="type")]  # noqa: UP007


def kind_of(defect) -> DefectKind:
    """The DefectKind of a defect model instance."""
    return BY_MODEL[type(defect)]


def check_defects(defects, ctx: TrackContext, errors) -> None:
    """Every defect's check against the resolved model, ``loc = ["defects", i, ...]``."""
    for i, d in enumerate(defects):
        kind_of(d).check(d, ctx, ["defects", i], errors)


def describe() -> list[dict]:
    """The defect types for the API: type, label, description and the model's JSON schema."""
    return [
        {
            "type": k.type,
            "label": k.label,
            "description": k.description,
            "schema": k.model.model_json_schema(),
        }
        for k in KINDS
    ]


MAX_DRAWN_POINTS = 2000  # points of one drawn profile (assumed: enough for a plot)
_FINE_POINTS = 200_000  # the fine sampling decimated to it, per defect (assumed)
_UNIT = re.compile(r"^(?P<name>.+?)_(?P<unit>m|mm|kN|kmh|s|Hz)$")


def _fmt(v) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def summary(report: dict) -> str:
    """The report in words, field by field: ``position 50 m, depth 1 mm, shape cosine``; a
    name ending in a unit (``_m``, ``_mm``, ...) shows the unit after the value."""
    parts = []
    for key, v in report.items():
        if key in ("type", "drawing", "reached") or v is None or isinstance(v, (list, dict)):
            continue
        m = _UNIT.match(key)
        name, unit = (m["name"], " " + m["unit"]) if m else (key, "")
        parts.append(f"{name.replace('_', ' ')} {_fmt(v)}{unit}")
    return ", ".join(parts)


def _rail_profile_drawing(d, kind: DefectKind, start_m: float, end_m: float) -> dict:
    """The defect's own rail profile sampled over its extent, in mm (down +)."""
    step = kind.rail_grid_step_m(d) if kind.rail_grid_step_m else (end_m - start_m) / 200
    n = int(min(max(np.ceil((end_m - start_m) / max(step, 1e-9) - 1e-6) + 1, 2), _FINE_POINTS))
    x = np.linspace(start_m, end_m, n)
    x, z = decimate(x, kind.rail_profile(d, x), MAX_DRAWN_POINTS)
    return {
        "chainage_m": x.round(6).tolist(),
        "value": (z * 1e3).round(6).tolist(),
        "quantity": "rail-top dip",
        "unit": "mm",
    }


def _factor_drawing(d, kind: DefectKind, start_m: float, end_m: float, track: DrawTrack) -> dict:
    """The support-stiffness factor at the sleepers over the defect's extent (1 = nominal)."""
    x = track.sleepers_x_m
    f = kind.support_factor(d, x)
    inside = (x >= start_m) & (x <= end_m)
    return {
        "chainage_m": x[inside].round(4).tolist(),
        "value": f[inside].round(6).tolist(),
        "quantity": "support stiffness factor",
        "unit": "1",
    }


def drawing_for(d, kind: DefectKind, report: dict, track: DrawTrack) -> dict:
    """What the result page draws of one defect, whatever its type (the result contract in
    docs/architecture.md): ``label``, ``summary`` (the report in words), ``start_m``/``end_m``
    (its extent on the track, None if unknown), ``profile`` (a sampled curve:
    ``chainage_m``, ``value``, ``quantity``, ``unit``) and ``markers`` (points: ``chainage_m``,
    ``value``, ``quantity``, ``unit``), each None when it has none. A kind's own ``drawing``
    hook gives the parts it knows (``profile``, ``markers``, extent); the rest is derived here
    from its hooks: a rail profile, a sleeper void (a marker at the sleeper) or a support
    factor."""
    extent = kind.extent_m(report) if kind.extent_m else None
    out: dict = {
        "label": kind.label,
        "summary": summary(report),
        "start_m": None if extent is None else float(extent[0]),
        "end_m": None if extent is None else float(extent[1]),
        "profile": None,
        "markers": None,
    }
    if kind.drawing is not None:
        out |= kind.drawing(d, report, track)
    elif extent is not None and kind.rail_profile is not None:
        out["profile"] = _rail_profile_drawing(d, kind, *extent)
    elif kind.sleeper_void is not None:
        x = float(report["position_m"]) if extent is None else float(extent[0])
        gap = report.get("gap_mm")
        out["markers"] = {
            "chainage_m": [x],
            "value": [gap if gap is not None else 0.0],
            "quantity": "void gap",
            "unit": "mm",
        }
    elif extent is not None and kind.support_factor is not None:
        out["profile"] = _factor_drawing(d, kind, *extent, track)
    return out


__all__ = [
    "BY_TYPE",
    "KINDS",
    "Corrugation",
    "Defect",
    "DefectKind",
    "DrawTrack",
    "RailDip",
    "SoftSpot",
    "StiffnessTransition",
    "TrackContext",
    "VoidedSleeper",
    "WheelFlat",
    "check_defects",
    "corrugation",
    "describe",
    "drawing_for",
    "kind_of",
    "rail_dip",
    "summary",
    "transition_factor",
    "wheel_flat",
    "wheel_flat_depth_m",
    "wheel_flat_span_m",
]
