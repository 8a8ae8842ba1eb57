"""The work of one calibration job (issue 22): the measurement fitted through the solver seam
(``solver_adapter.calibrate_deflection`` or ``calibrate_acceleration``), watched as a
simulation is (lease heartbeat, progress, cancel, shutdown, wall time: service/jobs/watch.py),
the fit stored on the
calibration row. service/jobs/run.py's ``run_job`` hands a calibration job to
:func:`run_calibration`, so it runs on either queue backend."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from trackvib.service.calibrations import store as calibrations
from trackvib.service.core import solver_adapter
from trackvib.service.core.db import is_storage_error, session_scope
from trackvib.service.core.models import JobRow
from trackvib.service.jobs import lifecycle, watch
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.measurements import store as measurements

log = logging.getLogger("trackvib.worker")


def is_calibration(factory: sessionmaker[Session], job_id: int) -> bool:
    """Whether job ``job_id`` is a calibration's (False for an unknown job)."""
    with session_scope(factory) as s:
        kind = s.scalar(select(JobRow.kind).where(JobRow.id == job_id))
    return kind == calibrations.JOB_KIND


def _inputs(s: Session, job_id: int) -> dict[str, Any]:
    """What the fit runs on: the inputs fixed at submit, the request and the measured arrays."""
    row = calibrations.of_job(s, job_id)
    if row is None:
        raise ValueError(f"job {job_id} has no calibration")
    data = measurements.get_with_data(s, row.measurement_id)
    if data is None:
        raise ValueError(f"measurement {row.measurement_id} of calibration {row.id} is gone")
    cols = measurements.unpack(data)
    return {**row.inputs, "request": dict(row.request), "columns": cols}


def _fit(inputs: dict[str, Any], progress: Callable[[float], None]) -> dict[str, Any]:
    req, fields, cols = inputs["request"], inputs["fields"], inputs["columns"]
    bounds = {k: (b["low"], b["high"]) for k, b in (req.get("bounds") or {}).items()}
    if inputs["kind"] == "axle_box_acceleration":
        return solver_adapter.calibrate_acceleration(
            inputs["track"],
            inputs["sections"],
            cols,
            fields,
            inputs.get("profile"),
            req["parameters"],
            inputs["edges_m"],
            bounds=bounds or None,
            smoothing=req.get("smoothing"),
            progress=progress,
        )
    if inputs["kind"] != "loaded_deflection":
        raise ValueError(f"no calibration from {inputs['kind']} measurements is implemented yet")
    return solver_adapter.calibrate_deflection(
        inputs["track"],
        inputs["sections"],
        cols["chainage_m"],
        cols["deflection_mm"],
        fields["axle_load_kN"],
        req["parameters"],
        inputs["edges_m"],
        bounds=bounds or None,
        smoothing=req.get("smoothing"),
        speed_kmh=fields.get("speed_kmh"),
        progress=progress,
    )


def run_calibration(
    job_id: int,
    factory: sessionmaker[Session],
    worker_id: str,
    *,
    wall_time_s: float,
    stops: tuple[Callable[[], bool], Callable[[], bool]],
    lease_s: float = lifecycle.DEFAULT_LEASE_S,
) -> str:
    """Run calibration job ``job_id`` as ``worker_id`` (``run_job``'s contract: the same stops
    and outcomes): mark it running, fit, store the fit on the calibration and mark the job
    succeeded; or failed / cancelled / requeued. Returns the job's new status, or
    ``"requeued"`` / ``"lost"``."""
    with session_scope(factory) as s:
        if not lifecycle.start(s, job_id, worker_id, lease_s):
            return watch.LOST
        try:
            inputs = _inputs(s, job_id)
        except ValueError as err:
            lifecycle.fail(s.get(JobRow, job_id), str(err))
            return JobStatus.FAILED.value
    try:
        with watch.Heartbeat(factory, job_id, worker_id, lease_s) as beat:
            progress = watch.progress_callback(
                factory,
                job_id,
                worker_id,
                wall_time_s=wall_time_s,
                stops=stops,
                lease_s=lease_s,
                beat=beat,
            )
            return _run(job_id, factory, worker_id, inputs, progress, wall_time_s)
    except Exception as err:
        if not is_storage_error(err):
            raise
        log.warning("job %s: storage unavailable (%s); left to its lease", job_id, err)
        return watch.LOST


def _run(job_id, factory, worker_id, inputs, progress, wall_time_s) -> str:
    try:
        result = watch.clean_json(_fit(inputs, progress))
    except watch.Stop as stop:
        return watch.stopped(factory, job_id, worker_id, stop, wall_time_s)
    except Exception as err:  # the fit refused its input, or failed: the job fails, saying why
        name = type(err).__name__
        log.info("calibration job %s failed: %s: %s", job_id, name, err)
        detail = str(err) if isinstance(err, ValueError) else f"{name}: {err}"
        return watch.finish(factory, job_id, worker_id, JobStatus.FAILED, detail)
    with session_scope(factory) as s:
        job = s.get(JobRow, job_id)
        if job is None or not lifecycle.holds(s, job_id, worker_id):
            return watch.LOST
        row = calibrations.of_job(s, job_id)
        row.result = result
        lifecycle.succeed(job)
        s.flush()
        return JobStatus.SUCCEEDED.value
