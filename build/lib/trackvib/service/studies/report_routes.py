"""A study's printable report, at a stable URL: ``GET /studies/{id}/report`` with the Bearer
header, or in a plain browser tab with the read-only key of ``GET /studies/{id}/report-link``
(service/auth/report_links.py says why and how the key is made)."""

from __future__ import annotations

import html
from datetime import timedelta
from typing import Annotated

from fastapi import APIRouter, Depends, Query, Request
from fastapi.responses import HTMLResponse, Response
from fastapi.security import HTTPAuthorizationCredentials

from trackvib.service.api.deps import (
    ANONYMOUS,
    AS_VIEWER,
    UNAUTHORIZED_HEADERS,
    SessionDep,
    SettingsDep,
    ViewerDep,
    bearer,
    get_principal,
    not_found,
    unauthorized,
)
from trackvib.service.auth import report_links
from trackvib.service.auth.store import AuthError
from trackvib.service.core.models import StudyRow, TokenRow
from trackvib.service.studies import report
from trackvib.service.studies.routes import ERRORS, StudyId, _study
from trackvib.service.studies.schemas import ReportLinkOut

router = APIRouter(prefix="/studies", tags=["studies"])
ReportKey = Annotated[
    str | None,
    Query(
        max_length=200,
        description="The read-only key of GET /studies/{id}/report-link (instead of the header)",
    ),
]


def _refusal_page(study_id: int, err: AuthError) -> HTMLResponse:
    """The 401 a browser tab gets: what went wrong and where a new link comes from."""
    body = (
        "<!doctype html><html lang='en'><head><meta charset='utf-8'><title>Report link"
        f"</title></head><body><h1>Study {study_id}: report</h1><p>{html.escape(str(err))}"
        f' ({err.code}). Open <a href="/#/studies/{study_id}">study {study_id} in the '
        "dashboard</a> (log in if asked) for a new report link.</p></body></html>"
    )
    return HTMLResponse(body, status_code=401, headers=UNAUTHORIZED_HEADERS)


@router.get(
    "/{study_id}/report",
    responses={**ERRORS, 200: {"content": {"text/html": {}}, "description": "The report"}},
    # Response, not HTMLResponse: the page only for 200 and the errors still JSON in the schema
    response_class=Response,
    summary="A printable HTML report: inputs, limit set, exceedances, strip chart "
    "(Bearer header, or ?key= of /report-link)",
)
def study_report(
    study_id: StudyId,
    request: Request,
    session: SessionDep,
    settings: SettingsDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)],
    key: ReportKey = None,
) -> HTMLResponse:
    if settings.auth and (credentials is None or not credentials.credentials):
        try:
            if not key:
                raise AuthError(
                    "not_authenticated",
                    "missing bearer token (Authorization: Bearer TOKEN) or report link key "
                    "(?key= of GET /studies/{id}/report-link)",
                )
            report_links.check_key(session, key, study_id)
        except AuthError as err:
            if "text/html" in request.headers.get("accept", ""):
                return _refusal_page(study_id, err)
            raise unauthorized(str(err), err.code) from None
    else:
        get_principal(settings, session, credentials)  # 401 for a bad header
    study = _study(session, study_id)
    return HTMLResponse(
        report.render(session, study), headers={"Cache-Control": "private, no-store"}
    )


@router.get(
    "/{study_id}/report-link",
    response_model=ReportLinkOut,
    responses=ERRORS,
    dependencies=AS_VIEWER,
    summary="A read-only link to the study's report that opens with no header (expires)",
)
def study_report_link(
    study_id: StudyId, session: SessionDep, settings: SettingsDep, principal: ViewerDep
) -> dict:
    if session.get(StudyRow, study_id) is None:
        raise not_found("study", study_id, ["path", "study_id"])
    path = f"/api/v1/studies/{study_id}/report"
    token = session.get(TokenRow, principal.token_id) if principal.token_id else None
    if principal is ANONYMOUS or token is None:  # TRACKVIB_AUTH=off: the path is the link
        return {"url": path, "expires_at": None}
    key, expires_at = report_links.make_key(
        token, study_id, timedelta(hours=settings.login_token_hours)
    )
    return {"url": f"{path}?key={key}", "expires_at": expires_at}
