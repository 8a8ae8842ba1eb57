"""Request and response models of the forecast routes (issue 13)."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, create_model

from trackvib.forecast.section import CALIBRATE
from trackvib.service.core.schemas import DbId, DbInt
from trackvib.service.limits.checks import LEVELS


class ForecastTrafficIn(BaseModel):
    model_config = ConfigDict(extra="forbid")

    run: int = Field(ge=0, le=1000, description="Index of one of the study's runs")
    trains_per_day: float = Field(gt=0, le=1e5, allow_inf_nan=False)
    axles_per_train: int = Field(ge=1, le=10_000)


class ForecastCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    model: str = Field(max_length=64, description="A name of GET /forecast-models")
    years: float = Field(
        10.0, gt=0, le=100, allow_inf_nan=False, description="Horizon, years (at most 100)"
    )
    traffic: list[ForecastTrafficIn] | None = Field(
        None, max_length=100, description="Per run; default the study's own traffic"
    )
    params: dict[str, DbInt | float | str] | None = Field(
        None, description="Model parameter overrides (see GET /forecast-models)"
    )
    recording_id: DbId | None = Field(
        None,
        description="The recording of the study's line to start from; default the line's "
        "newest (by date, then upload), even if newer than the study's",
    )
    calibrate: Literal[CALIBRATE] | None = Field(  # type: ignore[valid-type]
        None,
        description="Fit the model's track-specific parameters to the line's recorded SDs: "
        "per section, one set for the line, or not; default per_section when a section has "
        "recordings on two or more dates, else none",
    )


class TrafficPreviewIn(BaseModel):
    """The traffic of a forecast of a study, to see its tonnage before the forecast is run."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "study_id": 1,
                    "traffic": [{"run": 0, "trains_per_day": 40, "axles_per_train": 32}],
                }
            ]
        },
    )

    study_id: DbId = Field(description="A succeeded study")
    traffic: list[ForecastTrafficIn] | None = Field(
        None,
        max_length=100,
        description="Per run, as POST /studies/{id}/forecast takes it; "
        "default the study's own traffic",
    )


class RunTrafficOut(BaseModel):
    run: int
    trains_per_day: float
    axles_per_train: int
    axle_load_kN: float = Field(description="2 x the run's static wheel load")
    passages_per_year: float = Field(description="trains per year (365 days)")
    cycles_per_year: float = Field(description="axles per year: load cycles of each sleeper")
    train_mass_t: float = Field(description="axle load x axles / g, tonnes")
    mgt_per_year: float = Field(description="million gross tonnes per year")


class TrafficPreviewOut(BaseModel):
    study_id: int
    axle_load_kN: list[float | None] = Field(
        description="Per run of the study (null: the run has no static wheel load)"
    )
    items: list[RunTrafficOut] = Field(description="One per traffic entry, in its order")
    mgt_per_year: float = Field(description="All entries together, the figure a forecast stores")


class ForecastSummary(BaseModel):
    id: int
    study_id: int
    line_id: str
    status: str
    error: str | None = None
    model: str
    calibrate: str | None = Field(None, description="The calibration mode used (issue 21)")
    years_horizon: float
    mgt_per_year: float | None = None
    recording_id: int | None = None
    recorded_on: str | None = None
    created_at: datetime
    created_by: str | None = None


class ForecastOut(ForecastSummary):
    calibration_id: int | None = Field(
        None,
        description="The calibration its study's line version was written from (issue 22; "
        "null: not calibrated)",
    )
    params: dict[str, Any]
    traffic: list[dict[str, Any]] | None = None
    limits: dict[str, Any]
    items: list[dict[str, Any]]
    measured: list[dict[str, Any]]
    measured_note: str | None = Field(
        None, description="Why there is no measured trend (None: there is one, or sections say)"
    )
    study_recording_id: int | None = Field(
        None, description="The study's own recording (the forecast may start from a newer one)"
    )
    warnings: list[str]
    holdout: dict[str, Any] | None = Field(
        None,
        description="With recordings on 3 or more dates: calibrated on all but the latest, "
        "the latest predicted (error per section, mm of SD)",
    )


class ProfilesOut(BaseModel):
    forecast_id: int
    chainage_m: list[float | None]
    years: list[float | None]
    settlement_mm: list[list[float | None]]


class ForecastModelsOut(BaseModel):
    items: list[dict[str, Any]]
    calibrate: list[str] = Field(
        default_factory=list, description="The values of a forecast's calibrate (issue 21)"
    )


class _PlanItem(BaseModel):
    section_id: str
    start_m: float
    end_m: float
    years_to_alert: float | None = None
    years_to_intervention: float | None = None
    years_to_immediate_action: float | None = None
    alert_date: str | None = None
    intervention_date: str | None = None
    immediate_action_date: str | None = None
    parameters_basis: str = Field(
        "uncalibrated", description="calibrated (to the line's recordings) or uncalibrated"
    )
    overlaps: list[str] = Field(
        default_factory=list,
        description="Sections whose p10-p90 intervention band overlaps this one's",
    )
    governing_quantity: str
    model: str
    forecast_id: int
    study_id: int
    recording_id: int | None = None
    recorded_on: str | None = None
    created_at: datetime


# every years_to_<level> with its band (the levels from checks.LEVELS, not retyped)
PlanItem = create_model(
    "PlanItem",
    __base__=_PlanItem,
    **{f"years_to_{lv}_{q}": (float | None, None) for lv in LEVELS for q in ("p10", "p50", "p90")},
)


class PlanOut(BaseModel):
    line_id: str
    ordering: str
    items: list[PlanItem]  # type: ignore[valid-type]
