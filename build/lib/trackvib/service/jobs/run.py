"""The work of one job, from start to result: :func:`run_job`.

Queue-agnostic: the embedded worker process calls it for each job it claims, and a Celery
task can call it unchanged (with its task id as ``worker_id``). Every status change goes
through :mod:`trackvib.service.jobs.lifecycle`."""

from __future__ import annotations

import contextlib
import logging
import traceback
from collections.abc import Callable
from typing import Any

from sqlalchemy.orm import Session, sessionmaker

from trackvib.service.alerts import lifecycle as alerts
from trackvib.service.core.db import is_storage_error, session_scope
from trackvib.service.core.models import JobRow
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.jobs.store import store_result
from trackvib.service.jobs.watch import (
    LOST,
    Heartbeat,
    _Stop,
    clean_json,
    progress_callback,
    stopped,
)
from trackvib.service.jobs.watch import finish as finish_job

log = logging.getLogger("trackvib.worker")


def _solver():
    from trackvib.service.core import solver_adapter

    return solver_adapter.solver()


def run_job(
    job_id: int,
    factory: sessionmaker[Session],
    worker_id: str,
    *,
    wall_time_s: float,
    should_stop: Callable[[], bool] = lambda: False,
    solver: Any = None,
    lease_s: float = lifecycle.DEFAULT_LEASE_S,
    service_lost: Callable[[], bool] = lambda: False,
) -> str:
    """Run job ``job_id`` as ``worker_id``: mark it running (unless this worker already
    claimed it), simulate with progress and cancel polling, store the result, its checks
    and alerts, and mark it succeeded; or failed / cancelled with the reason.

    ``should_stop()`` true (worker shutting down) puts the job back in the queue without
    counting the attempt; ``service_lost()`` true (the service process that started the
    worker crashed or was killed) puts it back counting the attempt, so a job that crashes
    the service is not retried forever (failed once its attempts are used up). ``solver``
    (default: the solver adapter) has ``simulate(scenario, progress=)`` and
    ``flatten_histories(histories)``. The job's lease (``lease_s``) is
    renewed by a heartbeat thread and every progress write. While the database cannot be
    written the run goes on (progress is not written); if the outcome cannot be stored
    either, the job is left to its lease (requeued once the storage is back). Returns the
    job's new status, or ``"requeued"`` / ``"lost"``. A calibration job (``kind``) is run by
    service/calibrations/run.py under the same rules."""
    from trackvib.service.calibrations.run import is_calibration, run_calibration

    if is_calibration(factory, job_id):
        return run_calibration(
            job_id,
            factory,
            worker_id,
            wall_time_s=wall_time_s,
            stops=(should_stop, service_lost),
            lease_s=lease_s,
        )
    with session_scope(factory) as s:
        if not lifecycle.start(s, job_id, worker_id, lease_s):
            return LOST
        job = s.get(JobRow, job_id)
        scenario, study_id = dict(job.scenario.data), job.study_id
    try:
        with Heartbeat(factory, job_id, worker_id, lease_s) as beat:
            outcome = _run(
                job_id,
                factory,
                worker_id,
                scenario,
                wall_time_s,
                (should_stop, service_lost),
                solver,
                lease_s,
                beat,
            )
    except Exception as err:
        if not is_storage_error(err):
            raise
        log.warning("job %s: storage unavailable (%s); left to its lease", job_id, err)
        return LOST
    if study_id is not None and outcome in lifecycle.FINAL:
        from trackvib.service.studies.settle import settle_quietly

        settle_quietly(factory, study_id)
    return outcome


def _failure_detail(job_id: int, err: Exception) -> str:
    """The failed job's error text: the solver's message, the exception's name otherwise,
    what to do about memory, and (not a solver or scenario error) the traceback's end. Call
    it while ``err`` is being handled."""
    name = type(err).__name__
    msg = str(err) or repr(err)
    log.info("job %s failed: %s: %s", job_id, name, msg)
    detail = msg if name == "SolverError" else f"{name}: {msg}"
    if isinstance(err, MemoryError):
        detail = (
            f"out of memory: the job exceeded the worker's memory limit "
            f"(TRACKVIB_MAX_JOB_MEMORY_MB plus headroom): {detail}"
        )
    if name not in ("SolverError", "ScenarioError"):
        detail += "\n" + "".join(traceback.format_exc(limit=5))[-2000:]
    return detail


def _run(job_id, factory, worker_id, scenario, wall_time_s, stops, solver, lease_s, beat):
    progress = progress_callback(
        factory, job_id, worker_id, wall_time_s=wall_time_s, stops=stops, lease_s=lease_s, beat=beat
    )

    def finish(status: str, error: str) -> str:
        return finish_job(factory, job_id, worker_id, status, error)

    try:
        s_mod = solver if solver is not None else _solver()
        result = s_mod.simulate(scenario, progress=progress)
        # Histories go to the packed float32 store only (NaN kept there): cleaning them as
        # JSON would copy every sample once more as a Python float.
        flat = s_mod.flatten_histories(result.histories or {})
        data = {k: clean_json(v) for k, v in result.to_dict().items() if k != "histories"}
        del result
    except _Stop as stop:  # cancelled, stopping, the service lost, the wall time, the lease
        return stopped(factory, job_id, worker_id, stop, wall_time_s)
    except Exception as err:  # the solver's own error: the job fails with its message
        return finish(JobStatus.FAILED, _failure_detail(job_id, err))
    try:
        return store_success(factory, job_id, worker_id, data, flat)
    except Exception as err:
        if is_storage_error(err):
            # e.g. the disk filled up: say so if the database still takes a small write
            with contextlib.suppress(Exception):
                return finish(JobStatus.FAILED, f"storing the result failed: {err}")
            raise
        log.exception("storing result of job %s failed", job_id)
        return finish(JobStatus.FAILED, f"storing the result failed: {type(err).__name__}: {err}")


def store_success(
    factory: sessionmaker[Session],
    job_id: int,
    worker_id: str,
    result: dict[str, Any],
    flat_histories: dict[str, Any],
) -> str:
    """Store result, checks and alerts and mark the job succeeded, all or nothing. Stores
    nothing (returns "lost") if the job is no longer this worker's."""
    with session_scope(factory) as s:
        job = s.get(JobRow, job_id)
        if job is None or not lifecycle.holds(s, job_id, worker_id):
            return LOST
        # a study's window is checked with the other windows when the study settles
        window = job.study_id is not None
        stored = store_result(s, job, result, flat_histories, evaluate=not window)
        alerts.raise_alerts(s, job_id, stored)
        lifecycle.succeed(job)
        s.flush()
        return JobStatus.SUCCEEDED.value
