"""Pydantic models of the audit trail route."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
)


class AuditEventOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    at: datetime
    user: str | None
    action: str = Field(..., description='e.g. "limit_set.replace", "alert.resolve"')
    target_type: str
    target_id: str
    before: dict[str, Any] | None
    after: dict[str, Any] | None
    comment: str | None


class AuditPage(BaseModel):
    items: list[AuditEventOut] = Field(..., description="Newest first")
    total: int
