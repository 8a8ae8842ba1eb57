"""``/health``: 200 when the service can do its work, 503 (same body, with the reasons) when
degraded: the database cannot be written (read-only, disk full, I/O error), its file was
deleted or replaced since the start (inode), no worker is alive, or (celery backend) the
broker cannot be reached. It also names the queue backend and the queue depth (jobs waiting,
from the database; and the messages waiting in the broker)."""

from __future__ import annotations

from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse

from trackvib.service.api.deps import QueueDep, SessionDep
from trackvib.service.core import heartbeats, solver_adapter
from trackvib.service.core.db import is_storage_error, storage_reason
from trackvib.service.core.schemas import HealthOut
from trackvib.service.jobs.store import job_counts

router = APIRouter(tags=["health"])
HEARTBEAT_NAME = "api"


def write_heartbeat(session) -> None:
    """Upsert this instance's heartbeat row and commit: proof that the database takes a
    write (the storage guard also checks the file's identity, mode and free space)."""
    heartbeats.beat(session, HEARTBEAT_NAME)
    session.commit()


def database_problems(session) -> list[str]:
    """Why the database cannot be read or written now (empty: it can)."""
    try:
        write_heartbeat(session)
    except Exception as err:
        session.rollback()
        if not is_storage_error(err):
            return [f"database: {type(err).__name__}: {err}"[:300]]
        return [f"database cannot be written: {storage_reason(err)}"]
    return []


@router.get(
    "/health",
    response_model=HealthOut,
    summary="Service, database and worker status (503 when degraded)",
    responses={503: {"model": HealthOut, "description": "Degraded: the reasons say why"}},
)
def get_health(request: Request, session: SessionDep, queue: QueueDep):
    reasons = database_problems(session)
    try:
        counts = job_counts(session)
    except Exception as err:  # report, do not crash
        counts = {}
        if not reasons:
            reasons.append(f"database cannot be read: {storage_reason(err)}")
    q = queue.status()
    if q["workers_alive"] < min(1, q["workers_configured"]):
        reasons.append(f"no worker alive ({q['workers_configured']} configured)")
    broker = q.get("broker", "none")
    if broker not in ("ok", "none"):
        reasons.append(f"broker unreachable: {broker}")
    db_reasons = [r for r in reasons if r.startswith("database")]
    if not db_reasons:  # the next storage failure is logged again
        request.app.state.storage_problem = None
    body = {
        "status": "degraded" if reasons else "ok",
        "database": "ok" if not db_reasons else "error: " + db_reasons[0],
        "reasons": reasons,
        "workers_configured": q["workers_configured"],
        "workers_alive": q["workers_alive"],
        "jobs": counts,
        "queue_backend": q.get("backend", "embedded"),
        "broker": broker,
        "queue_depth": counts.get("queued", 0),
        "broker_queue_depth": q.get("broker_queue_depth"),
        "solver_available": solver_adapter.solver_available(),
    }
    if reasons:
        return JSONResponse(status_code=503, content=HealthOut(**body).model_dump(mode="json"))
    return body
