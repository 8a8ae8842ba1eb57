"""Embedded worker process: claims queued jobs from the database and runs each with
:func:`trackvib.service.jobs.run.run_job`.

Runs in a separate process (multiprocessing 'spawn'), so a solver crash or a runaway job
cannot take the API down. Its identity on the job rows is ``"host:pid"``."""

from __future__ import annotations

import logging
import os
import resource
import signal
import socket
import time

from trackvib.service.core.db import (
    is_storage_error,
    make_engine,
    make_sessionmaker,
    session_scope,
    storage_reason,
)
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.run import LOST, run_job

log = logging.getLogger("trackvib.worker")

# RLIMIT_AS: what the warmed-up worker already maps (numba/LLVM, numpy, BLAS buffers, thread
# arenas: about 0.6 GB here, more on machines with many cores) + the job limit + headroom for
# interpreter and allocator slack (512 MB: assumed; a normal job runs under it, see the tests).
ADDRESS_SPACE_HEADROOM_MB = 512.0
MAX_BACKOFF_S = 5.0


def mapped_bytes() -> int:
    """This process's current virtual size (VmSize), 0 where /proc is not available."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0


def address_space_limit_bytes(max_job_memory_mb: float, in_use_bytes: int = 0) -> int:
    """The RLIMIT_AS of a worker process mapping ``in_use_bytes``: plus the job memory limit
    (TRACKVIB_MAX_JOB_MEMORY_MB) plus headroom."""
    return in_use_bytes + int((max_job_memory_mb + ADDRESS_SPACE_HEADROOM_MB) * 2**20)


def limit_memory(max_job_memory_mb: float) -> int | None:
    """Cap this process's address space (RLIMIT_AS) at what it maps now plus the job limit
    plus headroom, so one job cannot take the machine; a job beyond it gets MemoryError and
    fails with that message. Call it after the solver's warm-up. Returns the limit, or None if
    the hard limit is already lower."""
    want = address_space_limit_bytes(max_job_memory_mb, mapped_bytes())
    _soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY and hard < want:
        return None
    resource.setrlimit(resource.RLIMIT_AS, (want, hard))
    return want


def worker_id(pid: int | None = None) -> str:
    """The identity of the worker process ``pid`` (default: this one) on this host."""
    return f"{socket.gethostname()}:{os.getpid() if pid is None else pid}"


class Worker:
    def __init__(self, settings, parent_pid: int, db_identity=None) -> None:
        self.settings = settings
        self.parent_pid = parent_pid
        self.worker_id = worker_id()
        self.engine = make_engine(settings.database_url, settings.min_free_disk_mb, db_identity)
        self.factory = make_sessionmaker(self.engine)
        self.storage_problem: str | None = None  # logged once per change
        self.backoff_s = 0.0

    terminated = False

    def should_stop(self) -> bool:
        """Stop: an orderly one (SIGTERM), or the service process is gone."""
        return Worker.terminated or self.orphaned()

    def orphaned(self) -> bool:
        """True if the service process that started this worker is gone (it crashed, or was
        killed with kill -9): not an orderly stop, so the running job's attempt counts."""
        return os.getppid() != self.parent_pid

    dropped = False  # the last job ended LOST: the rows may still name this worker

    def release_dropped(self) -> bool:
        """Put back in the queue the job this worker dropped (``run_job`` returned LOST: e.g.
        its outcome could not be stored while the storage was down, so the row still names
        this worker): it holds no job now, and does not wait for the lease to run out. The
        attempt counts. True once done (False: the storage is still down; back off)."""
        try:
            with session_scope(self.factory) as s:
                lifecycle.requeue_running(
                    s,
                    "the worker dropped the job while the storage was unavailable",
                    worker_ids=[self.worker_id],
                )
        except Exception as err:
            self._storage_failed(err)
            return False
        self.dropped = False
        return True

    def _storage_failed(self, err: Exception) -> None:
        """Back off (doubling up to MAX_BACKOFF_S); log once per change of the reason."""
        reason = storage_reason(err) if is_storage_error(err) else repr(err)
        if reason != self.storage_problem:
            log.warning("cannot claim jobs: %s", reason)
            self.storage_problem = reason
        self.backoff_s = min(MAX_BACKOFF_S, max(self.settings.poll_interval_s, 2 * self.backoff_s))

    def claim(self) -> int | None:
        """The id of the job this worker just moved to running, or None."""
        try:
            with session_scope(self.factory) as s:
                job_id = lifecycle.claim_next(s, self.worker_id, self.settings.lease_seconds)
        except Exception as err:  # storage down: back off, log once per change
            self._storage_failed(err)
            return None
        if self.storage_problem is not None:
            log.warning("claiming jobs again")
            self.storage_problem, self.backoff_s = None, 0.0
        return job_id

    def run_forever(self) -> None:
        while not self.should_stop():
            job_id = None if self.dropped and not self.release_dropped() else self.claim()
            if job_id is None:
                time.sleep(max(self.settings.poll_interval_s, self.backoff_s))
                continue
            status = run_job(
                job_id,
                self.factory,
                self.worker_id,
                wall_time_s=self.settings.job_wall_time_s,
                should_stop=lambda: Worker.terminated,
                service_lost=self.orphaned,
                lease_s=self.settings.lease_seconds,
            )
            self.dropped = status == LOST
            log.info("job %s: %s", job_id, status)


def worker_main(settings_data: dict, parent_pid: int, db_identity=None) -> None:
    """Entry point of a worker process."""
    from trackvib.service.core.settings import Settings

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the parent, which stops us

    def _term(_sig, _frame) -> None:  # orderly stop: the running job goes back to the queue
        Worker.terminated = True

    signal.signal(signal.SIGTERM, _term)
    settings = Settings(**settings_data)
    logging.basicConfig(
        level=settings.log_level.upper(),
        format=f"%(asctime)s worker[{os.getpid()}] %(levelname)s %(message)s",
    )
    try:  # import, and load or compile the numba kernels, before the first job
        from trackvib.service.core import solver_adapter

        solver_adapter.warm_up()
    except Exception:
        log.exception("solver import failed; jobs will fail with the reason")
    limit = limit_memory(settings.max_job_memory_mb)  # after the warm-up's own mappings
    log.info("address space limit %s MB", None if limit is None else limit // 2**20)
    Worker(settings, parent_pid, db_identity).run_forever()
