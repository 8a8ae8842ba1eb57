"""Pydantic models of the per-section overview routes (a line's sections across jobs and
studies)."""

from __future__ import annotations

from pydantic import (
    BaseModel,
    Field,
)

from trackvib.service.core.schemas import Page
from trackvib.service.jobs.schemas import CheckOut, JobRef, SectionNotAssessedOut
from trackvib.service.limits.schemas import AlertLevel


class SectionOut(BaseModel):
    id: str
    label: str
    line_id: str | None = Field(None, description="The line of a line section")
    job_id: int | None = Field(None, description="The ad-hoc job of a job's own section")
    study_id: int | None = Field(None, description="The study of the newest check")
    start_m: float | None = None
    end_m: float | None = None
    worst_open_level: AlertLevel | None = Field(
        None, description="Worst level among the section's alerts that are not resolved."
    )
    open_alerts: int
    not_assessed: SectionNotAssessedOut | None = Field(
        None,
        description="Set when the section's newest check was not assessed (the run did "
        "not load all of it): the section is then not known to be fine",
    )
    last_job: JobRef | None


class SectionDetail(SectionOut):
    checks: Page[CheckOut]
