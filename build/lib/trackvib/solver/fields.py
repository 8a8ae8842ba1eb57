"""Pydantic building blocks shared by the scenario and the defect models (no solver imports)."""

from __future__ import annotations

from typing import Annotated, Literal, get_args

from pydantic import BaseModel, ConfigDict, Field

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Strict(BaseModel):
    """Base: unknown keys are rejected, instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# The named choices of the track and vehicle parameters (GET /presets serves them as "choices").
BeamTheory = Literal["euler-bernoulli", "timoshenko"]
TreadProfile = Literal["conical", "worn"]
PARAMETER_CHOICES: dict[str, tuple[str, ...]] = {
    "beam": get_args(BeamTheory),
    "tread": get_args(TreadProfile),
}
