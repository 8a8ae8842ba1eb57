"""Wheel flat: a flat on one wheel's tread, met once per wheel revolution."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from ..fields import NonNegative, Positive, Strict
from .base import DefectKind, FloatArray, finite, non_negative, positive

# Rolled distance before the flat first meets the rail when first_impact_m is not given, m
# (chosen, assumed: the run has settled from its start by then).
DEFAULT_FIRST_IMPACT_M = 1.0


class WheelFlat(Strict):
    """A flat on one wheel's tread, met once per wheel revolution.

    ``rounded`` (worn, default): haversine of length L, depth L^2/(16 R) unless given;
    ``fresh``: the rim cut by a straight chord of length L, depth the sagitta (~L^2/(8 R)).
    """

    type: Literal["wheel_flat"]
    # le: assumed, above any vehicle's wheel count (the vehicle check names the real one)
    wheel: Annotated[int, Field(ge=1, le=1000)] = Field(
        title="Wheel", description="wheel number, 1 = leading wheel"
    )
    length_mm: Positive = Field(
        title="Length",
        description="flat length L along the tread, mm",
        # assumed (issue 8): longer wheel flats are exceptional; the dashboard warns above it
        json_schema_extra={"plausible_max": 100},
    )
    flat: Literal["rounded", "fresh"] = Field(
        "rounded",
        title="Flat",
        description="'rounded' (worn, haversine) or 'fresh' (straight chord)",
    )
    depth_mm: Positive | None = Field(
        None, title="Depth", description="depth, mm; rounded flat only; default L^2 / (16 R)"
    )
    first_impact_m: NonNegative | None = Field(
        None,
        title="First impact after",
        description="rolled distance before the flat first meets the rail, m; default 1 m",
    )

    @model_validator(mode="after")
    def _fresh_depth(self):
        if self.flat == "fresh" and self.depth_mm is not None:
            raise ValueError(
                "a fresh flat's depth follows from its length (the sagitta R - sqrt(R^2 - L^2/4)"
                "): give depth_mm only with flat = 'rounded'"
            )
        return self


def _check_flat(length_m: float, wheel_radius_m: float) -> tuple[float, float]:
    length = positive("length_m", length_m)
    radius = positive("wheel_radius_m", wheel_radius_m)
    if length >= 2.0 * radius:
        raise ValueError(
            f"wheel flat length_m ({length_m!r}) must be shorter than the wheel diameter "
            f"({2.0 * radius:g} m)"
        )
    return length, radius


def wheel_flat_depth_m(
    length_m: float, wheel_radius_m: float, flat: Literal["rounded", "fresh"] = "rounded"
) -> float:
    """Wheel-flat depth [m] from its length L [m] and the wheel radius R [m].

    ``"rounded"`` (worn) flat: ``L^2 / (16 R)`` (parameters.md, "Local defects"; the relation
    usually paired with the haversine flat). ``"fresh"`` flat: the sagitta of a straight chord
    of length L cut across the rim, ``R - sqrt(R^2 - L^2/4)``, which is ``L^2 / (8 R)`` to first
    order (plane geometry; parameters.md).
    """
    length, radius = _check_flat(length_m, wheel_radius_m)
    if flat == "rounded":
        return length**2 / (16.0 * radius)
    if flat == "fresh":
        return radius - math.sqrt(radius**2 - 0.25 * length**2)
    raise ValueError(f"wheel flat must be 'rounded' or 'fresh', got {flat!r}")


def wheel_flat_span_m(
    length_m: float, wheel_radius_m: float, flat: Literal["rounded", "fresh"] = "rounded"
) -> float:
    """Rolled distance [m] over which the flat is met: L for the rounded flat, the arc
    ``2 R asin(L / 2R)`` under the chord for the fresh one."""
    length, radius = _check_flat(length_m, wheel_radius_m)
    if flat == "fresh":
        return 2.0 * radius * math.asin(0.5 * length / radius)
    return length


def wheel_flat(
    rolled_distance_m: npt.ArrayLike,
    length_m: float,
    depth_m: float | None,
    wheel_radius_m: float,
    first_contact_m: float = 0.0,
    flat: Literal["rounded", "fresh"] = "rounded",
) -> FloatArray:
    """Wheel-flat profile [m] as a function of the wheel's rolled distance [m].

    ``s = (rolled - first_contact_m) mod (2 pi R)`` is the arc position from the flat's
    leading edge, which meets the rail after ``first_contact_m`` [m] of rolling and again
    every circumference.

    * ``"rounded"``: haversine ``(d/2)(1 - cos(2 pi s / L))`` for ``0 <= s < L``;
      ``depth_m=None`` uses ``L^2 / (16 R)``.
    * ``"fresh"``: the rim cut by a straight chord of length L. Over the arc under the chord
      (half angle ``a = asin(L / 2R)``, angle from the flat's middle ``phi = s/R - a``) the
      profile is the radial gap between circle and chord, ``R - R cos(a) / cos(phi)``, deepest
      (the sagitta ``R - sqrt(R^2 - L^2/4)``) in the middle and with a slope break at both
      edges. ``depth_m`` must then be None (the depth follows from L and R).
    """
    rolled = np.asarray(rolled_distance_m, dtype=float)
    length, radius = _check_flat(length_m, wheel_radius_m)
    circumference = 2.0 * math.pi * radius
    first = finite("first_contact_m", first_contact_m)
    s = np.mod(rolled - first, circumference)
    if flat == "fresh":
        if depth_m is not None:
            raise ValueError("a fresh flat's depth follows from its length: leave depth_m unset")
        half = math.asin(0.5 * length / radius)
        span = 2.0 * radius * half
        phi = np.clip(s / radius - half, -half, half)
        z = radius - radius * math.cos(half) / np.cos(phi)
        return np.where(s < span, np.maximum(z, 0.0), 0.0)
    if flat != "rounded":
        raise ValueError(f"wheel flat must be 'rounded' or 'fresh', got {flat!r}")
    depth = (
        wheel_flat_depth_m(length, radius) if depth_m is None else non_negative("depth_m", depth_m)
    )
    z = 0.5 * depth * (1.0 - np.cos(2.0 * math.pi * s / length))
    return np.where(s < length, z, 0.0)


def _check(d: WheelFlat, ctx, loc, errors) -> None:
    vehicle = ctx.vehicle
    if vehicle.kind == "moving_load":
        errors.add([*loc, "wheel"], "a moving load has no wheels to carry a flat")
    elif d.wheel > vehicle.n_wheels:
        errors.add(
            [*loc, "wheel"],
            f"wheel {d.wheel} does not exist: the vehicle has "
            f"{vehicle.n_wheels} wheels, numbered from 1",
        )
    else:
        radius = vehicle.wheel_radius_m[d.wheel - 1]
        if not np.isfinite(radius):
            errors.add([*loc, "wheel"], "the wheel's radius is needed (wheel_radius_m)")
        elif d.length_mm / 1e3 >= 2 * radius:
            errors.add([*loc, "length_mm"], "longer than the wheel's diameter")


def _wheel_profile(d: WheelFlat, x_wheels: np.ndarray, vehicle) -> tuple[int, FloatArray, dict]:
    w = d.wheel - 1
    radius = float(vehicle.wheel_radius_m[w])
    first = DEFAULT_FIRST_IMPACT_M if d.first_impact_m is None else d.first_impact_m
    depth = d.depth_mm / 1e3 if d.depth_mm is not None else None
    rolled = x_wheels[:, w] - x_wheels[0, w]
    z = wheel_flat(rolled, d.length_mm / 1e3, depth, radius, first, d.flat)
    used_depth = (
        depth if depth is not None else wheel_flat_depth_m(d.length_mm / 1e3, radius, d.flat)
    )
    report = {
        "type": "wheel_flat",
        "wheel": d.wheel,
        "flat": d.flat,
        "length_mm": d.length_mm,
        "depth_mm": used_depth * 1e3,
        "wheel_radius_m": radius,
        "circumference_m": 2 * np.pi * radius,
        "first_impact_position_m": float(x_wheels[0, w] + first),
    }
    return w, z, report


def _reached(report: dict, x_wheels: np.ndarray, tol_m: float) -> bool:
    """Reached once its wheel rolled the flat's whole chord past the first impact point."""
    x = np.asarray(x_wheels, dtype=float)[:, int(report["wheel"]) - 1]
    chord_m = float(report.get("length_mm") or 0.0) / 1e3
    first = float(report["first_impact_position_m"])
    return bool(x.max() >= first + chord_m - tol_m)


MAX_DRAWN_IMPACTS = 500  # impact markers drawn (assumed)


def _drawing(d: WheelFlat, report: dict, track) -> dict:
    """Where the flat meets the rail: once per revolution from the first impact, on the track."""
    first = float(report["first_impact_position_m"])
    step = float(report["circumference_m"])
    n = int(max(0, min(np.floor((track.x1_m - first) / step) + 1, MAX_DRAWN_IMPACTS)))
    xs = first + step * np.arange(n)
    return {
        "label": f"Wheel flat (wheel {report['wheel']})",
        "start_m": float(xs[0]) if n else None,
        "end_m": float(xs[-1]) if n else None,
        "markers": {
            "chainage_m": xs.round(4).tolist(),
            "value": [float(report["depth_mm"])] * n,
            "quantity": "wheel-flat impact (flat depth)",
            "unit": "mm",
        },
    }


KIND = DefectKind(
    model=WheelFlat,
    label="Wheel flat",
    check=_check,
    time_step_length=lambda d: (d.length_mm / 1e3, "wheel-flat length"),
    wheel_profile=_wheel_profile,
    reached=_reached,
    drawing=_drawing,
)
