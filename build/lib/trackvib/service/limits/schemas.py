"""Pydantic models of the limit sets, quantities and outputs routes."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    create_model,
    model_validator,
)

from trackvib.service.limits.checks import (
    APPLIES_TO,
    DEFAULT_EXCEEDANCE_PROBABILITY,
    LEVELS,
    MODES,
    QUANTITIES,
    rule_problems,
)
from trackvib.solver.outputs import EXTREMES

AlertLevel = Literal[LEVELS]  # type: ignore[valid-type]  # defined in checks


# ---- limit sets --------------------------------------------------------------------------


class SpeedCap(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    up_to_kmh: float | None = Field(None, ge=0, allow_inf_nan=False)
    cap_kN: float = Field(..., gt=0, allow_inf_nan=False)


class QuantityLimit(BaseModel):
    """Three levels for one quantity. ``mode`` says how the level numbers are read:
    ``fixed`` - values in the quantity's unit; ``en14363`` (peak wheel-rail force only) - factors
    of Q_lim = min(base_kN + Q0, speed cap); ``fraction_of_static`` (minimum wheel-rail force
    only) - fractions of the static wheel load Q0. A level set to null is not checked."""

    model_config = ConfigDict(extra="forbid", strict=True)
    mode: Literal[MODES] = "fixed"  # type: ignore[valid-type]
    alert: float | None = Field(None, allow_inf_nan=False)
    intervention: float | None = Field(None, allow_inf_nan=False)
    immediate_action: float | None = Field(None, allow_inf_nan=False)
    base_kN: float = Field(90.0, ge=0, allow_inf_nan=False)
    speed_caps_kN: list[SpeedCap] = Field(default_factory=list, max_length=20)
    contact_loss_level: AlertLevel | None = "immediate_action"
    enabled: bool = True
    source: str = Field("", max_length=2000)
    recalled: bool = False
    note: str = Field("", max_length=2000)
    defined_in: Literal["in"] | None = Field(
        None,
        description="Unit the source defines the levels in when it is not the quantity's: the "
        "levels are stored in the quantity's unit (SI), converted exactly (1 in = 25.4 mm); "
        "the dashboard shows the source unit beside them",
    )


class QuantityOut(BaseModel):
    name: str = Field(..., description="Key in a limit set's quantities")
    label: str
    unit: str
    direction: Literal["above", "below"] = Field(
        ..., description="above: worse when larger; below: worse when smaller"
    )
    source: str = Field(..., description="Key of the value in each result section")
    modes: list[Literal[MODES]]  # type: ignore[valid-type]
    contact_loss: bool = Field(False, description="A section's contact loss raises the level")
    applies_to: Literal[APPLIES_TO] = Field(  # type: ignore[valid-type]
        "response",
        description="response: checked on a job's result sections; geometry: checked on a "
        "line's geometry recording (source is then the key in each quality section)",
    )
    envelope: str | None = Field(
        None,
        description="Key of the result's per-sleeper envelope this quantity is read from "
        "(GET /jobs/{id}/envelopes); null: none (geometry)",
    )
    channel: str | None = Field(
        None,
        description="History quantity its limits are drawn on (channels <channel>.<object>, "
        "GET /jobs/{id}/histories); null: the run records no history of it, or geometry",
    )


class OutputOut(BaseModel):
    """One solver output per section (GET /api/v1/outputs; solver/outputs.py)."""

    key: str | None = Field(..., description="Key in each result section; null: envelope only")
    unit: str
    envelope: str | None = Field(..., description="Key of its per-sleeper envelope; null: none")
    extreme: Literal[EXTREMES]  # type: ignore[valid-type]
    label: str
    channel: str | None = Field(..., description="History quantity it is the extreme of")
    at: str | None = Field(..., description="Section key of the chainage where it was reached")
    summary: bool = Field(..., description="Also reported over the whole run in the summary")


class OutputsOut(BaseModel):
    items: list[OutputOut]


class QuantitiesOut(BaseModel):
    items: list[QuantityOut]
    levels: list[AlertLevel] = Field(..., description="Level names, mildest first")


def _check_rules(self: BaseModel) -> BaseModel:
    for name in QUANTITIES:
        q: QuantityLimit | None = getattr(self, name)
        if q is not None:
            problems = rule_problems(name, q.model_dump())
            if problems:
                raise ValueError(problems[0])
    return self


# one optional field per registered quantity: the registry in checks.py is the only list
LimitQuantities: type[BaseModel] = create_model(
    "LimitQuantities",
    __config__=ConfigDict(extra="forbid", strict=True),
    __doc__="Rules per threshold quantity (GET /api/v1/quantities lists them); a quantity "
    "left out or null is not checked.",
    __validators__={"_consistent": model_validator(mode="after")(_check_rules)},
    **{
        name: (
            QuantityLimit | None,
            Field(None, description=f"{spec.label}, {spec.unit} (compared {spec.direction})"),
        )
        for name, spec in QUANTITIES.items()
    },
)


LIMIT_SET_EXAMPLE = {
    "name": "strict-soft-spots",
    "description": "Tighter limits for a weak embankment",
    "sources": ["site engineer, 2026"],
    "quantities": {
        "rail_deflection_mm": {
            "mode": "fixed",
            "alert": 1.0,
            "intervention": 2.0,
            "immediate_action": 3.0,
        },
        "wheel_rail_force_kN": {
            "mode": "fixed",
            "alert": 110,
            "intervention": 130,
            "immediate_action": 150,
        },
    },
}

# the quantities of the default set the example leaves out, on purpose
LIMIT_SET_EXAMPLE["allow_missing"] = [
    n for n in QUANTITIES if n not in LIMIT_SET_EXAMPLE["quantities"]
]

NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,99}$"


class LimitSetIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid", strict=True, json_schema_extra={"examples": [LIMIT_SET_EXAMPLE]}
    )
    name: str = Field(..., pattern=NAME_PATTERN)
    description: str = Field("", max_length=4000)
    sources: list[str] = Field(default_factory=list, max_length=50)
    quantities: LimitQuantities
    exceedance_probability: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="a probabilistic study raises a level where the share of samples "
        "reaching it (p_exceed) is at or above this; default 0.05 (assumed)",
    )
    allow_missing: list[str] = Field(
        default_factory=list,
        max_length=50,
        description="Quantities of the default set this set leaves out on purpose: a set "
        "with no quantities, or one that drops a quantity the default set has, is refused "
        "unless this lists exactly those",
    )


class LimitSetUpdate(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{k: v for k, v in LIMIT_SET_EXAMPLE.items() if k != "name"}]
        },
    )
    description: str = Field("", max_length=4000)
    sources: list[str] = Field(default_factory=list, max_length=50)
    quantities: LimitQuantities
    exceedance_probability: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="a probabilistic study raises a level where the share of samples "
        "reaching it (p_exceed) is at or above this; default 0.05 (assumed)",
    )
    allow_missing: list[str] = Field(
        default_factory=list,
        max_length=50,
        description="Quantities of the default set this set leaves out on purpose: a set "
        "with no quantities, or one that drops a quantity the default set has, is refused "
        "unless this lists exactly those",
    )


class _ExceedanceOut(BaseModel):
    """The exceedance_probability as served: the set's own, or the assumed default."""

    model_config = ConfigDict(from_attributes=True)

    exceedance_probability: float = Field(
        ..., description="p_exceed at or above which a probabilistic study raises a level"
    )
    exceedance_probability_assumed: bool = Field(
        ..., description="true: the set names none and the default 0.05 (assumed) applies"
    )

    @model_validator(mode="before")
    @classmethod
    def _default_probability(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            data = {k: getattr(data, k) for k in cls.model_fields if hasattr(data, k)}
        data = dict(data)
        value = data.get("exceedance_probability")
        data["exceedance_probability"] = DEFAULT_EXCEEDANCE_PROBABILITY if value is None else value
        data["exceedance_probability_assumed"] = value is None
        return data


class LimitSetOut(_ExceedanceOut):
    name: str
    description: str
    sources: list[str]
    quantities: dict[str, Any]
    is_default: bool
    version: int = Field(..., description="1 for a new set, +1 per replace")
    created_at: datetime
    updated_at: datetime


class LimitSetVersionOut(_ExceedanceOut):
    version: int
    at: datetime
    user: str | None = Field(..., description="Who saved this version")
    description: str
    sources: list[str]
    quantities: dict[str, Any]


class LimitSetVersionsOut(BaseModel):
    items: list[LimitSetVersionOut] = Field(..., description="Newest first")
