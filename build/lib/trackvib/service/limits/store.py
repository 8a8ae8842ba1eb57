"""Database access of the limit sets. Every function takes a Session; callers own the
transaction."""

from __future__ import annotations

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.service.core.models import (
    LimitSetRow,
)

# ---- limit sets --------------------------------------------------------------------------


def get_limit_set(session: Session, name: str) -> LimitSetRow | None:
    return session.scalar(select(LimitSetRow).where(LimitSetRow.name == name))


def get_default_limit_set(session: Session) -> LimitSetRow | None:
    return session.scalar(select(LimitSetRow).where(LimitSetRow.is_default.is_(True)))


def list_limit_sets(session: Session, limit: int, offset: int) -> tuple[list[LimitSetRow], int]:
    total = session.scalar(select(func.count()).select_from(LimitSetRow)) or 0
    rows = session.scalars(
        select(LimitSetRow)
        .order_by(LimitSetRow.is_default.desc(), LimitSetRow.name)
        .limit(limit)
        .offset(offset)
    ).all()
    return list(rows), total
