"""Line studies: ``/api/v1/studies`` and a line section's history across studies."""

from __future__ import annotations

import asyncio
import threading
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response
from sqlalchemy import func, select

from trackvib.service.api.deps import (
    AS_VIEWER,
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
from trackvib.service.core.models import LineRow, StudyRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import FINAL, JobStatus
from trackvib.service.studies import create, section_table, settle, views
from trackvib.service.studies.schemas import (
    EnvelopeOut,
    EstimateOut,
    SectionHistoryOut,
    StudyCreate,
    StudyDetail,
    StudyOut,
    StudySectionsOut,
)

router = APIRouter(prefix="/studies", tags=["studies"], dependencies=AS_VIEWER)
history_router = APIRouter(prefix="/lines", tags=["studies"], dependencies=AS_VIEWER)
StudyId = Annotated[DbId, Path(description="Study id")]
ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut},
    409: {"model": ErrorOut},
    422: {"model": ErrorOut},
    503: {"model": ErrorOut, "description": "Storage unavailable"},
}
QuantityName = Annotated[
    str, Query(description=f"one of {', '.join(views.ENVELOPES)}", max_length=64)
]


def _study(session, study_id: int) -> StudyRow:
    study = session.get(StudyRow, study_id)
    if study is None:
        raise not_found("study", study_id, ["path", "study_id"])
    if study.status not in FINAL:  # repair path: settle a study whose last window ended
        settle.settle(session, study_id)
        session.commit()
        study = session.get(StudyRow, study_id)
    return study


@router.post(
    "/estimate",
    response_model=EstimateOut,
    responses=ERRORS,
    summary="Plan a study without submitting it: window count and estimated time",
)
async def estimate_study(
    body: StudyCreate, request: Request, session: SessionDep, settings: SettingsDep
) -> Any:
    """The plan is made in a worker thread, and stops when the client goes away."""
    stop = threading.Event()

    async def watch() -> None:  # the body is read: the next message is the disconnect
        while (await request.receive())["type"] != "http.disconnect":
            pass
        stop.set()

    watcher = asyncio.create_task(watch())
    try:
        planned = await run_in_threadpool(
            create.plan, session, body, settings, every_window=False, stop=stop
        )
        return await run_in_threadpool(create.estimate, session, planned, settings)
    except create.PlanStoppedError:
        return Response(status_code=499)  # nobody reads it: the client went away
    finally:
        watcher.cancel()


@router.api_route(
    "/estimate",
    methods=["GET", "PUT", "PATCH", "DELETE"],
    include_in_schema=False,
)
def estimate_other_methods() -> None:
    """``/studies/estimate`` is POST only: 405 (not a 422 for a study id "estimate")."""
    raise HTTPException(405, "Method Not Allowed", headers={"Allow": "POST"})


@router.post(
    "",
    status_code=202,
    response_model=StudyDetail,
    responses=ERRORS,
    summary="Submit a line study: its windows x runs run as jobs, queued in waves",
)
def create_study(
    body: StudyCreate,
    session: SessionDep,
    settings: SettingsDep,
    queue: QueueDep,
    principal: EngineerDep,
) -> dict:
    planned = create.plan(session, body, settings)
    submitter = principal.name if principal.user_id is not None else None
    study = create.store(session, body, planned, settings, submitter)
    audit.record(
        session,
        principal.name,
        "study.create",
        "study",
        study.id,
        after={
            "line_id": study.line_id,
            "from_m": study.from_m,
            "to_m": study.to_m,
            "runs": study.runs,
            "jobs": len(planned.scenarios),
        },
    )
    job_ids = settle.release_waves(session, settings)  # the first wave; the rest are held
    session.expire_all()
    out = views.study_out(session, study, windows=True)
    session.commit()
    for job_id in job_ids:
        queue.notify_submitted(job_id)
    return out


@router.get("", response_model=Page[StudyOut], summary="List studies, newest first")
def list_studies(
    session: SessionDep,
    page: PageDep,
    line_id: Annotated[str | None, Query(max_length=64)] = None,
) -> dict:
    q = select(StudyRow)
    if line_id:
        q = q.where(StudyRow.line_id == line_id)
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(StudyRow.id.desc()).limit(page.limit).offset(page.offset))
    return {
        "items": [views.study_out(session, s) for s in rows.all()],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get("/{study_id}", response_model=StudyDetail, responses=ERRORS, summary="One study")
def get_study(study_id: StudyId, session: SessionDep) -> dict:
    return views.study_out(session, _study(session, study_id), windows=True)


@router.get(
    "/{study_id}/sections",
    response_model=StudySectionsOut,
    responses=ERRORS,
    summary="Each line section of the study with its runs' maxima, checks and level",
)
def study_sections(study_id: StudyId, session: SessionDep) -> dict:
    study = _study(session, study_id)
    return {
        "study_id": study.id,
        "line_id": study.line_id,
        "status": study.status,
        "items": section_table.with_table_fields(views.section_rows(study)),
    }


@router.get(
    "/{study_id}/sections.csv",
    responses={**ERRORS, 200: {"content": {"text/csv": {}}, "description": "The table"}},
    response_class=Response,  # a CSV only: no JSON answer in the schema (a client parses none)
    summary="The per-section table as CSV: km+m range, worst value of each quantity, level",
)
def study_sections_csv(study_id: StudyId, session: SessionDep) -> Response:
    study = _study(session, study_id)
    items = section_table.with_table_fields(views.section_rows(study))
    return Response(
        section_table.to_csv(items),
        media_type="text/csv; charset=utf-8",
        headers={"Content-Disposition": f'attachment; filename="study-{study.id}-sections.csv"'},
    )


@router.get(
    "/{study_id}/envelope",
    response_model=EnvelopeOut,
    responses=ERRORS,
    summary="The stitched envelope of one quantity along the chainage, per run",
)
def study_envelope(study_id: StudyId, session: SessionDep, quantity: QuantityName) -> dict:
    if quantity not in views.ENVELOPES:
        raise error(
            422,
            f"unknown quantity {quantity!r}; known: {', '.join(views.ENVELOPES)}",
            ["query", "quantity"],
            "unknown_quantity",
        )
    return views.envelope(_study(session, study_id), quantity)


@router.post(
    "/{study_id}/cancel",
    response_model=StudyOut,
    responses=ERRORS,
    summary="Cancel a study: its queued windows at once, its running ones within seconds (audited)",
)
def cancel_study(
    study_id: StudyId, session: SessionDep, queue: QueueDep, principal: EngineerDep
) -> dict:
    study = _study(session, study_id)
    if study.status in FINAL:
        raise error(
            409,
            f"study {study_id} is already {study.status}",
            ["path", "study_id"],
            "study_finished",
        )
    notify = []
    for job in study.jobs:
        if job.status in (JobStatus.HELD, JobStatus.QUEUED, JobStatus.RUNNING):
            lifecycle.cancel(job)
            notify.append(job.id)
    session.flush()
    before_status = study.status
    settle.settle(session, study_id)
    audit.record(
        session,
        principal.name,
        "study.cancel",
        "study",
        study_id,
        before={"status": before_status},
        after={"status": session.get(StudyRow, study_id).status, "cancelled_jobs": notify},
    )
    session.commit()
    for job_id in notify:
        queue.notify_cancel(job_id)
    return views.study_out(session, session.get(StudyRow, study_id))


@router.delete(
    "/{study_id}",
    status_code=204,
    responses=ERRORS,
    summary="Delete a finished or queued study with its windows, checks and alerts (audited)",
)
def delete_study(study_id: StudyId, session: SessionDep, principal: AdminDep) -> None:
    study = session.get(StudyRow, study_id)
    if study is None:
        raise not_found("study", study_id, ["path", "study_id"])
    if any(j.status == JobStatus.RUNNING for j in study.jobs):
        raise error(
            409,
            f"study {study_id} has running windows: cancel it first",
            ["path", "study_id"],
            "study_running",
        )
    audit.record(
        session,
        principal.name,
        "study.delete",
        "study",
        study.id,
        before={
            "line_id": study.line_id,
            "from_m": study.from_m,
            "to_m": study.to_m,
            "status": study.status,
            "runs": study.runs,
        },
    )
    scenarios = [j.scenario for j in study.jobs]
    session.delete(study)
    session.flush()
    for scenario in scenarios:  # each window job owns its scenario row
        session.delete(scenario)
    session.commit()


@history_router.get(
    "/{line_id}/sections/{section_id}/history",
    response_model=SectionHistoryOut,
    responses=ERRORS,
    summary="Every study's result for one line section, by recording date",
)
def section_history(
    line_id: Annotated[str, Path(max_length=64)],
    section_id: Annotated[str, Path(max_length=100)],
    session: SessionDep,
) -> dict:
    items = views.section_history(session, line_id, section_id)
    if (
        not items
        and session.scalar(
            select(func.count()).select_from(StudyRow).where(StudyRow.line_id == line_id)
        )
        == 0
    ) and session.get(LineRow, line_id) is None:
        raise not_found("line", line_id, ["path", "line_id"])
    return {"line_id": line_id, "section_id": section_id, "items": items}
