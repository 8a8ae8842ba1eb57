"""Pydantic models of the alerts routes (acknowledge, resolve, recheck)."""

from __future__ import annotations

from datetime import date, datetime
from typing import Any, Literal

from pydantic import (
    AliasChoices,
    BaseModel,
    ConfigDict,
    Field,
    computed_field,
)

from trackvib.service.alerts import lifecycle as alerts
from trackvib.service.alerts.lifecycle import ALERT_SOURCES, ALERT_STATUSES
from trackvib.service.core.schemas import DbId
from trackvib.service.jobs.schemas import NotAssessedOut
from trackvib.service.limits.schemas import AlertLevel

AlertStatus = Literal[ALERT_STATUSES]  # type: ignore[valid-type]  # defined in alerts
AlertSource = Literal[ALERT_SOURCES]  # type: ignore[valid-type]  # defined in alerts


class AlertOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    job_id: int | None = Field(None, description="None: a recording's alert")
    check_id: int
    section_id: str
    quantity: str
    level: AlertLevel
    value: float | None
    limit: float | None
    unit: str
    message: str
    status: AlertStatus
    created_at: datetime
    acknowledged_at: datetime | None
    acknowledged_by: str | None
    acknowledge_comment: str | None = None
    comment: str | None = Field(None, description="Both comments, one per line")
    resolved_at: datetime | None
    resolved_by: str | None
    resolve_comment: str | None = None
    study_id: int | None = Field(None, description="The line study (None: an ad-hoc job)")
    line_id: str | None = Field(None, description="The line (None: an ad-hoc job's section)")
    run: int | None = Field(
        None,
        validation_alias=AliasChoices("run_index", "run"),
        description="Index of the study's run (vehicle and speed)",
    )
    chainage_m: float | None = Field(None, description="Chainage of the worst value, m")
    recording_id: int | None = Field(None, description="The recording whose checks raised it")
    recorded_on: date | None = Field(None, description="That recording's date")

    @computed_field(description="What raised it: job, study or recording (GET /statuses)")
    @property
    def source(self) -> AlertSource:
        return alerts.source_of(self.recording_id, self.study_id).value


class AcknowledgeIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={"examples": [{"comment": "inspection booked"}]},
    )
    by: str | None = Field(
        None, max_length=200, description="Ignored: the user is the token's", deprecated=True
    )
    comment: str = Field("", max_length=4000)


class ResolveIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={"examples": [{"comment": "ballast tamped"}]},
    )
    by: str | None = Field(
        None, max_length=200, description="Ignored: the user is the token's", deprecated=True
    )
    comment: str | None = Field(
        None, max_length=4000, description="Required: why the alert is resolved"
    )


class RecheckIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={"examples": [{"limit_set": "default", "version": 1}]},
    )
    limit_set: str = Field(..., max_length=100)
    version: DbId | None = Field(None, description="Default: the current")


class RecheckedCheck(BaseModel):
    """A check row as in a result, made now and not stored (no id)."""

    section_id: str
    quantity: str
    unit: str
    direction: Literal["above", "below"]
    value: float | None
    limits: dict[str, Any]
    level: AlertLevel | None
    assessed: bool
    covered_from_m: float | None = None
    covered_to_m: float | None = None
    note: str


class RecheckOut(BaseModel):
    job_id: int
    limit_set: str
    limit_set_version: int
    checks: list[RecheckedCheck]
    not_assessed: list[NotAssessedOut]
    worst_level: AlertLevel | None
