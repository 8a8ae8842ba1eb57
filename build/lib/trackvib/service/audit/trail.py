"""The audit trail: one ``audit_events`` row per change a person made (limit sets, alerts, jobs
and studies submitted, cancelled, deleted, rechecks, lines, recordings, forecasts, users,
tokens). ``record`` adds the row to the caller's session, so it
is committed (or rolled back) together with the change itself."""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.service.core.models import AuditEventRow, LimitSetRow, LimitSetVersionRow

SYSTEM = "system"  # changes the service makes by itself (the default set completed at start)
CLI = "cli"  # changes made with the trackvib command line (no token)


def record(
    session: Session,
    user: str | None,
    action: str,
    target_type: str,
    target_id: Any,
    *,
    before: dict[str, Any] | None = None,
    after: dict[str, Any] | None = None,
    comment: str | None = None,
) -> AuditEventRow:
    """Add one event (``action`` like "limit_set.replace") to ``session``; not committed."""
    row = AuditEventRow(
        user=user,
        action=action,
        target_type=target_type,
        target_id=str(target_id),
        before=before,
        after=after,
        comment=comment or None,
    )
    session.add(row)
    return row


def list_events(
    session: Session,
    *,
    target_type: str | None = None,
    target_id: str | None = None,
    action: str | None = None,
    limit: int = 50,
    offset: int = 0,
) -> tuple[list[AuditEventRow], int]:
    """Events, newest first, filtered by exact target and action."""
    q = select(AuditEventRow)
    if target_type:
        q = q.where(AuditEventRow.target_type == target_type)
    if target_id:
        q = q.where(AuditEventRow.target_id == target_id)
    if action:
        q = q.where(AuditEventRow.action == action)
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(AuditEventRow.id.desc()).limit(limit).offset(offset))
    return list(rows), total


# ---- limit-set versions ------------------------------------------------------------------


def limit_set_state(row: LimitSetRow) -> dict[str, Any]:
    """What an audit event keeps of a limit set (before/after)."""
    return {
        "name": row.name,
        "version": row.version,
        "description": row.description,
        "sources": list(row.sources or []),
        "quantities": dict(row.quantities or {}),
        "exceedance_probability": row.exceedance_probability,
        "is_default": bool(row.is_default),
    }


def save_version(session: Session, row: LimitSetRow, user: str | None) -> LimitSetVersionRow:
    """Keep ``row`` as it is now as its version ``row.version``."""
    ver = LimitSetVersionRow(
        limit_set_name=row.name,
        version=row.version,
        user=user,
        description=row.description or "",
        sources=list(row.sources or []),
        quantities=dict(row.quantities or {}),
        exceedance_probability=row.exceedance_probability,
    )
    session.add(ver)
    return ver


def list_versions(session: Session, name: str) -> list[LimitSetVersionRow]:
    """Versions of the limit set ``name``, newest first."""
    return list(
        session.scalars(
            select(LimitSetVersionRow)
            .where(LimitSetVersionRow.limit_set_name == name)
            .order_by(LimitSetVersionRow.version.desc())
        )
    )


def get_version(session: Session, name: str, version: int) -> LimitSetVersionRow | None:
    return session.scalar(
        select(LimitSetVersionRow).where(
            LimitSetVersionRow.limit_set_name == name, LimitSetVersionRow.version == version
        )
    )
