"""Celery queue backend (TRACKVIB_QUEUE=celery): the API process sends each job id to the
broker and runs no simulation; `trackvib worker` processes run them (queue/celery_app.py).

A sweeper thread in the API process keeps the database and the broker in step, once a second:
- a running job whose cancel was not honoured within TRACKVIB_CANCEL_GRACE_S: its task is
  revoked with SIGKILL and the job marked cancelled;
- a running job past the wall-time limit (plus a margin): failed, its task killed;
- a running job whose lease ran out (its worker died, e.g. a whole machine, or dropped it in
  a storage outage): requeued by the one requeue rule and sent again, before the two checks
  above, which only see jobs under a live lease;
- queued jobs that wait longer than STALE_QUEUED_S while the broker holds fewer messages than
  there are such jobs (the broker lost them: a restart without persistence): sent again;
- held study windows: the next wave is released into the queue (studies/settle.py) and sent.
Sending twice is harmless: a task whose job is not queued exits without running."""

from __future__ import annotations

import logging
import signal
import threading
from datetime import timedelta
from typing import Any

from sqlalchemy import select, update

from trackvib.service.core import heartbeats
from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
from trackvib.service.core.models import JobRow, utcnow
from trackvib.service.core.queue import JobQueue
from trackvib.service.core.queue.celery_app import (
    HARD_LIMIT_MARGIN_S,
    QUEUE_NAME,
    TASK_NAME,
    make_app,
    task_id,
)
from trackvib.service.core.queue.embedded import dead_here
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import JobStatus

log = logging.getLogger("trackvib.queue")

SWEEP_EVERY_S = 1.0
STALE_QUEUED_S = 10.0  # a queued job this long untouched may have lost its message (assumed)


class CeleryQueue(JobQueue):
    def __init__(self, settings) -> None:
        self.settings = settings
        self.app = make_app(settings)
        self.engine = make_engine(settings.database_url, settings.min_free_disk_mb)
        self.factory = make_sessionmaker(self.engine)
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self._problem: str | None = None  # the sweeper's, logged once per change
        self._redis = None

    # ---- lifecycle -------------------------------------------------------------------
    def start(self) -> None:
        with session_scope(self.factory) as s:  # whatever waits was perhaps never sent
            queued = s.scalars(
                select(JobRow.id).where(
                    JobRow.status == JobStatus.QUEUED, JobRow.cancel_requested.is_(False)
                )
            ).all()
        for job_id in queued:
            self.notify_submitted(job_id)
        self._thread = threading.Thread(
            target=self._sweep_loop, name="trackvib-sweeper", daemon=True
        )
        self._thread.start()

    def stop(self) -> None:
        """Stop the sweeper. Jobs keep running on the workers (they are not ours)."""
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self.engine.dispose()

    # ---- interface -------------------------------------------------------------------
    def notify_submitted(self, job_id: int) -> None:
        """Send the job id to the workers. A broker that cannot be reached is logged, not
        raised: the job row is stored and the sweeper sends it once the broker is back."""
        try:
            self.app.send_task(TASK_NAME, args=[job_id], task_id=task_id(job_id), queue=QUEUE_NAME)
        except Exception as err:
            log.warning("job %s: could not reach the broker (%s); sent again later", job_id, err)

    def notify_cancel(self, job_id: int) -> None:
        """Revoke the task (a queued delivery is dropped); a running one stops at its next
        progress call, which reads the job's cancel flag (within 0.25 s)."""
        try:
            self.app.control.revoke(task_id(job_id))
        except Exception as err:
            log.warning("job %s: revoke failed (%s); the cancel flag still stops it", job_id, err)

    def status(self) -> dict[str, Any]:
        broker, depth = self.broker_status()
        try:
            with session_scope(self.factory) as s:
                alive = heartbeats.live_workers(s)
        except Exception:
            alive = 0
        return {
            "backend": "celery",
            "workers_configured": self.settings.workers,
            "workers_alive": alive,
            "broker": broker,
            "broker_queue_depth": depth,
        }

    def broker_status(self) -> tuple[str, int | None]:
        """("ok" | "error: ...", messages waiting in the broker or None): one round trip
        with a short timeout."""
        url = self.settings.broker_url
        try:
            if url.startswith(("redis://", "rediss://")):
                if self._redis is None:
                    import redis

                    self._redis = redis.Redis.from_url(
                        url, socket_timeout=0.5, socket_connect_timeout=0.5
                    )
                return "ok", int(self._redis.llen(QUEUE_NAME))
            with self.app.connection_for_read() as conn:
                conn.ensure_connection(max_retries=0, timeout=1)
                return "ok", None
        except Exception as err:
            return f"error: {type(err).__name__}: {err}"[:300], None

    # ---- sweeper ---------------------------------------------------------------------
    def _sweep_loop(self) -> None:
        while not self._halt.wait(SWEEP_EVERY_S):
            try:
                self.sweep()
            except Exception as err:
                reason = f"{type(err).__name__}: {err}"[:300]
                if reason != self._problem:
                    log.warning("queue sweeper: %s; trying again", reason)
                    self._problem = reason
            else:
                self._problem = None

    def sweep(self) -> dict[str, list[int]]:
        """One pass (see the module docstring). Returns the job ids acted on."""
        from trackvib.service.studies.settle import release_waves

        now = utcnow()
        grace = timedelta(seconds=self.settings.cancel_grace_s)
        wall = timedelta(seconds=self.settings.job_wall_time_s + HARD_LIMIT_MARGIN_S)
        out: dict[str, list[int]] = {"killed": [], "timed_out": [], "resent": [], "released": []}
        with session_scope(self.factory) as s:
            # first: a job whose lease ran out is nobody's (requeued, never failed or killed)
            requeued = lifecycle.recover(
                s, "the worker stopped renewing its lease", worker_dead=dead_here
            )["requeued"]
            running = s.scalars(
                select(JobRow).where(
                    JobRow.status == JobStatus.RUNNING, JobRow.lease_expires_at > now
                )
            ).all()
            for job in running:
                asked, started = job.cancel_requested_at, job.started_at
                if job.cancel_requested and asked is not None and now - asked > grace:
                    if lifecycle.finish(
                        s,
                        job.id,
                        job.worker_id,
                        JobStatus.CANCELLED,
                        "cancelled on request (worker stopped)",
                    ):
                        out["killed"].append(job.id)
                elif started is not None and now - started > wall:
                    lifecycle.fail(
                        job,
                        f"wall-time limit of {self.settings.job_wall_time_s:g} s exceeded "
                        "(TRACKVIB_JOB_WALL_TIME_S); worker stopped",
                    )
                    out["timed_out"].append(job.id)
            heartbeats.forget_stale_workers(s)
        with session_scope(self.factory) as s:
            released = release_waves(s, self.settings)
        for job_id in out["killed"] + out["timed_out"]:
            self.app.control.revoke(task_id(job_id), terminate=True, signal=signal.SIGKILL)
        resend = list(requeued) + self._lost_messages()
        for job_id in resend + released:
            self.notify_submitted(job_id)
        out["resent"] = resend
        out["released"] = released
        if any(v for k, v in out.items() if k != "released"):
            log.warning("queue sweeper: %s", out)
        return out

    def _lost_messages(self) -> list[int]:
        """Queued jobs untouched for STALE_QUEUED_S, if the broker holds fewer messages than
        there are of them (they are touched, so they are not sent again every pass)."""
        _, depth = self.broker_status()
        if depth is None:
            return []
        since = utcnow() - timedelta(seconds=STALE_QUEUED_S)
        with session_scope(self.factory) as s:
            stale = s.scalars(
                select(JobRow.id).where(
                    JobRow.status == JobStatus.QUEUED,
                    JobRow.cancel_requested.is_(False),
                    JobRow.updated_at < since,
                )
            ).all()
            if len(stale) <= depth:
                return []
            s.execute(
                update(JobRow)
                .where(JobRow.id.in_(stale), JobRow.status == JobStatus.QUEUED)
                .values(updated_at=utcnow())
                .execution_options(synchronize_session=False)
            )
        return list(stale)
