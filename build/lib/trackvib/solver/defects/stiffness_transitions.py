"""Stiffness transition: support stiffness ramped from one factor to another (bridge approach)."""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field

from ..fields import NonNegative, Strict
from .base import DefectKind, FloatArray, finite, non_negative, positive

Factor = Annotated[float, Field(gt=0, le=20)]


class StiffnessTransition(Strict):
    """Support stiffness ramped from one factor to another (bridge or slab approach)."""

    type: Literal["stiffness_transition"]
    start_m: NonNegative = Field(title="Start", description="start of the ramp (chainage), m")
    length_m: NonNegative = Field(
        title="Ramp length", description="length of the ramp, m; 0 is a step"
    )
    factor_start: Factor = Field(
        1.0, title="Factor before", description="support-stiffness multiplier before the ramp, -"
    )
    factor_end: Factor = Field(
        title="Factor after", description="support-stiffness multiplier after the ramp, -"
    )
    shape: Literal["linear", "cosine"] = Field(
        "linear", title="Shape", description="'linear' or raised-'cosine' ramp"
    )


def transition_factor(
    x_m: npt.ArrayLike,
    start_m: float,
    length_m: float,
    factor_start: float,
    factor_end: float,
    shape: Literal["linear", "cosine"] = "linear",
) -> FloatArray:
    """Stiffness multiplier [-] ramping from ``factor_start`` to ``factor_end`` (bridge approach).

    ``factor_start`` for ``x <= start_m``, ``factor_end`` for ``x >= start_m + length_m``
    [m], in between a linear or raised-cosine ramp; ``length_m = 0`` is a step at
    ``start_m``. Factors must be > 0 (they multiply a support stiffness).
    """
    x = np.asarray(x_m, dtype=float)
    start = finite("start_m", start_m)
    length = non_negative("length_m", length_m)
    f0 = positive("factor_start", factor_start)
    f1 = positive("factor_end", factor_end)
    if shape not in ("linear", "cosine"):
        raise ValueError(f"transition shape must be 'linear' or 'cosine', got {shape!r}")
    if length == 0:
        t = (x >= start).astype(float)
    else:
        t = np.clip((x - start) / length, 0.0, 1.0)
        if shape == "cosine":
            t = 0.5 * (1.0 - np.cos(math.pi * t))
    return f0 + (f1 - f0) * t


def _check(d: StiffnessTransition, ctx, loc, errors) -> None:
    x0, x1 = ctx.x0_m, ctx.x1_m
    if d.start_m < x0 or d.start_m + d.length_m > x1:
        errors.add(
            [*loc, "start_m"],
            f"the transition ({d.start_m} to {d.start_m + d.length_m} m) is outside "
            f"the track ({x0:g} to {x1:g} m)",
        )


def _extent(report: dict) -> tuple[float, float]:
    a = float(report["start_m"])
    return a, a + float(report["length_m"])


KIND = DefectKind(
    model=StiffnessTransition,
    label="Stiffness transition",
    check=_check,
    support_factor=lambda d, sleepers_x: transition_factor(
        sleepers_x, d.start_m, d.length_m, d.factor_start, d.factor_end, d.shape
    ),
    extent_m=_extent,
)
