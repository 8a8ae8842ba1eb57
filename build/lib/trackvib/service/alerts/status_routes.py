from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, Field

from trackvib.service.alerts.lifecycle import ALERT_SOURCES, ALERT_STATUSES
from trackvib.service.api.deps import AS_VIEWER
from trackvib.service.jobs.lifecycle import JOB_STATUSES

router = APIRouter(tags=["statuses"], dependencies=AS_VIEWER)


class StatusesOut(BaseModel):
    job: list[str] = Field(..., description="Job statuses, in lifecycle order")
    alert: list[str] = Field(..., description="Alert statuses, in lifecycle order")
    alert_source: list[str] = Field(
        ..., description="What raises an alert: a job, a line study or a recording's checks"
    )


@router.get(
    "/statuses",
    response_model=StatusesOut,
    summary="Job and alert statuses, and the sources of alerts",
)
def list_statuses() -> StatusesOut:
    return StatusesOut(
        job=list(JOB_STATUSES), alert=list(ALERT_STATUSES), alert_source=list(ALERT_SOURCES)
    )
