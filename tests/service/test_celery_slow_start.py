"""A Celery pool process that is slow to start (a loaded machine) is waited for, not killed
(issue 19 item 17).

On a 2-core box at load 12 the solver warm-up of a new pool process took 19 s; Celery's
default ``worker_proc_alive_timeout`` (4 s) killed every replacement pool process before it
reported up, and started another, forever: the worker never ran a job again. Here every pool
process start is slowed beyond those 4 s by a ``worker_process_init`` receiver (loaded from a
``sitecustomize`` on the workers' path), the pool process is killed once after a job (so
Celery must start a replacement), and the next job has to run on the replacement."""

from __future__ import annotations

import os
import signal

import pytest

from .conftest import BACKEND, QUICK, backend_service

SLOW_START_S = 8.0  # twice Celery's default worker_proc_alive_timeout (4 s)

SITECUSTOMIZE = f"""
import time

from celery import signals


@signals.worker_process_init.connect
def _slow_start(**_kw):  # a pool process starting on a loaded machine
    time.sleep({SLOW_START_S})
"""


@pytest.mark.e2e
def test_a_pool_process_slow_to_start_is_waited_for(request, tmp_path):
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(SITECUSTOMIZE)
    path = os.pathsep.join([str(hook), str(BACKEND), os.environ.get("PYTHONPATH", "")])
    with backend_service("celery", request, tmp_path, workers=1, PYTHONPATH=path) as svc:
        first = svc.wait_done(svc.submit(QUICK, label="slow start 1")["id"], timeout=300)
        assert first["status"] == "succeeded", first
        pid = int(first["worker_id"].rpartition(":")[2])
        os.kill(pid, signal.SIGKILL)  # Celery has to start a new pool process
        second = svc.wait_done(svc.submit(QUICK, label="slow start 2")["id"], timeout=300)
        assert second["status"] == "succeeded", second
        assert second["worker_id"] != first["worker_id"]  # run by the replacement
        assert second["attempts"] == 1
        log = svc.workers_group.logs()
        assert "Timed out waiting for UP message" not in log, log[-3000:]
