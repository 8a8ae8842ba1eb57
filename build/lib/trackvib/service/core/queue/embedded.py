"""Embedded queue: a supervisor thread in the API process keeps a pool of worker processes
alive, requeues jobs of workers that died, kills workers that ignore a cancel or run past
the wall-time limit, and releases the next wave of held study windows (the workers poll the
table, so a released window needs no message)."""

from __future__ import annotations

import contextlib
import logging
import multiprocessing as mp
import os
import signal
import socket
import threading
import time
from datetime import timedelta
from typing import Any

from sqlalchemy import select

from trackvib.service.core.db import (
    is_storage_error,
    make_engine,
    make_sessionmaker,
    session_scope,
    storage_reason,
)
from trackvib.service.core.models import JobRow, utcnow
from trackvib.service.core.queue import JobQueue
from trackvib.service.core.queue.worker import worker_id, worker_main
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import JobStatus

log = logging.getLogger("trackvib.queue")

SUPERVISE_EVERY_S = 0.25
MAX_BACKOFF_S = 10.0  # longest pause between database passes while the storage is down
KILL_MARGIN_S = 2.0  # beyond the wall-time limit before a silent worker is killed


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def dead_here(wid: str) -> bool:
    """True if ``wid`` is a "host:pid" worker of this host whose process no longer exists."""
    host, sep, pid = wid.rpartition(":")
    return bool(sep) and host == socket.gethostname() and pid.isdigit() and not pid_alive(int(pid))


class EmbeddedQueue(JobQueue):
    def __init__(self, settings) -> None:
        self.settings = settings
        self.ctx = mp.get_context("spawn")
        self.procs: list[Any] = []
        self._lock = threading.Lock()
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self.engine = make_engine(settings.database_url, settings.min_free_disk_mb)
        self.factory = make_sessionmaker(self.engine)
        self.recovered: dict[str, list[int]] = {}
        self._dead: dict[str, str] = {}  # worker id -> why, settled at the next database pass
        self.storage_problem: str | None = None  # the supervisor's, logged once per change
        self._db_backoff = 0.0
        self._next_db_pass = 0.0
        self._spawned_at: dict[int, float] = {}
        self._backoff: dict[int, float] = {}
        self._respawn_at: dict[int, float] = {}
        self._alive = 0

    # ---- lifecycle -------------------------------------------------------------------
    def start(self) -> None:
        # only jobs whose lease ran out, or whose worker (on this host) is gone: never the
        # jobs of a live worker, even one of another instance
        with session_scope(self.factory) as s:
            self.recovered = lifecycle.recover(
                s, "the service stopped while the job was running", worker_dead=dead_here
            )
        if any(self.recovered.values()):
            log.warning("recovered jobs at start-up: %s", self.recovered)
        if self.settings.workers <= 0:
            return
        with self._lock:
            self.procs = [self._spawn(i) for i in range(self.settings.workers)]
            self._alive = len(self.procs)
        self._thread = threading.Thread(
            target=self._supervise, name="trackvib-supervisor", daemon=True
        )
        self._thread.start()

    def stop(self, timeout: float = 10.0) -> None:
        self._halt.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        deadline = time.monotonic() + timeout
        with self._lock:
            procs = list(self.procs)
        for p in procs:  # SIGTERM: a worker puts its running job back in the queue and exits
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=max(0.1, deadline - time.monotonic()))
        for p in procs:
            if p.is_alive():
                p.kill()
                p.join(timeout=2)
        ids = [worker_id(p.pid) for p in procs]
        if ids:  # an orderly stop costs no attempt
            with session_scope(self.factory) as s:
                lifecycle.requeue_running(
                    s, "the service stopped", worker_ids=ids, refund_attempt=True
                )
        self.engine.dispose()

    def _spawn(self, index: int):
        guard = self.engine.storage_guard
        p = self.ctx.Process(
            target=worker_main,
            args=(
                self.settings.model_dump(mode="json"),
                os.getpid(),
                guard.identity if guard is not None else None,
            ),
            name=f"trackvib-worker-{index}",
            daemon=True,
        )
        p.start()
        self._spawned_at[index] = time.monotonic()
        log.info("started worker %s (pid %s)", index, p.pid)
        return p

    # ---- interface -------------------------------------------------------------------
    def notify_submitted(self, job_id: int) -> None:  # workers poll the table
        return None

    def notify_cancel(self, job_id: int) -> None:  # the worker sees the flag; supervisor backs up
        return None

    def status(self) -> dict[str, Any]:
        # never blocks: the supervisor keeps the count (it may lag a pass, 0.25 s)
        procs = list(self.procs)
        return {
            "backend": "embedded",
            "workers_configured": self.settings.workers,
            "workers_alive": self._alive,
            "worker_pids": [p.pid for p in procs],
        }

    # ---- supervision -----------------------------------------------------------------
    def _supervise(self) -> None:
        while not self._halt.wait(SUPERVISE_EVERY_S):
            try:
                self._check_workers()
            except Exception:
                log.exception("supervisor: checking the worker processes failed")
            if time.monotonic() < self._next_db_pass:
                continue
            try:
                self._settle_dead()
                self._recover_expired()  # first: a job whose lease ran out is nobody's
                self._check_jobs()
                self._release_waves()
            except Exception as err:
                self._db_failed(err)
            else:
                self._db_ok()

    def _db_failed(self, err: Exception) -> None:
        """Back off (doubling up to MAX_BACKOFF_S) and log once per change of the problem."""
        reason = storage_reason(err) if is_storage_error(err) else repr(err)
        if reason != self.storage_problem:
            if is_storage_error(err):
                log.error("supervisor: storage unavailable (%s); retrying with back-off", reason)
            else:
                log.exception("supervisor pass failed; retrying with back-off")
            self.storage_problem = reason
        self._db_backoff = min(MAX_BACKOFF_S, max(SUPERVISE_EVERY_S, 2 * self._db_backoff))
        self._next_db_pass = time.monotonic() + self._db_backoff

    def _db_ok(self) -> None:
        if self.storage_problem is not None:
            log.warning("supervisor: storage is back")
        self.storage_problem, self._db_backoff, self._next_db_pass = None, 0.0, 0.0

    def _settle_dead(self) -> None:
        """Requeue the jobs of dead workers (kept until the database takes the write)."""
        for wid, why in list(self._dead.items()):
            with session_scope(self.factory) as s:
                lifecycle.requeue_running(s, why, worker_ids=[wid])
            self._dead.pop(wid, None)

    def _recover_expired(self) -> None:
        """Requeue running jobs whose lease ran out, whatever the state of their worker (it
        died, or dropped the job while the storage was down, or the service that ran them is
        gone): a live worker that lost a lease holds that job no longer."""
        with session_scope(self.factory) as s:
            out = lifecycle.recover(s, "the worker stopped renewing its lease")
        if any(out.values()):
            log.warning("requeued jobs whose lease ran out: %s", out)

    def _release_waves(self) -> None:
        """Move held study windows into the queue as it has room (studies/settle.py)."""
        from trackvib.service.studies.settle import release_waves

        with session_scope(self.factory) as s:
            release_waves(s, self.settings)

    def _check_workers(self) -> None:
        """Find dead workers, settle their jobs (outside the lock: a database write may wait),
        then respawn them, slowly if they keep dying right after start."""
        now = time.monotonic()
        with self._lock:
            dead = [
                (i, p)
                for i, p in enumerate(self.procs)
                if not p.is_alive() and not getattr(p, "_trackvib_handled", False)
            ]
            self._alive = sum(1 for p in self.procs if p.is_alive())
        for i, p in dead:
            self._worker_died(p.pid, p.exitcode)
            p._trackvib_handled = True
            lived = now - self._spawned_at.get(i, 0.0)
            self._backoff[i] = (
                min(30.0, max(1.0, 2 * self._backoff.get(i, 0.5))) if lived < 5 else 0.0
            )
            self._respawn_at[i] = now + self._backoff[i]
        if self._halt.is_set():
            return
        with self._lock:
            for i, p in enumerate(self.procs):
                if getattr(p, "_trackvib_handled", False) and now >= self._respawn_at.get(i, 0):
                    self.procs[i] = self._spawn(i)
            self._alive = sum(1 for p in self.procs if p.is_alive())

    def _worker_died(self, pid: int, exitcode: int | None) -> None:
        """Note a dead worker; its job is requeued now, or at the next database pass if the
        storage is down (meanwhile its lease runs out, so it is not shown as running)."""
        log.warning("worker pid %s exited with code %s", pid, exitcode)
        self._dead[worker_id(pid)] = f"worker process {pid} died (exit code {exitcode})"
        with contextlib.suppress(Exception):
            self._settle_dead()

    def _kill(self, pid: int) -> None:
        with self._lock:
            owned = any(p.pid == pid and p.is_alive() for p in self.procs)
        if owned:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)

    def _check_jobs(self) -> None:
        """Kill a worker that ignored a cancel for TRACKVIB_CANCEL_GRACE_S, or fail its job and
        kill it past the wall-time limit: only for a job it holds (a live lease; a job whose
        lease ran out was requeued first, and its worker is never killed for it)."""
        now = utcnow()
        grace = timedelta(seconds=self.settings.cancel_grace_s)
        wall = timedelta(seconds=self.settings.job_wall_time_s + KILL_MARGIN_S)
        with self._lock:
            pids = {worker_id(p.pid): p.pid for p in self.procs}
        to_kill: list[int] = []
        with session_scope(self.factory) as s:
            for job in s.scalars(
                select(JobRow).where(
                    JobRow.status == JobStatus.RUNNING,
                    JobRow.worker_id.in_(list(pids)),
                    JobRow.lease_expires_at > now,
                )
            ).all():
                pid = pids[job.worker_id]
                asked, started = job.cancel_requested_at, job.started_at
                if job.cancel_requested and asked is not None and now - asked > grace:
                    to_kill.append(pid)  # marked cancelled when found dead
                elif started is not None and now - started > wall:
                    lifecycle.fail(
                        job,
                        f"wall-time limit of {self.settings.job_wall_time_s:g} s exceeded "
                        "(TRACKVIB_JOB_WALL_TIME_S); worker stopped",
                    )
                    to_kill.append(pid)
        for pid in to_kill:
            self._kill(pid)
