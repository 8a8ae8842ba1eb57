"""Database access of the alerts list. Every function takes a Session; callers own the
transaction."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.service.core.models import (
    AlertRow,
)


def list_alerts(
    session: Session,
    *,
    level: str | None,
    status: str | None,
    section: str | None,
    job_id: int | None,
    limit: int,
    offset: int,
    line_id: str | None = None,
    study_id: int | None = None,
) -> tuple[list[AlertRow], int]:
    q = select(AlertRow)
    if line_id is not None:
        q = q.where(AlertRow.line_id == line_id)
    if study_id is not None:
        q = q.where(AlertRow.study_id == study_id)
    if level:
        q = q.where(AlertRow.level == level)
    if status:
        q = q.where(AlertRow.status == status)
    if section:
        q = q.where(AlertRow.section_id == section)
    if job_id is not None:
        q = q.where(AlertRow.job_id == job_id)
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(AlertRow.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), total
