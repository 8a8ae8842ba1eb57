"""Voided (hanging) sleeper: a gap to the ballast that closes only under load."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..fields import NonNegative, Strict
from .base import DefectKind


class VoidedSleeper(Strict):
    """A hanging sleeper: a gap to the ballast that closes only under load."""

    type: Literal["voided_sleeper"]
    # le: assumed, above the sleepers of the longest track (5000 m at a spacing over 0.2 m: 25 000)
    sleeper: Annotated[int, Field(ge=1, le=100_000)] | None = Field(
        None, title="Sleeper", description="sleeper number, 1 = first sleeper from x = 0"
    )
    position_m: NonNegative | None = Field(
        None, title="Position", description="or: the sleeper nearest to this chainage, m"
    )
    gap_mm: NonNegative = Field(title="Gap", description="gap between sleeper and ballast, mm")

    @model_validator(mode="after")
    def _where(self):
        if (self.sleeper is None) == (self.position_m is None):
            raise ValueError("give exactly one of sleeper or position_m")
        return self


def _check(d: VoidedSleeper, ctx, loc, errors) -> None:
    x0, x1 = ctx.x0_m, ctx.x1_m
    if d.position_m is not None and not x0 <= d.position_m <= x1:
        errors.add(
            [*loc, "position_m"],
            f"{d.position_m} m is outside the track ({x0:g} to {x1:g} m)",
        )
    if d.sleeper is not None and d.sleeper > ctx.n_sleepers:
        errors.add(
            [*loc, "sleeper"],
            f"sleeper {d.sleeper} does not exist: the track has "
            f"{ctx.n_sleepers} sleepers, numbered from 1",
        )


def _sleeper_void(d: VoidedSleeper, sleepers_x: np.ndarray) -> tuple[int, float, dict]:
    k = (
        d.sleeper - 1
        if d.sleeper is not None
        else int(np.argmin(np.abs(sleepers_x - d.position_m)))
    )
    report = {
        "type": "voided_sleeper",
        "sleeper": k + 1,
        "position_m": float(sleepers_x[k]),
        "gap_mm": d.gap_mm,
    }
    return k, d.gap_mm / 1e3, report


def _extent(report: dict) -> tuple[float, float]:
    x = float(report["position_m"])
    return x, x


KIND = DefectKind(
    model=VoidedSleeper,
    label="Voided sleeper",
    check=_check,
    sleeper_void=_sleeper_void,
    extent_m=_extent,
)
