"""Heartbeat rows (table ``service_heartbeats``): the API's proof that the database takes a
write, and each Celery worker process's sign of life (``worker:...`` rows, counted by /health).
One portable upsert for SQLite and PostgreSQL."""

from __future__ import annotations

import os
import socket
from datetime import timedelta

from sqlalchemy import delete, func, select
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session

from trackvib.service.core.models import ServiceHeartbeatRow, utcnow

WORKER_PREFIX = "worker:"
WORKER_BEAT_S = 2.0  # a worker process beats this often (assumed: cheap, well under the lease)
WORKER_LIVE_S = 3 * WORKER_BEAT_S  # a worker whose last beat is older is not counted as alive


def worker_name(worker_id: str) -> str:
    """The heartbeat row name of worker ``worker_id`` ("host:pid"), at most 50 characters."""
    host, _, pid = worker_id.rpartition(":")
    return f"{WORKER_PREFIX}{pid}@{host}"[:50]


def beat(session: Session, name: str) -> None:
    """Upsert the heartbeat row ``name`` with this process's pid and host, now (no commit)."""
    now = utcnow()
    values = {"name": name, "pid": os.getpid(), "host": socket.gethostname()[:200]}
    dialect = postgresql if session.get_bind().dialect.name == "postgresql" else sqlite
    stmt = dialect.insert(ServiceHeartbeatRow).values(**values, beat_at=now)
    stmt = stmt.on_conflict_do_update(
        index_elements=["name"], set_={"pid": values["pid"], "host": values["host"], "beat_at": now}
    )
    session.execute(stmt)


def forget(session: Session, name: str) -> None:
    session.execute(delete(ServiceHeartbeatRow).where(ServiceHeartbeatRow.name == name))


def live_workers(session: Session, within_s: float = WORKER_LIVE_S) -> int:
    """Worker processes that beat within the last ``within_s`` seconds."""
    since = utcnow() - timedelta(seconds=within_s)
    return (
        session.scalar(
            select(func.count()).where(
                ServiceHeartbeatRow.name.startswith(WORKER_PREFIX),
                ServiceHeartbeatRow.beat_at > since,
            )
        )
        or 0
    )


def forget_stale_workers(session: Session, older_than_s: float = 3600.0) -> int:
    """Delete worker rows not renewed for ``older_than_s`` (killed workers leave theirs)."""
    since = utcnow() - timedelta(seconds=older_than_s)
    res = session.execute(
        delete(ServiceHeartbeatRow).where(
            ServiceHeartbeatRow.name.startswith(WORKER_PREFIX),
            ServiceHeartbeatRow.beat_at < since,
        )
    )
    return res.rowcount or 0
