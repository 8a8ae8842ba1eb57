"""Pydantic models and field types shared by every route: pages, errors, health, and the integers
the database holds."""

from __future__ import annotations

from typing import Annotated, Generic, Literal, TypeVar

from pydantic import (
    BaseModel,
    Field,
)

T = TypeVar("T")

# The database's integer (SQLite INTEGER, PostgreSQL BIGINT): signed 64 bit. Every integer a
# request carries (body field, path or query parameter) is bounded by it, so a larger one is a
# 422 naming the field, never an overflow in the driver (issue 19 item 4).
DB_INT_MIN = -(2**63)
DB_INT_MAX = 2**63 - 1
DbInt = Annotated[int, Field(ge=DB_INT_MIN, le=DB_INT_MAX)]  # any integer the database holds
DbId = Annotated[int, Field(ge=1, le=DB_INT_MAX)]  # a row id or a version number (1, 2, ...)
DbCount = Annotated[int, Field(ge=0, le=DB_INT_MAX)]  # a count or an offset

Finite = Field(allow_inf_nan=False)


class Page(BaseModel, Generic[T]):
    items: list[T]
    total: int
    limit: int | None = None
    offset: int = 0


class ErrorItem(BaseModel):
    loc: list[str | int]
    msg: str
    type: str


class ErrorOut(BaseModel):
    detail: list[ErrorItem] | str


class HealthOut(BaseModel):
    status: Literal["ok", "degraded"]
    database: str
    reasons: list[str] = Field(
        default_factory=list, description="Why the service is degraded (empty when ok)"
    )
    workers_configured: int
    workers_alive: int
    jobs: dict[str, int]
    solver_available: bool
    queue_backend: str = Field("embedded", description="TRACKVIB_QUEUE: embedded or celery")
    broker: str = Field(
        "none", description="`ok`, `none` (embedded: no broker) or `error: <reason>`"
    )
    queue_depth: int = Field(0, description="Jobs waiting to run (shown status queued)")
    broker_queue_depth: int | None = Field(
        None, description="Task messages waiting in the broker (celery; null if unknown)"
    )
