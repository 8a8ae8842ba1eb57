"""Rail dip (dipped joint, weld dip): a V or cosine dip of the rail surface."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from ..fields import NonNegative, Positive, Strict
from .base import DefectKind, FloatArray, finite, non_negative, positive


class RailDip(Strict):
    """Dipped joint or weld dip: a V or cosine dip of the rail surface."""

    type: Literal["rail_dip"]
    position_m: NonNegative = Field(title="Position", description="centre of the dip (chainage), m")
    length_m: Positive = Field(
        title="Length", description="total length of the dip along the rail, m"
    )
    depth_mm: Positive = Field(
        title="Depth",
        description="depth at the centre, mm",
        # assumed (issue 8): a deeper dip is a broken rail rather than a dipped joint; the
        # dashboard warns above it (a typing slip?) and still accepts it
        json_schema_extra={"plausible_max": 5},
    )
    shape: Literal["v", "cosine"] = Field(
        "cosine",
        title="Shape",
        description="'v': linear flanks (dipped joint); 'cosine': smooth ends",
    )


def rail_dip(
    x_m: npt.ArrayLike,
    position_m: float,
    length_m: float,
    depth_m: float,
    shape: Literal["v", "cosine"] = "cosine",
) -> FloatArray:
    """Rail dip (dipped joint, weld dip) [m] centred at ``position_m`` [m].

    The dip spans ``length_m`` [m] in total and is ``depth_m`` [m] deep at its centre; zero
    outside. ``"v"``: linear flanks, ``d (1 - 2|s|/L)`` (the classic dipped joint);
    ``"cosine"``: ``(d/2)(1 + cos(2 pi s / L))``, smooth at the ends; ``s = x - position``.
    """
    x = np.asarray(x_m, dtype=float)
    pos = finite("position_m", position_m)
    length = positive("length_m", length_m)
    depth = non_negative("depth_m", depth_m)
    s = x - pos
    inside = np.abs(s) < 0.5 * length
    if shape == "v":
        z = depth * (1.0 - 2.0 * np.abs(s) / length)
    elif shape == "cosine":
        z = 0.5 * depth * (1.0 + np.cos(2.0 * math.pi * s / length))
    else:
        raise ValueError(f"rail dip shape must be 'v' or 'cosine', got {shape!r}")
    return np.where(inside, z, 0.0)


def _check(d: RailDip, ctx, loc, errors) -> None:
    x0, x1 = ctx.x0_m, ctx.x1_m
    if d.position_m - d.length_m / 2 < x0 or d.position_m + d.length_m / 2 > x1:
        errors.add(
            [*loc, "position_m"],
            f"the dip ({d.position_m} m +/- {d.length_m / 2} "
            f"m) lies outside the track ({x0:g} to {x1:g} m)",
        )


def _extent(report: dict) -> tuple[float, float]:
    half = float(report.get("length_m") or 0.0) / 2
    x = float(report["position_m"])
    return x - half, x + half


KIND = DefectKind(
    model=RailDip,
    label="Rail dip",
    check=_check,
    rail_profile=lambda d, grid: rail_dip(
        grid, d.position_m, d.length_m, d.depth_mm / 1e3, d.shape
    ),
    rail_grid_step_m=lambda d: d.length_m / 40,
    time_step_length=lambda d: (d.length_m, "rail dip length"),
    extent_m=_extent,
)
