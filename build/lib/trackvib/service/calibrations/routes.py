"""A line's calibrations (issue 22): submit (on the job queue, either backend), read, and apply
as a new line version. docs/calibration.md."""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Path

from trackvib.calibration.parameters import KINDS, NEEDS_RECORDING
from trackvib.service.api.deps import (
    AS_VIEWER,
    EngineerDep,
    QueueDep,
    SessionDep,
    SettingsDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.calibrations import apply as applying
from trackvib.service.calibrations import store as calibrations
from trackvib.service.calibrations.schemas import (
    ApplyIn,
    ApplyOut,
    CalibrationIn,
    TrackCalibrationOut,
)
from trackvib.service.core import solver_adapter
from trackvib.service.core.models import CalibrationRow, MeasurementRow
from trackvib.service.core.schemas import DbId, ErrorOut
from trackvib.service.core.submission_checks import check_queue_room
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.lines import store as lines
from trackvib.service.lines.routes import LineId, get_line_or_404
from trackvib.service.studies import inputs as study_inputs

router = APIRouter(tags=["calibrations"], dependencies=AS_VIEWER)
CalibrationId = Annotated[DbId, Path()]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}
DELETE_ERRORS = {
    404: {"model": ErrorOut, "description": "No such calibration"},
    409: {
        "model": ErrorOut,
        "description": "It is queued or running (cancel its job first), or a line version was "
        "written from it (kept: the studies and forecasts on that version name it)",
    },
}
SUBMIT_ERRORS = {
    **ERRORS,
    429: {"model": ErrorOut, "description": "Too many queued jobs of this user"},
    503: {"model": ErrorOut, "description": "Storage unavailable, or the queue is full"},
}


def _measurement(session, line_id: str, measurement_id: int) -> MeasurementRow:
    """The body's measurement, of this line and of a kind a calibration can fit (422)."""
    loc = ["body", "measurement_id"]
    m = session.get(MeasurementRow, measurement_id)
    if m is None:
        raise error(422, f"no measurement {measurement_id}", loc, "unknown_measurement")
    if m.line_id != line_id:
        raise error(
            422,
            f"measurement {measurement_id} is of line {m.line_id!r}, not {line_id!r}",
            loc,
            "measurement_of_another_line",
        )
    if KINDS.get(m.kind) is None:
        fits = ", ".join(k for k, v in KINDS.items() if v is not None)
        raise error(
            422,
            f"measurement {measurement_id} is an {m.kind} measurement: a calibration from "
            f"{m.kind} is not supported yet (only {fits})",
            loc,
            "kind_not_supported",
        )
    return m


def _refused(err: solver_adapter.ScenarioInvalidError):
    return error(422, "; ".join(e["msg"] for e in err.errors), ["body", "parameters"])


def _rail_profile(session, body: CalibrationIn, m: MeasurementRow, track, sections):
    """The rail profile an axle-box acceleration's fit runs over: the body's recording of this
    line, covering the measured stretch, cut to the rail the fit models, as
    [chainage_m, level mm down +]; None for a loaded deflection. 422 naming recording_id."""
    loc = ["body", "recording_id"]
    if not NEEDS_RECORDING[m.kind]:
        if body.recording_id is not None:
            raise error(422, f"a {m.kind} calibration runs on no rail profile: omit it", loc)
        return None
    if body.recording_id is None:
        raise error(
            422,
            f"an {m.kind} calibration needs a recording of the line covering the "
            "measured stretch: the accelerations are the wheel's response to the rail profile",
            loc,
            "recording_required",
        )
    rec = study_inputs.recording(session, body.recording_id, m.line_id)
    x, z = study_inputs.recording_profile(session, rec.id)
    if x[0] > m.from_m + 1e-6 or x[-1] < m.to_m - 1e-6:
        raise error(
            422,
            f"recording {rec.id} ({rec.name!r}) covers {x[0]:g} to {x[-1]:g} m, not the "
            f"measured stretch {m.from_m:g} to {m.to_m:g} m",
            loc,
            "recording_too_short",
        )
    try:
        x0, x1 = solver_adapter.acceleration_model_extent(
            track, sections, m.fields, m.from_m, m.to_m
        )
    except solver_adapter.ScenarioInvalidError as err:
        msg = "; ".join(e["msg"] for e in err.errors)
        raise error(422, msg, ["body", "measurement_id"]) from None
    i0 = max(0, int(np.searchsorted(x, x0, side="right")) - 1)
    i1 = min(x.size, int(np.searchsorted(x, x1, side="left")) + 1)
    return [x[i0:i1].tolist(), z[i0:i1].tolist()]


def _inputs(session, body: CalibrationIn, m: MeasurementRow, ver) -> dict[str, Any]:
    """What the worker fits on (fixed now): the track and sections as the solver runs them,
    the measurement's fields, the segment edges and the parameter chosen; 422 naming the
    field for what cannot be fitted."""
    try:
        choice = solver_adapter.calibration_choice(m.kind, list(body.parameters))
    except solver_adapter.ScenarioInvalidError as err:
        raise _refused(err) from None
    for name, b in (body.bounds or {}).items():
        if name not in body.parameters:
            raise error(422, f"bounds of {name}, which is not asked for", ["body", "bounds", name])
        if not b.low < b.high:
            raise error(
                422, f"low {b.low:g} is not below high {b.high:g}", ["body", "bounds", name]
            )
    track, sections = lines.solver_track(ver.track, ver.sections or [], ver.formation)
    try:
        solver_adapter.check_calibration_track(track, sections, m.from_m, m.to_m, choice["fitted"])
    except solver_adapter.ScenarioInvalidError as err:
        raise _refused(err) from None
    speed = m.fields.get("speed_kmh") if m.kind == "loaded_deflection" else None
    if speed is not None:
        why = solver_adapter.calibration_speed_refusal(track, sections, m.from_m, m.to_m, speed)
        if why is not None:
            raise error(422, f"measurement {m.id}: {why}", ["body", "measurement_id"], "too_fast")
    edges = solver_adapter.calibration_edges(body.resolution_m, sections, m.from_m, m.to_m)
    if len(edges) - 1 > m.samples:
        raise error(
            422,
            f"{len(edges) - 1} segments for {m.samples} measured points: choose a coarser "
            "resolution_m",
            ["body", "resolution_m"],
        )
    out = {
        "kind": m.kind,
        "fields": dict(m.fields),
        "track": track,
        "sections": sections,
        "edges_m": edges,
        "choice": choice,
    }
    profile = _rail_profile(session, body, m, track, sections)
    if profile is not None:
        out["profile"] = profile
    return out


@router.post(
    "/lines/{line_id}/calibrations",
    status_code=202,
    response_model=TrackCalibrationOut,
    responses=SUBMIT_ERRORS,
    summary="Calibrate the line to one of its measurements (a job on the queue; audited)",
)
def create_calibration(
    line_id: LineId,
    body: CalibrationIn,
    session: SessionDep,
    settings: SettingsDep,
    queue: QueueDep,
    principal: EngineerDep,
) -> TrackCalibrationOut:
    line = get_line_or_404(session, line_id)
    if line.archived_at is not None:
        raise lines.archived_refusal(line, ["path", "line_id"])
    m = _measurement(session, line_id, body.measurement_id)
    ver = lines.get_version(session, line.id, line.version)
    inputs = _inputs(session, body, m, ver)
    submitter = principal.name if principal.user_id is not None else None
    check_queue_room(session, settings, submitter)
    request = body.model_dump(mode="json")
    row = calibrations.create(
        session,
        measurement=m,
        line_version=line.version,
        request=request,
        inputs=inputs,
        label=f"calibration of {line_id} to measurement {m.id}",
        max_attempts=settings.max_attempts,
        submitted_by=submitter,
    )
    audit.record(
        session,
        principal.name,
        "calibration.create",
        "calibration",
        row.id,
        after=calibrations.calibration_state(row),
    )
    session.commit()
    queue.notify_submitted(row.job_id)
    return TrackCalibrationOut.model_validate(calibrations.calibration_out(row))


def _get(session, calibration_id: int) -> CalibrationRow:
    row = calibrations.get(session, calibration_id)
    if row is None:
        raise not_found("calibration", calibration_id, ["path", "calibration_id"])
    return row


@router.get(
    "/calibrations/{calibration_id}",
    response_model=TrackCalibrationOut,
    responses=ERRORS,
    summary="A calibration: status, progress, the fitted segments, curves, what was not "
    "identifiable",
)
def get_calibration(calibration_id: CalibrationId, session: SessionDep) -> TrackCalibrationOut:
    row = _get(session, calibration_id)
    out = calibrations.calibration_out(row)
    sections = row.inputs.get("sections") or []
    try:
        values = solver_adapter.section_spring_values(
            row.inputs["track"], sections, out["fitted"][0]
        )
    except solver_adapter.ScenarioInvalidError:
        values = None  # a stored track the solver no longer reads: the page draws no sections
    if values is not None:
        out["section_values"] = [
            {"id": s["id"], "start_m": s["start_m"], "end_m": s["end_m"], "value": v}
            for s, v in zip(sections, values, strict=True)
        ]
    return TrackCalibrationOut.model_validate(out)


@router.get(
    "/lines/{line_id}/calibrations",
    response_model=dict[str, list[TrackCalibrationOut]],
    responses=ERRORS,
    summary="A line's calibrations, newest first",
)
def list_line_calibrations(line_id: LineId, session: SessionDep) -> dict:
    get_line_or_404(session, line_id)
    rows = calibrations.of_line(session, line_id)
    items = [TrackCalibrationOut.model_validate(calibrations.calibration_out(r)) for r in rows]
    return {"items": items}


@router.delete(
    "/calibrations/{calibration_id}",
    status_code=204,
    responses=DELETE_ERRORS,
    summary="Delete a finished calibration that no line version was written from, with its job "
    "(audited)",
)
def delete_calibration(
    calibration_id: CalibrationId, session: SessionDep, principal: EngineerDep
) -> None:
    row = _get(session, calibration_id)
    refused = calibrations.deletion_refusal(session, row, ["path", "calibration_id"])
    if refused is not None:
        raise refused
    before = {**calibrations.calibration_state(row), "status": row.job.status}
    audit.record(
        session, principal.name, "calibration.delete", "calibration", row.id, before=before
    )
    job = row.job
    session.delete(row)
    session.delete(job)
    session.commit()


@router.post(
    "/calibrations/{calibration_id}/apply",
    response_model=ApplyOut,
    responses=ERRORS,
    summary="Write a new line version whose sections carry the calibrated values (audited)",
)
def apply_calibration(
    calibration_id: CalibrationId, body: ApplyIn, session: SessionDep, principal: EngineerDep
) -> ApplyOut:
    row = _get(session, calibration_id)
    loc = ["path", "calibration_id"]
    if row.job.status != JobStatus.SUCCEEDED or not row.result:
        raise error(
            409,
            f"calibration {calibration_id} is {row.job.status}: nothing to apply",
            loc,
            "calibration_not_finished",
        )
    line = get_line_or_404(session, row.line_id)
    if line.archived_at is not None:
        raise lines.archived_refusal(line, loc)
    if line.version != row.line_version:
        raise error(
            409,
            f"calibration {calibration_id} fitted version {row.line_version} of line "
            f"{line.id!r}, which is now at version {line.version}: calibrate the current "
            "version again",
            loc,
            "line_changed",
        )
    old = lines.get_version(session, line.id, line.version)
    run_track, run_sections = lines.solver_track(old.track, old.sections or [], old.formation)
    current = solver_adapter.section_spring_values(run_track, run_sections, row.result["fitted"][0])
    plan = applying.plan(old.sections or [], row.result, current, split=body.split)
    if not plan.changed:
        raise error(
            409,
            f"calibration {calibration_id} covers none of line {line.id!r}'s sections",
            loc,
            "nothing_to_apply",
        )
    try:
        track, sections = lines.check_line(old.track, plan.sections, old.formation)
    except lines.LineInvalidError as err:
        raise error(
            409,
            "the calibrated values do not fit the line: "
            + "; ".join(f"{'.'.join(map(str, p.loc))}: {p.msg}" for p in err.problems),
            loc,
            "calibrated_line_invalid",
        ) from None
    if body.dry_run:
        return _applied(row, line.id, line.version + 1, body, plan)
    before = lines.line_state(line, old)
    line.version += 1
    ver = lines.save_version(
        session,
        line,
        name=old.name,
        description=old.description,
        track=track,
        sections=sections,
        geometry=old.geometry,
        formation=old.formation,
        calibration_id=row.id,
        user=principal.name,
    )
    row.applied_versions = [*(row.applied_versions or []), line.version]
    session.flush()
    audit.record(
        session,
        principal.name,
        "calibration.apply",
        "line",
        line.id,
        before=before,
        after={**lines.line_state(line, ver), "calibration_id": row.id, "split": body.split},
        comment=body.comment,
    )
    session.commit()
    return _applied(row, line.id, line.version, body, plan)


def _applied(row: CalibrationRow, line_id: str, version: int, body: ApplyIn, plan) -> ApplyOut:
    return ApplyOut(
        calibration_id=row.id,
        line_id=line_id,
        version=version,
        split=body.split,
        dry_run=body.dry_run,
        sections=plan.changed,
        unchanged=plan.unchanged,
    )
