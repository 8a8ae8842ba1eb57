from __future__ import annotations

import csv
import io
from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Path, Query
from fastapi.responses import StreamingResponse

from trackvib.service.alerts.schemas import RecheckIn, RecheckOut
from trackvib.service.api.deps import (
    AS_VIEWER,
    MAX_INT,
    AdminDep,
    EngineerDep,
    PageDep,
    QueueDep,
    SessionDep,
    SettingsDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.calibrations import store as calibration_store
from trackvib.service.core import arrays
from trackvib.service.core.csv_cells import text_cell
from trackvib.service.core.models import JobRow, ResultRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.core.submission_checks import (
    check_queue_room,
    check_scenario,
    limit_set_or_422,
)
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs import store as job_store
from trackvib.service.jobs.calibration import calibration
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.jobs.schemas import (
    CalibrationOut,
    CheckOut,
    HistoriesOut,
    JobCreate,
    JobDetail,
    JobOut,
    NotAssessedOut,
    ResultOut,
)
from trackvib.service.jobs.schemas import JobKind as JobKindName
from trackvib.service.jobs.schemas import JobStatus as JobStatusName
from trackvib.service.limits import checks
from trackvib.service.limits import store as limit_store
from trackvib.service.lines import sections as section_store

router = APIRouter(prefix="/jobs", tags=["jobs"], dependencies=AS_VIEWER)
JobId = Annotated[DbId, Path(description="Job id")]
ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut},
    429: {"model": ErrorOut, "description": "Too many queued jobs of this user"},
    409: {"model": ErrorOut},
    422: {"model": ErrorOut},
    503: {"model": ErrorOut, "description": "Storage unavailable, or the queue is full"},
}


def job_out(
    job: JobRow,
    model: type[JobOut] = JobOut,
    worst_level: str | None = None,
    not_assessed: list[dict[str, Any]] | None = None,
) -> JobOut:
    """The response model of a job row, with its worst check level and unassessed sections."""
    out = model.model_validate(job)
    shown = lifecycle.shown_status(job)
    return out.model_copy(
        update={
            "status": shown,
            "stalled": shown != job.status,
            "worst_level": worst_level,
            "not_assessed": [NotAssessedOut.model_validate(e) for e in not_assessed or []],
        }
    )


def with_wall_time(session, out: JobDetail) -> JobDetail:
    """``out`` with the calibrated wall time of its model estimate (``expected_wall_seconds``)."""
    if out.expected_seconds is None:
        return out
    cal = calibration(session)
    return out.model_copy(
        update={
            "expected_wall_seconds": round(cal.seconds(out.expected_seconds), 4),
            "calibration": CalibrationOut(**cal.to_dict()),
        }
    )


def _job(session, job_id: int) -> JobRow:
    job = session.get(JobRow, job_id)
    if job is None:
        raise not_found("job", job_id, ["path", "job_id"])
    return job


def _result(session, job_id: int) -> ResultRow:
    job = _job(session, job_id)
    row = session.get(ResultRow, job_id)
    if row is None and job.kind != "simulation":
        raise error(
            409,
            f"job {job_id} is a {job.kind} job: its result is at /calibrations (job_id "
            f"{job_id}), not a simulation result",
            ["path", "job_id"],
            "no_result",
        )
    if row is None:
        raise error(
            409,
            f"job {job_id} is {job.status}: no result" + (f" ({job.error})" if job.error else ""),
            ["path", "job_id"],
            "no_result",
        )
    return row


@router.post(
    "",
    status_code=202,
    response_model=JobDetail,
    responses=ERRORS,
    summary="Submit a simulation job (audited)",
)
def create_job(
    body: JobCreate,
    session: SessionDep,
    settings: SettingsDep,
    queue: QueueDep,
    principal: EngineerDep,
) -> JobDetail:
    scenario, cost = check_scenario(body.scenario, settings, ["body", "scenario"])
    submitter = principal.name if principal.user_id is not None else None
    check_queue_room(session, settings, submitter)
    limit_set = limit_set_or_422(session, body.limit_set)
    job = job_store.create_job(
        session,
        scenario=scenario,
        cost=cost,
        limit_set=limit_set,
        label=body.label,
        max_attempts=settings.max_attempts,
        submitted_by=submitter,
    )
    audit.record(
        session,
        principal.name,
        "job.create",
        "job",
        job.id,
        after={"label": job.label, "limit_set": limit_set.name, "submitted_by": submitter},
    )
    out = with_wall_time(session, job_out(job, JobDetail))
    session.commit()
    queue.notify_submitted(job.id)
    return out


@router.get("", response_model=Page[JobOut], summary="List jobs, newest first")
def list_jobs(
    session: SessionDep,
    page: PageDep,
    status: Annotated[JobStatusName | None, Query()] = None,
    section: Annotated[str | None, Query(max_length=100, description="Section id")] = None,
    label: Annotated[str | None, Query(max_length=200)] = None,
    study_id: Annotated[
        DbId | None,
        Query(description="A study's window jobs (default: ad-hoc jobs only)"),
    ] = None,
    kind: Annotated[
        JobKindName,
        Query(
            description="What the jobs run (default: simulations; calibration jobs are read "
            "at /calibrations)"
        ),
    ] = "simulation",
) -> dict:
    rows, total = job_store.list_jobs(
        session,
        status=status,
        section=section,
        label=label,
        limit=page.limit,
        offset=page.offset,
        study_id=study_id,
        kind=kind,
    )
    worst = job_store.worst_levels(session, [j.id for j in rows])
    unassessed = job_store.not_assessed(session, [j.id for j in rows])
    return {
        "items": [
            job_out(j, worst_level=worst.get(j.id), not_assessed=unassessed.get(j.id)) for j in rows
        ],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get("/{job_id}", response_model=JobDetail, responses=ERRORS, summary="One job")
def get_job(job_id: JobId, session: SessionDep) -> JobDetail:
    job = _job(session, job_id)
    worst = job_store.worst_levels(session, [job.id]).get(job.id)
    unassessed = job_store.not_assessed(session, [job.id]).get(job.id)
    out = job_out(job, JobDetail, worst_level=worst, not_assessed=unassessed)
    return with_wall_time(session, out)


@router.post(
    "/{job_id}/cancel",
    response_model=JobOut,
    responses=ERRORS,
    summary="Cancel a queued or running job (audited)",
)
def cancel_job(
    job_id: JobId, session: SessionDep, queue: QueueDep, principal: EngineerDep
) -> JobOut:
    job = _job(session, job_id)
    before = {"status": job.status}
    try:
        lifecycle.cancel(job)
    except lifecycle.TransitionError:
        raise error(
            409, f"job {job_id} is already {job.status}", ["path", "job_id"], "job_finished"
        ) from None
    after = {"status": job.status, "cancel_requested": bool(job.cancel_requested)}
    audit.record(session, principal.name, "job.cancel", "job", job.id, before=before, after=after)
    session.commit()
    queue.notify_cancel(job_id)
    return job_out(job)


@router.delete(
    "/{job_id}",
    status_code=204,
    responses=ERRORS,
    summary="Delete a finished or queued job with its result, checks and alerts (audited)",
)
def delete_job(job_id: JobId, session: SessionDep, principal: AdminDep) -> None:
    job = _job(session, job_id)
    if job.status == JobStatus.RUNNING:
        raise error(
            409, f"job {job_id} is running: cancel it first", ["path", "job_id"], "job_running"
        )
    fitted = calibration_store.of_job(session, job.id)
    if fitted is not None:  # the calibration goes with its job: not one a version names
        refused = calibration_store.deletion_refusal(session, fitted, ["path", "job_id"])
        if refused is not None and refused.detail[0]["type"] == "calibration_applied":
            raise refused
    worst = job_store.worst_levels(session, [job.id]).get(job.id)
    before = job_out(job, worst_level=worst).model_dump(
        mode="json",
        include={
            "id",
            "label",
            "status",
            "limit_set",
            "limit_set_version",
            "sections",
            "submitted_by",
            "created_at",
            "finished_at",
            "worst_level",
            "error",
        },
    )
    before["kind"] = job.kind
    audit.record(session, principal.name, "job.delete", "job", job.id, before=before)
    scenario = job.scenario
    session.delete(job)  # a calibration job's calibration goes with it (ON DELETE CASCADE)
    session.flush()
    if scenario is not None:
        session.delete(scenario)  # each job owns its scenario row
    session.commit()


@router.post(
    "/{job_id}/recheck",
    response_model=RecheckOut,
    responses=ERRORS,
    summary="Check a stored result against another limit set or version, without running "
    "again (not stored as the job's checks, no alerts; audited)",
)
def recheck_job(
    job_id: JobId, body: RecheckIn, session: SessionDep, principal: EngineerDep
) -> dict[str, Any]:
    row = _result(session, job_id)
    limit_set = limit_store.get_limit_set(session, body.limit_set)
    if limit_set is None:
        raise error(
            422, f"unknown limit set {body.limit_set!r}", ["body", "limit_set"], "unknown_limit_set"
        )
    version = body.version or limit_set.version
    if version == limit_set.version:
        quantities = limit_set.quantities or {}
    else:
        ver = audit.get_version(session, limit_set.name, version)
        if ver is None:
            raise error(
                422,
                f"limit set {limit_set.name!r} has no version {version} "
                f"(versions 1 to {limit_set.version})",
                ["body", "version"],
                "unknown_version",
            )
        quantities = ver.quantities or {}
    envelopes = arrays.Unpacked(row.envelopes, row.envelopes_index).to_dict()
    made = checks.evaluate(row.summary or {}, row.sections or [], quantities, envelopes)
    worst = checks.worst_level(c.level for c in made)
    unassessed: list[dict[str, Any]] = []
    for c in made:
        if not c.assessed and all(e["section_id"] != c.section_id for e in unassessed):
            unassessed.append(
                job_store.not_assessed_entry(c.section_id, c.covered_from_m, c.covered_to_m, c.note)
            )
    audit.record(
        session,
        principal.name,
        "job.recheck",
        "job",
        job_id,
        after={"limit_set": limit_set.name, "limit_set_version": version, "worst_level": worst},
    )
    session.commit()
    return {
        "job_id": job_id,
        "limit_set": limit_set.name,
        "limit_set_version": version,
        "checks": [{**c.to_dict(), "limits": {**c.limits, **c.extra}} for c in made],
        "not_assessed": unassessed,
        "worst_level": worst,
    }


@router.get(
    "/{job_id}/result",
    response_model=ResultOut,
    responses=ERRORS,
    summary="Summary, section summaries and threshold checks",
)
def get_job_result(job_id: JobId, session: SessionDep) -> dict:
    row = _result(session, job_id)
    checks, _ = section_store.list_checks(session, job_id=job_id)
    return {
        "job_id": job_id,
        "summary": row.summary,
        "sections": row.sections,
        "checks": [CheckOut.model_validate(c) for c in checks],
        "not_assessed": job_store.not_assessed(session, [job_id]).get(job_id, []),
        "run": row.run,
        "inputs": arrays.unpack_json(row.inputs),
    }


HISTORY_BYTES_PER_NUMBER = 14  # "-1.234567e-05," : 7 significant digits, sign, exponent, comma
HISTORY_BYTES_PER_CHANNEL = 200  # name, keys and counts of one item


@router.get(
    "/{job_id}/histories",
    response_model=HistoriesOut,
    responses=ERRORS,
    summary="Time histories, decimated by min/max per bucket so that peaks survive; "
    "max_points in the answer is the number of points per channel actually used (lower than "
    "asked when the response would exceed TRACKVIB_MAX_HISTORY_RESPONSE_MB)",
)
def get_job_histories(
    job_id: JobId,
    session: SessionDep,
    settings: SettingsDep,
    channels: Annotated[
        str | None,
        Query(
            max_length=10_000,
            description="Comma-separated channel names (default: all), e.g. "
            "wheel_rail_force_kN.wheel_1",
        ),
    ] = None,
    max_points: Annotated[int, Query(ge=10, le=MAX_INT, description="Points per channel")] = 2000,
) -> dict:
    if max_points > settings.max_history_points:
        raise error(
            422,
            f"max_points at most {settings.max_history_points}",
            ["query", "max_points"],
            "less_than_equal",
        )
    row = _result(session, job_id)
    data = arrays.Unpacked(row.histories, row.histories_index)
    available = [n for n in data.index.get("arrays", {}) if n != "time_s"]
    wanted = [c.strip() for c in channels.split(",") if c.strip()] if channels else available
    unknown = [c for c in wanted if c not in available]
    if unknown:
        raise error(
            422,
            f"unknown channel(s) {', '.join(unknown[:5])}; available: {', '.join(available)}",
            ["query", "channels"],
            "unknown_channel",
        )
    # Bound the response in bytes too: each point is two JSON numbers (time and value) of at
    # most HISTORY_BYTES_PER_NUMBER characters; fewer points per channel when many are asked.
    n_channels = max(1, len(dict.fromkeys(wanted)))
    overhead = 2 * sum(len(n) + 4 for n in available) + HISTORY_BYTES_PER_CHANNEL * n_channels
    room = settings.max_history_response_mb * 1e6 - overhead
    budget = max(0, int(room / (2 * HISTORY_BYTES_PER_NUMBER)))
    fit = budget // n_channels
    if fit < 10:
        raise error(
            422,
            f"{n_channels} channels at 10 points or more exceed the response limit of "
            f"{settings.max_history_response_mb:g} MB (TRACKVIB_MAX_HISTORY_RESPONSE_MB): ask "
            f"for at most {budget // 10} channels",
            ["query", "channels"],
            "response_too_large",
        )
    max_points = min(max_points, fit)
    t = data.array("time_s") if "time_s" in data else None
    items = []
    for name in dict.fromkeys(wanted):
        y = data.array(name).reshape(-1)
        tt = (
            t
            if t is not None and t.shape[0] == y.shape[0]
            else np.arange(y.shape[0], dtype=np.float32)
        )
        td, yd = arrays.minmax_decimate(tt, y, max_points)
        items.append(
            {
                "name": name,
                "time_s": arrays.f32_to_json(td),
                "values": arrays.f32_to_json(yd),
                "points_in": int(y.shape[0]),
                "decimated": bool(yd.shape[0] < y.shape[0]),
            }
        )
    return {
        "job_id": job_id,
        "max_points": max_points,
        "available_channels": available,
        "items": items,
        "total": len(items),
    }


@router.get(
    "/{job_id}/envelopes",
    responses=ERRORS,
    summary="Per-sleeper envelopes (max, and min for the rail) along the track",
)
def get_job_envelopes(job_id: JobId, session: SessionDep) -> dict[str, Any]:
    row = _result(session, job_id)
    return arrays.Unpacked(row.envelopes, row.envelopes_index).to_dict()


@router.get(
    "/{job_id}/export.csv",
    responses={**ERRORS, 200: {"content": {"text/csv": {}}}},
    response_class=StreamingResponse,
    summary="Full-resolution histories (or envelopes) as CSV",
)
def export_job_csv(
    job_id: JobId,
    session: SessionDep,
    kind: Annotated[str, Query(pattern="^(histories|envelopes)$")] = "histories",
) -> StreamingResponse:
    row = _result(session, job_id)
    if kind == "histories":
        data = arrays.Unpacked(row.histories, row.histories_index)
    else:
        data = arrays.Unpacked(row.envelopes, row.envelopes_index)
    cols: list[tuple[str, Any]] = []
    first = "time_s" if kind == "histories" else "x_m"
    names = sorted(data.names, key=lambda n: n != first)
    length = None
    for name in names:
        if name in data.index.get("arrays", {}):
            arr = data.array(name)
            if arr.ndim != 1:
                continue
            col: Any = arr
        else:
            col = data.index["json"][name]
            if not isinstance(col, list):
                continue
        if length is None:
            length = len(col)
        if len(col) == length:
            cols.append((name, col))

    def cell(v: Any) -> str:
        """A value of a JSON column: text (a section id) through ``text_cell``, else as is."""
        return text_cell(v) if isinstance(v, str) else str(v)

    def rows():
        buf = io.StringIO()
        out = csv.writer(buf, lineterminator="\n")
        out.writerow([n for n, _ in cols])
        n = length or 0
        for start in range(0, n, 2000):
            chunk = [
                (
                    np.char.mod("%.7g", np.asarray(c[start : start + 2000], dtype=np.float64))
                    if isinstance(c, np.ndarray)
                    else [cell(v) for v in c[start : start + 2000]]
                )
                for _, c in cols
            ]
            out.writerows(zip(*chunk, strict=True))
            yield buf.getvalue()
            buf.seek(0)
            buf.truncate()
        if buf.tell():
            yield buf.getvalue()

    return StreamingResponse(
        rows(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="job-{job_id}-{kind}.csv"'},
    )
