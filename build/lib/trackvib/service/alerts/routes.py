from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Path, Query

from trackvib.service.alerts import lifecycle as alerts
from trackvib.service.alerts import store as alert_store
from trackvib.service.alerts.schemas import AcknowledgeIn, AlertOut, AlertStatus, ResolveIn
from trackvib.service.api.deps import (
    AS_VIEWER,
    EngineerDep,
    PageDep,
    SessionDep,
    error,
    not_found,
)
from trackvib.service.core.models import AlertRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.limits.schemas import AlertLevel

router = APIRouter(prefix="/alerts", tags=["alerts"], dependencies=AS_VIEWER)
AlertId = Annotated[DbId, Path()]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}


@router.get("", response_model=Page[AlertOut], summary="Alerts, newest first")
def list_alerts(
    session: SessionDep,
    page: PageDep,
    level: Annotated[AlertLevel | None, Query()] = None,
    status: Annotated[AlertStatus | None, Query()] = None,
    section: Annotated[str | None, Query(max_length=100)] = None,
    job_id: Annotated[DbId | None, Query()] = None,
    line_id: Annotated[str | None, Query(max_length=64)] = None,
    study_id: Annotated[DbId | None, Query()] = None,
) -> dict:
    rows, total = alert_store.list_alerts(
        session,
        line_id=line_id,
        study_id=study_id,
        level=level,
        status=status,
        section=section,
        job_id=job_id,
        limit=page.limit,
        offset=page.offset,
    )
    return {
        "items": [AlertOut.model_validate(a) for a in rows],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


def _alert(session, alert_id: int) -> AlertRow:
    row = session.get(AlertRow, alert_id)
    if row is None:
        raise not_found("alert", alert_id, ["path", "alert_id"])
    return row


@router.get("/{alert_id}", response_model=AlertOut, responses=ERRORS, summary="One alert")
def get_alert(alert_id: AlertId, session: SessionDep) -> AlertOut:
    return AlertOut.model_validate(_alert(session, alert_id))


@router.post(
    "/{alert_id}/acknowledge",
    response_model=AlertOut,
    responses=ERRORS,
    summary="Acknowledge an open alert (the user is the token's; audited)",
)
def acknowledge_alert(
    alert_id: AlertId,
    session: SessionDep,
    principal: EngineerDep,
    body: Annotated[AcknowledgeIn | None, Body()] = None,
) -> AlertOut:
    row = _alert(session, alert_id)
    try:
        alerts.acknowledge(row, principal.name, body.comment if body else None)
    except alerts.AlertTransitionError as err:
        raise error(409, str(err), ["path", "alert_id"], err.code) from None
    session.commit()
    return AlertOut.model_validate(row)


@router.post(
    "/{alert_id}/resolve",
    response_model=AlertOut,
    responses=ERRORS,
    summary="Resolve an open or acknowledged alert; a comment is required (audited)",
)
def resolve_alert(
    alert_id: AlertId,
    session: SessionDep,
    principal: EngineerDep,
    body: Annotated[ResolveIn | None, Body()] = None,
) -> AlertOut:
    row = _alert(session, alert_id)
    comment = (body.comment or "").strip() if body else ""
    if not comment and row.status != alerts.AlertStatus.RESOLVED:  # resolved: 409 below
        raise error(
            422,
            'a comment is required to resolve an alert: {"comment": "why it is resolved"}',
            ["body", "comment"],
            "missing",
        )
    try:
        alerts.resolve(row, principal.name, comment)
    except alerts.AlertTransitionError as err:
        raise error(409, str(err), ["path", "alert_id"], err.code) from None
    session.commit()
    return AlertOut.model_validate(row)
