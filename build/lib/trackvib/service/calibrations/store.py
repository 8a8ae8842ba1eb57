"""Database access of the calibrations: a calibration and its job stored together, reads,
what an audit event keeps, and which calibrations use a measurement. Callers own the
transaction."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.core.errors import RefusalError, refusal
from trackvib.service.core.models import CalibrationRow, JobRow, LineVersionRow, MeasurementRow
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import FINAL, JobStatus

JOB_KIND = "calibration"  # JobRow.kind of a calibration's job (core.models.JOB_KINDS)


def create(
    session: Session,
    *,
    measurement: MeasurementRow,
    line_version: int,
    request: dict[str, Any],
    inputs: dict[str, Any],
    label: str,
    max_attempts: int,
    submitted_by: str | None,
) -> CalibrationRow:
    """A queued calibration job (no scenario) and its calibration row."""
    job = JobRow(
        kind=JOB_KIND,
        scenario_id=None,
        limit_set_name="",  # a calibration is checked against no limit set
        limits={},
        label=label,
        status=JobStatus.QUEUED.value,
        progress=0.0,
        attempts=0,
        max_attempts=max_attempts,
        submitted_by=submitted_by,
    )
    session.add(job)
    session.flush()
    row = CalibrationRow(
        line_id=measurement.line_id,
        line_version=line_version,
        measurement_id=measurement.id,
        job_id=job.id,
        request=request,
        inputs=inputs,
        result=None,
        applied_versions=[],
        created_by=submitted_by,
    )
    session.add(row)
    session.flush()
    return row


def get(session: Session, calibration_id: int) -> CalibrationRow | None:
    return session.get(CalibrationRow, calibration_id)


def of_job(session: Session, job_id: int) -> CalibrationRow | None:
    return session.scalar(select(CalibrationRow).where(CalibrationRow.job_id == job_id))


def of_line(session: Session, line_id: str) -> list[CalibrationRow]:
    """A line's calibrations, newest first."""
    return list(
        session.scalars(
            select(CalibrationRow)
            .where(CalibrationRow.line_id == line_id)
            .order_by(CalibrationRow.id.desc())
        )
    )


def using_measurement(session: Session, measurement_id: int) -> list[int]:
    """Ids of the calibrations of measurement ``measurement_id``."""
    return list(
        session.scalars(
            select(CalibrationRow.id)
            .where(CalibrationRow.measurement_id == measurement_id)
            .order_by(CalibrationRow.id)
        )
    )


def versions_from(session: Session, calibration_id: int) -> list[int]:
    """The versions of its line written from calibration ``calibration_id`` (apply)."""
    return list(
        session.scalars(
            select(LineVersionRow.version)
            .where(LineVersionRow.calibration_id == calibration_id)
            .order_by(LineVersionRow.version)
        )
    )


def deletion_refusal(
    session: Session, row: CalibrationRow, loc: list[str | int]
) -> RefusalError | None:
    """Why calibration ``row`` (and its job) may not be deleted now, as a 409 (None: it may):
    it is queued or running (cancel it first), or a line version was written from it (the
    studies and forecasts on that version name it: it is kept)."""
    if row.job.status not in FINAL:
        return refusal(
            409,
            f"calibration {row.id} is {lifecycle.shown_status(row.job)}: cancel it first "
            f"(POST /jobs/{row.job_id}/cancel)",
            loc,
            "calibration_active",
        )
    versions = versions_from(session, row.id)
    if versions:
        many = len(versions) > 1
        return refusal(
            409,
            f"calibration {row.id} was applied as line {row.line_id!r}'s version"
            f"{'s' if many else ''} {', '.join(map(str, versions))}, which "
            f"{'name' if many else 'names'} it (as do the studies and forecasts run on "
            f"{'them' if many else 'it'}): it is kept",
            loc,
            "calibration_applied",
            versions=versions,
        )
    return None


def calibration_state(row: CalibrationRow) -> dict[str, Any]:
    """What an audit event keeps of a calibration."""
    return {
        "id": row.id,
        "line_id": row.line_id,
        "line_version": row.line_version,
        "measurement_id": row.measurement_id,
        "job_id": row.job_id,
        **row.request,
    }


def calibration_out(row: CalibrationRow) -> dict[str, Any]:
    """The TrackCalibrationOut body of ``row`` (its job's status and progress as shown)."""
    job = row.job
    res = row.result or {}
    req = row.request
    return {
        "id": row.id,
        "line_id": row.line_id,
        "line_version": row.line_version,
        "measurement_id": row.measurement_id,
        "job_id": row.job_id,
        "kind": row.inputs.get("kind"),
        "parameters": req["parameters"],
        "resolution_m": req["resolution_m"],
        "bounds": req.get("bounds"),
        "smoothing": req.get("smoothing"),
        "status": lifecycle.shown_status(job),
        "progress": 1.0 if job.status == JobStatus.SUCCEEDED else round(job.progress or 0.0, 4),
        "error": job.error,
        "fitted": res.get("fitted") or [row.inputs["choice"]["fitted"]],
        "not_identified": res.get("not_identified") or row.inputs["choice"]["not_identified"],
        "segments": res.get("segments"),
        "curves": res.get("curves"),
        "model": res.get("model"),
        "smoothing_used": res.get("smoothing"),
        "fit": res.get("fit"),
        "soft_spot": res.get("soft_spot"),
        "identifiability": res.get("identifiability"),
        "recording_id": req.get("recording_id"),
        "notes": res.get("notes") or [],
        "applied_versions": list(row.applied_versions or []),
        "created_by": row.created_by,
        "created_at": row.created_at,
        "finished_at": job.finished_at,
    }
