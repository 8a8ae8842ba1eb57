"""The Celery application of the celery queue backend (TRACKVIB_QUEUE=celery): its settings
for long CPU-bound tasks, and the one task, which carries only a job id and runs it with
:func:`trackvib.service.jobs.run.run_job`.

Late acks mean a task can be delivered twice (a worker died, the broker's visibility timeout
passed), so the job row decides (:func:`take_over`): a task whose job is finished, cancelled or
held by a live worker exits without running. The worker identity on the job row is the pool
process's ``"host:pid"``, as with the embedded workers."""

from __future__ import annotations

import logging
import os
import random
import threading
from typing import Any

from celery import Celery, signals

from trackvib.service.core.queue.worker import ADDRESS_SPACE_HEADROOM_MB

log = logging.getLogger("trackvib.celery")

TASK_NAME = "trackvib.run_job"
QUEUE_NAME = "trackvib"
# Celery's hard kill comes this long after the wall-time limit that run_job enforces itself
# (the soft limit one second after it): run_job normally fails the job first, with the reason.
SOFT_LIMIT_MARGIN_S = 1.0
HARD_LIMIT_MARGIN_S = 10.0
# The broker re-delivers an unacknowledged task after this much more than the hard limit
# (assumed: long enough that a running job is never handed out twice by the broker).
VISIBILITY_MARGIN_S = 600.0
MAX_TRANSIENT_RETRIES = 8
# How long a new pool process may take to report up before Celery kills it (Celery's default
# is 4 s). Its start runs the solver warm-up, seen to take 19 s on a 2-core box at load 12:
# with 4 s every replacement pool process was killed and restarted, forever, and the worker ran
# no job again. 300 s: assumed, well above that and a cold numba compile (~10 s idle) under load.
PROC_ALIVE_TIMEOUT_S = 300.0
BLAS_THREAD_VARIABLES = (
    "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)  # fmt: skip


def pin_blas_threads() -> None:
    """One BLAS / OpenMP thread per process (call before numpy is imported): a worker host
    runs one process per core, and each job is one process."""
    for name in BLAS_THREAD_VARIABLES:
        os.environ[name] = "1"


def task_id(job_id: int) -> str:
    """The Celery task id of job ``job_id`` (the same for every delivery: revoke finds it)."""
    return f"trackvib-job-{job_id}"


def visibility_timeout_s(settings) -> float:
    return settings.job_wall_time_s + HARD_LIMIT_MARGIN_S + VISIBILITY_MARGIN_S


def celery_config(settings) -> dict[str, Any]:
    """Celery settings for long CPU-bound jobs, from the service settings."""
    wall = settings.job_wall_time_s
    transport = {
        "visibility_timeout": visibility_timeout_s(settings),
        "socket_timeout": 5,
        "socket_connect_timeout": 2,
    }
    return {
        "broker_url": settings.broker_url,
        "broker_transport_options": transport,
        "broker_connection_retry_on_startup": True,
        "broker_connection_max_retries": None,  # a worker waits for a lost broker forever
        "broker_connection_timeout": 2,
        "task_default_queue": QUEUE_NAME,
        "task_serializer": "json",
        "accept_content": ["json"],
        "task_ignore_result": True,  # status, progress and results live in the database
        "task_acks_late": True,
        "task_reject_on_worker_lost": True,
        "worker_prefetch_multiplier": 1,
        "worker_proc_alive_timeout": PROC_ALIVE_TIMEOUT_S,
        "task_soft_time_limit": wall + SOFT_LIMIT_MARGIN_S,
        "task_time_limit": wall + HARD_LIMIT_MARGIN_S,
        # KiB of resident memory after which a pool process is replaced (after its task)
        "worker_max_memory_per_child": int(
            (settings.max_job_memory_mb + ADDRESS_SPACE_HEADROOM_MB) * 1024
        ),
        # a running job keeps computing while the broker is away (its result goes to the DB)
        "worker_cancel_long_running_tasks_on_connection_loss": False,
        "worker_hijack_root_logger": False,
        "task_publish_retry": True,
        "task_publish_retry_policy": {
            "max_retries": 2,
            "interval_start": 0,
            "interval_step": 0.2,
            "interval_max": 0.5,
        },
    }


def make_app(settings) -> Celery:
    """The Celery app on ``settings`` with the job task registered."""
    app = Celery("trackvib")
    app.conf.update(celery_config(settings))
    app.conf.trackvib_settings = settings.model_dump(mode="json")

    @app.task(name=TASK_NAME, bind=True, max_retries=MAX_TRANSIENT_RETRIES)
    def run_job_task(self, job_id: int) -> str:
        return execute(self, int(job_id))

    return app


# ---- inside a worker pool process -----------------------------------------------------


class _Process:
    """Per pool process: settings, engine, identity, heartbeat (made after the fork)."""

    def __init__(self, settings_data: dict) -> None:
        from trackvib.service.core.db import make_engine, make_sessionmaker
        from trackvib.service.core.queue.worker import worker_id
        from trackvib.service.core.settings import Settings

        self.settings = Settings(**settings_data)
        self.worker_id = worker_id()
        self.engine = make_engine(self.settings.database_url, self.settings.min_free_disk_mb)
        self.factory = make_sessionmaker(self.engine)
        self._halt = threading.Event()
        self._beat = threading.Thread(target=self._beat_loop, name="worker-beat", daemon=True)
        self._beat.start()

    def _beat_loop(self) -> None:
        from trackvib.service.core import heartbeats
        from trackvib.service.core.db import session_scope

        name = heartbeats.worker_name(self.worker_id)
        while True:
            try:
                with session_scope(self.factory) as s:
                    heartbeats.beat(s, name)
            except Exception as err:  # storage down: try at the next beat
                log.debug("worker heartbeat failed: %s", err)
            if self._halt.wait(heartbeats.WORKER_BEAT_S):
                break
        try:
            with session_scope(self.factory) as s:
                heartbeats.forget(s, name)
        except Exception as err:
            log.debug("could not remove the worker heartbeat: %s", err)

    def close(self) -> None:
        self._halt.set()
        self._beat.join(timeout=5)
        self.engine.dispose()


_PROCESS: dict[int, _Process] = {}


def process_context(app: Celery) -> _Process:
    """This pool process's context (made on first use after the fork)."""
    ctx = _PROCESS.get(os.getpid())
    if ctx is None:
        _PROCESS.clear()  # a forked child does not share its parent's engine
        ctx = _PROCESS[os.getpid()] = _Process(app.conf.trackvib_settings)
    return ctx


@signals.worker_process_init.connect
def _init_process(**_kw) -> None:
    """Warm the solver up (numba kernels) and cap the address space, before the first job."""
    from trackvib.service.core.queue.worker import limit_memory

    try:
        from trackvib.service.core import solver_adapter

        solver_adapter.warm_up()
    except Exception:
        log.exception("solver import failed; jobs will fail with the reason")
    from celery import current_app

    ctx = process_context(current_app)
    limit_memory(ctx.settings.max_job_memory_mb)


@signals.worker_process_shutdown.connect
def _shutdown_process(**_kw) -> None:
    ctx = _PROCESS.pop(os.getpid(), None)
    if ctx is not None:
        ctx.close()


def take_over(session, job_id: int, worker_id: str, lease_s: float) -> str:
    """Decide, under a row lock, whether this delivery runs job ``job_id``: "run" (the job is
    now running under ``worker_id``), or why not: "gone", a final status, or "leased" (a live
    worker holds it). A running job whose worker is gone (its lease ran out, or its process
    on this host no longer exists) is settled first by the one requeue rule (the lost attempt
    counts; attempts used up: failed; cancel requested: cancelled)."""
    from sqlalchemy import select

    from trackvib.service.core.models import JobRow
    from trackvib.service.core.queue.embedded import dead_here
    from trackvib.service.jobs import lifecycle
    from trackvib.service.jobs.lifecycle import FINAL, JobStatus

    # lock the row (PostgreSQL: FOR UPDATE; SQLite serialises writers anyway), then load it
    session.execute(select(JobRow.id).where(JobRow.id == job_id).with_for_update())
    job = session.get(JobRow, job_id, populate_existing=True)
    if job is None:
        return "gone"
    if job.status in FINAL:
        return job.status
    if job.status == JobStatus.RUNNING and job.worker_id != worker_id:
        if lifecycle.lease_live(job) and not dead_here(job.worker_id or ""):
            return "leased"
        why = f"worker {job.worker_id} was lost"
        if lifecycle.requeue(job, why) != JobStatus.QUEUED:
            return job.status
        session.flush()
    if job.cancel_requested and job.status == JobStatus.QUEUED:
        return "cancel requested"
    return "run" if lifecycle.start(session, job_id, worker_id, lease_s) else "leased"


def retry_countdown(retries: int) -> float:
    """Exponential back-off with full jitter: up to 1, 2, 4 ... 60 s."""
    return random.uniform(0.5, 1.0) * min(60.0, 2.0**retries)


def execute(task, job_id: int) -> str:
    """The body of the Celery task: take the job over (idempotent), run it, return the
    outcome. Retried (back-off, jitter) only when the database cannot be reached; a solver
    or scenario error fails the job inside run_job and is never retried."""
    from trackvib.service.core.db import is_storage_error, session_scope
    from trackvib.service.jobs.run import run_job

    ctx = process_context(task.app)
    s = ctx.settings
    try:
        with session_scope(ctx.factory) as session:
            decision = take_over(session, job_id, ctx.worker_id, s.lease_seconds)
    except Exception as err:
        if not is_storage_error(err):
            raise
        log.warning("job %s: database unavailable (%s); retrying", job_id, err)
        raise task.retry(exc=err, countdown=retry_countdown(task.request.retries)) from None
    if decision != "run":
        log.info("job %s: not run (%s)", job_id, decision)
        return decision
    status = run_job(
        job_id, ctx.factory, ctx.worker_id, wall_time_s=s.job_wall_time_s, lease_s=s.lease_seconds
    )
    log.info("job %s: %s (task %s)", job_id, status, task.request.id)
    return status
