"""Soft spot: ballast and subgrade stiffness multiplied by a factor over a stretch."""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator

from ..fields import NonNegative, Positive, Strict
from .base import DefectKind, check_stretch, stretch_extent


class SoftSpot(Strict):
    """Weak support: ballast and subgrade stiffness multiplied by a factor over a stretch."""

    type: Literal["soft_spot"]
    start_m: NonNegative = Field(
        title="Start", description="start of the weak stretch (chainage), m"
    )
    end_m: Positive = Field(title="End", description="end of the weak stretch (chainage), m")
    stiffness_factor: Annotated[float, Field(gt=0, le=10)] = Field(
        0.5,
        title="Stiffness factor",
        description="multiplies the ballast and subgrade stiffness there, -",
    )

    @model_validator(mode="after")
    def _order(self):
        if not self.end_m > self.start_m:
            raise ValueError("end_m must be greater than start_m")
        return self


def _factor(d: SoftSpot, sleepers_x: np.ndarray) -> np.ndarray:
    inside = (sleepers_x >= d.start_m) & (sleepers_x < d.end_m)
    return np.where(inside, d.stiffness_factor, 1.0)


KIND = DefectKind(
    model=SoftSpot,
    label="Soft spot",
    check=check_stretch,
    support_factor=_factor,
    extent_m=stretch_extent,
)
