"""The audit trail (admin only)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from trackvib.service.api.deps import AS_ADMIN, PageDep, SessionDep
from trackvib.service.audit import trail as audit
from trackvib.service.audit.schemas import AuditEventOut, AuditPage

router = APIRouter(prefix="/audit", tags=["audit"], dependencies=AS_ADMIN)


@router.get("", response_model=AuditPage, summary="Audit events (who changed what), newest first")
def list_audit_events(
    session: SessionDep,
    page: PageDep,
    target_type: Annotated[
        str | None,
        Query(max_length=50, description="limit_set, alert, job, user, token or address"),
    ] = None,
    target_id: Annotated[str | None, Query(max_length=200)] = None,
    action: Annotated[
        str | None, Query(max_length=50, description='e.g. "limit_set.replace"')
    ] = None,
) -> dict:
    rows, total = audit.list_events(
        session,
        target_type=target_type,
        target_id=target_id,
        action=action,
        limit=page.limit,
        offset=page.offset,
    )
    return {"items": [AuditEventOut.model_validate(r) for r in rows], "total": total}
