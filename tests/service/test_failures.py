"""Failed jobs, crashed workers and a crashed service."""

from __future__ import annotations

import contextlib
import os
import signal
import sqlite3
import time

import pytest

from .conftest import QUICK, Service, long_scenario, wait_for

pytestmark = pytest.mark.e2e  # each test starts its own `trackvib serve`

# Passes validation, fails in the solver: a wheel dropped onto the unloaded track with only two
# Newton iterations allowed per step cannot converge on the contact equations.
NEWTON_FAILS = {
    **QUICK,
    "vehicle": {
        "type": "single_wheel",
        "mass_kg": 900,
        "static_load_kN": 100,
        "wheel_radius_m": 0.45,
    },
    "initial_state": "unloaded",
    "solver": {"max_newton_iterations": 2, "newton_tolerance_m": 1e-14},
}


def test_solver_error_fails_job_with_its_message(service):
    assert service.client.post("/scenarios/validate", json=NEWTON_FAILS).status_code == 200
    job = service.submit(NEWTON_FAILS, label="newton-fails")
    done = service.wait_done(job["id"])
    assert done["status"] == "failed"
    assert "Newton-Raphson did not converge in 2 iterations" in done["error"], done["error"]
    assert "t = " in done["error"]  # the solver says when and where
    r = service.client.get(f"/jobs/{job['id']}/result")
    assert r.status_code == 409 and "failed" in r.json()["detail"][0]["msg"]
    assert service.client.get("/alerts", params={"job_id": job["id"]}).json()["total"] == 0


def test_killed_worker_job_is_requeued_and_completes(service):
    job = service.submit(long_scenario(3.0), label="kill-worker")
    running = wait_for(
        "the job to run",
        lambda: (j := service.job(job["id"]))["status"] == "running" and j["progress"] > 0.05 and j,
    )
    os.kill(running["worker_pid"], signal.SIGKILL)
    done = service.wait_done(job["id"])
    assert done["status"] == "succeeded", done
    assert done["attempts"] == 2
    assert done["worker_pid"] != running["worker_pid"]
    assert service.client.get(f"/jobs/{job['id']}/result").status_code == 200
    wait_for(
        "the pool to be whole again",
        lambda: service.client.get("/health").json()["workers_alive"] == 2,
    )


def test_service_crash_requeues_running_jobs_and_loses_nothing(fresh_db):
    svc = Service(fresh_db, workers=2).start()
    try:
        before = svc.submit(QUICK, label="before-crash")
        assert svc.wait_done(before["id"])["status"] == "succeeded"
        alerts_before = svc.client.get("/alerts").json()["total"]
        # long enough that both run at once whichever worker starts first
        running = [svc.submit(long_scenario(8.0, speed_kmh=20), label="crash") for _ in range(2)]
        queued = svc.submit(QUICK, label="crash-queued")
        wait_for(
            "both long jobs to run",
            lambda: all(
                (j := svc.job(r["id"]))["status"] == "running" and j["progress"] > 0.05
                for r in running
            ),
        )
        svc.crash()  # SIGKILL the server and its workers

        svc.start()  # same database
        for r in running:
            done = svc.wait_done(r["id"])
            assert done["status"] == "succeeded", done
            assert done["attempts"] == 2
        assert svc.wait_done(queued["id"])["status"] == "succeeded"
        assert svc.job(queued["id"])["attempts"] == 1
        # nothing else lost: the earlier job, its result and alerts are all still there
        assert svc.job(before["id"])["status"] == "succeeded"
        assert svc.client.get(f"/jobs/{before['id']}/result").status_code == 200
        assert svc.client.get("/alerts").json()["total"] >= alerts_before
        assert svc.client.get("/jobs").json()["total"] == 4
    finally:
        svc.stop()


def test_max_attempts_exhausted_fails_job(fresh_db):
    svc = Service(fresh_db, workers=1, TRACKVIB_MAX_ATTEMPTS="1").start()
    try:
        job = svc.submit(long_scenario(3.0))
        running = wait_for(
            "the job to run",
            lambda: (j := svc.job(job["id"]))["status"] == "running" and j["progress"] > 0.05 and j,
        )
        os.kill(running["worker_pid"], signal.SIGKILL)
        done = svc.wait_done(job["id"])
        assert done["status"] == "failed"
        assert "died" in done["error"] and "gave up after 1 attempt" in done["error"]
    finally:
        svc.stop()


def test_wall_time_limit_fails_the_job(fresh_db):
    # 3 s of wall time: far less than the 20 s scenario needs, far more than QUICK needs even
    # on a loaded machine.
    svc = Service(fresh_db, workers=1, TRACKVIB_JOB_WALL_TIME_S="3").start()
    try:
        job = svc.submit(long_scenario(20.0, speed_kmh=10))
        done = svc.wait_done(job["id"])
        assert done["status"] == "failed" and "wall-time limit of 3 s" in done["error"]
        quick = svc.wait_done(svc.submit(QUICK)["id"])  # the worker carries on
        assert quick["status"] == "succeeded"
    finally:
        svc.stop()


def test_unresponsive_worker_is_killed_on_cancel(fresh_db):
    """A worker that cannot answer (SIGSTOP: as if stuck inside the solver) is killed by the
    supervisor after the cancel grace period (2 s here, well inside the 30 s lease, so the
    worker still holds the job); the job ends cancelled and the pool recovers."""
    service = Service(fresh_db, workers=2, TRACKVIB_CANCEL_GRACE_S="2").start()
    try:
        _kill_unresponsive_worker_on_cancel(service)
    finally:
        service.stop()


def _kill_unresponsive_worker_on_cancel(service: Service) -> None:
    job = service.submit(long_scenario(3.0), label="stuck")
    running = wait_for(
        "the job to run",
        lambda: (j := service.job(job["id"]))["status"] == "running" and j["progress"] > 0.05 and j,
    )
    pid = running["worker_pid"]
    # freeze it inside the solver, not inside one of its short database writes (a process
    # frozen while holding SQLite's write lock would block every writer, which is not the
    # situation under test): stop, check the lock is free, else let it run a moment and retry
    # (until a deadline: a count of tries ran out on a loaded box, and the test went on with
    # the worker not frozen)
    deadline = time.monotonic() + 120
    while True:
        os.kill(pid, signal.SIGSTOP)
        try:
            with sqlite3.connect(service.db_path, timeout=0.2) as con:
                con.execute("BEGIN IMMEDIATE")
                con.rollback()
            break
        except sqlite3.OperationalError:
            os.kill(pid, signal.SIGCONT)
            if time.monotonic() > deadline:
                raise AssertionError("the worker never paused outside a database write") from None
            time.sleep(0.03)
    try:
        assert service.client.post(f"/jobs/{job['id']}/cancel").status_code == 200
        done = service.wait_done(job["id"], timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGCONT)
    assert done["status"] == "cancelled" and f"worker process {pid} died" in done["error"], done
    wait_for(
        "the pool to be whole again",
        lambda: service.client.get("/health").json()["workers_alive"] == 2,
    )
    quick = service.wait_done(service.submit(QUICK)["id"])
    assert quick["status"] == "succeeded"


def test_graceful_stop_requeues_running_job_without_using_an_attempt(fresh_db):
    svc = Service(fresh_db, workers=1).start()
    try:
        job = svc.submit(long_scenario(3.0))
        wait_for(
            "the job to run",
            lambda: (j := svc.job(job["id"]))["status"] == "running" and j["progress"] > 0.05,
        )
        svc.stop()  # SIGTERM to the server: it stops its workers
        assert svc.proc.returncode in (0, -signal.SIGTERM)  # uvicorn re-raises the signal
        with sqlite3.connect(fresh_db) as con:
            status, attempts = con.execute(
                "SELECT status, attempts FROM jobs WHERE id = ?", (job["id"],)
            ).fetchone()
        assert (status, attempts) == ("queued", 0)
        svc.start()
        done = svc.wait_done(job["id"])
        assert done["status"] == "succeeded" and done["attempts"] == 1
    finally:
        svc.stop()
