from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Query

from trackvib.service.api.deps import AS_VIEWER, PageDep, SessionDep, not_found
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.jobs.schemas import CheckOut
from trackvib.service.lines.section_schemas import SectionDetail, SectionOut
from trackvib.service.lines.sections import (
    find_section_scope,
    list_checks,
    list_section_scopes,
    section_overview,
)

router = APIRouter(prefix="/sections", tags=["sections"], dependencies=AS_VIEWER)


@router.get(
    "",
    response_model=Page[SectionOut],
    summary="The alerts review's groups: each line section (line_id, section_id), then each "
    "ad-hoc job's own sections (job_id, section_id), with the worst unresolved level",
)
def list_sections(
    session: SessionDep,
    page: PageDep,
    line_id: Annotated[str | None, Query(max_length=64)] = None,
) -> dict:
    scopes = list_section_scopes(session)
    if line_id is not None:
        scopes = [s for s in scopes if s.line_id == line_id]
    chosen = scopes[page.offset : page.offset + page.limit]
    return {
        "items": [section_overview(session, scope) for scope in chosen],
        "total": len(scopes),
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get(
    "/{section_id}",
    response_model=SectionDetail,
    responses={404: {"model": ErrorOut}},
    summary="One section group and its checks, newest first: the line section (line_id=) or "
    "the ad-hoc job's section (job_id=); without either, the newest group with this id",
)
def get_section(
    section_id: Annotated[str, Path(max_length=100)],
    session: SessionDep,
    page: PageDep,
    line_id: Annotated[str | None, Query(max_length=64)] = None,
    job_id: Annotated[DbId | None, Query()] = None,
) -> dict:
    scope = find_section_scope(session, section_id, line_id, job_id)
    if scope is None:
        raise not_found("section", section_id, ["path", "section_id"])
    rows, total = list_checks(session, scope=scope, limit=page.limit, offset=page.offset)
    return {
        **section_overview(session, scope),
        "checks": {
            "items": [CheckOut.model_validate(c) for c in rows],
            "total": total,
            "limit": page.limit,
            "offset": page.offset,
        },
    }
