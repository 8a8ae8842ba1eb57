"""Faults on the celery backend (PostgreSQL + Redis + two `trackvib worker` processes, all
real): a worker killed mid-job, the broker restarted mid-run, many jobs on two workers."""

from __future__ import annotations

import os
import signal

import pytest
from sqlalchemy import create_engine, text

from .conftest import QUICK, backend_service, long_scenario, wait_for

pytestmark = pytest.mark.e2e  # a real celery stack (backend_service)

FINAL = ("succeeded", "failed", "cancelled")
# Deadlines for awaited events (nothing asserts a duration): on a loaded 2-core box a pool
# process's start (the solver warm-up) was seen to take 19 s, and a quick job many seconds.
EVENT_DEADLINE_S = 300.0


@pytest.fixture(scope="module")
def celery_service(request, tmp_path_factory):
    # a short lease: a job of a lost machine is requeued within seconds
    with backend_service(
        "celery", request, tmp_path_factory.mktemp("faults"), TRACKVIB_LEASE_SECONDS="3"
    ) as svc:
        yield svc


def _running(svc, job_id: int, above: float = 0.05) -> dict:
    return wait_for(
        f"job {job_id} to run",
        lambda: (j := svc.job(job_id))["status"] == "running" and j["progress"] > above and j,
        timeout=EVENT_DEADLINE_S,
    )


def _worker_pid(svc, job_id: int) -> int:
    """The pool process running ``job_id`` (the job row's worker id is "host:pid")."""
    engine = create_engine(svc.database_url)
    try:
        with engine.connect() as con:
            wid = con.execute(text("SELECT worker_id FROM jobs WHERE id = :i"), {"i": job_id})
            return int(wid.scalar_one().rpartition(":")[2])
    finally:
        engine.dispose()


def test_pool_process_killed_mid_job_is_delivered_again(celery_service):
    svc = celery_service
    job = svc.submit(long_scenario(3.0), label="kill-child")
    _running(svc, job["id"], 0.1)
    os.kill(_worker_pid(svc, job["id"]), signal.SIGKILL)
    done = svc.wait_done(job["id"])
    assert done["status"] == "succeeded", done
    assert done["attempts"] == 2, done  # the killed attempt counts


def test_whole_worker_killed_mid_job_its_job_finishes_elsewhere(celery_service):
    svc = celery_service
    group = svc.workers_group
    job = svc.submit(long_scenario(3.0), label="kill-worker")
    _running(svc, job["id"], 0.1)
    pid = _worker_pid(svc, job["id"])
    index = next(i for i, p in enumerate(group.procs) if p.poll() is None and _owns(p.pid, pid))
    group.kill(index)  # the worker and its pool process: a machine lost
    done = svc.wait_done(job["id"])
    assert done["status"] == "succeeded" and done["attempts"] == 2, done
    group.start_one()  # two workers again for the next tests
    wait_for(
        "two live workers",
        lambda: svc.client.get("/health").json()["workers_alive"] == 2,
        timeout=EVENT_DEADLINE_S,
    )


def _owns(parent: int, child: int) -> bool:
    """True if ``child`` is ``parent`` or in its process group."""
    try:
        return child == parent or os.getpgid(child) == parent
    except ProcessLookupError:
        return False


def test_broker_restarted_mid_run_loses_nothing(celery_service, redis_server):
    svc = celery_service
    jobs = [svc.submit({**QUICK, "duration_s": 1.0}, label="broker-restart") for _ in range(4)]
    _running(svc, jobs[0]["id"], 0.0)
    redis_server.stop()
    health = svc.client.get("/health")
    assert health.status_code == 503 and health.json()["broker"].startswith("error"), health.text
    # a job submitted while the broker is down is stored and runs once it is back
    jobs.append(svc.submit({**QUICK, "duration_s": 0.3}, label="broker-restart"))
    redis_server.start()
    done = [svc.wait_done(j["id"], timeout=EVENT_DEADLINE_S) for j in jobs]
    assert [d["status"] for d in done] == ["succeeded"] * len(jobs), done
    assert svc.client.get("/health").json()["broker"] == "ok"


def _row(svc, job_id: int, columns: str):
    engine = create_engine(svc.database_url)
    try:
        with engine.connect() as con:
            return con.execute(
                text(f"SELECT {columns} FROM jobs WHERE id = :i"), {"i": job_id}
            ).one()
    finally:
        engine.dispose()


def test_cancel_reaches_a_running_task(celery_service):
    """The cancel stops the run (by the task at its next progress call, or by the sweeper's
    kill after TRACKVIB_CANCEL_GRACE_S): the job ends cancelled with its run unfinished. How
    soon is printed, not asserted (a duration depends on the machine's load)."""
    svc = celery_service
    job = svc.submit(long_scenario(12.0, speed_kmh=20), label="cancel-celery")
    _running(svc, job["id"], 0.02)
    assert svc.client.post(f"/jobs/{job['id']}/cancel").status_code == 200
    done = svc.wait_done(job["id"], timeout=EVENT_DEADLINE_S)
    assert done["status"] == "cancelled" and done["progress"] < 1.0, done
    assert done["error"].startswith("cancelled on request"), done
    assert svc.client.get(f"/jobs/{job['id']}/result").status_code == 409  # no result stored
    asked, finished = _row(svc, job["id"], "cancel_requested_at, finished_at")
    print(f"cancel honoured {(finished - asked).total_seconds():.2f} s after the request")


def _quick_jobs(svc, n: int, label: str) -> list[dict]:
    """Submit ``n`` quick jobs and wait for each to finish; the finished jobs."""
    jobs = [svc.submit({**QUICK, "duration_s": 0.2}, label=label) for _ in range(n)]
    return [svc.wait_done(j["id"], timeout=EVENT_DEADLINE_S) for j in jobs]


def _worker_group(job: dict) -> int | None:
    """The `trackvib worker` (process group) whose pool process ran ``job``."""
    return _pgid(int(job["worker_id"].rpartition(":")[2]))


def test_twenty_jobs_on_two_workers_each_finishes_once(celery_service):
    svc = celery_service
    done = _quick_jobs(svc, 20, "twenty")
    assert [d["status"] for d in done] == ["succeeded"] * 20
    assert [d["attempts"] for d in done] == [1] * 20
    ids = [d["id"] for d in done]
    engine = create_engine(svc.database_url)
    try:
        with engine.connect() as con:
            stored = con.execute(
                text(
                    "SELECT job_id, count(*) FROM results WHERE job_id = ANY(:ids) GROUP BY job_id"
                ),
                {"ids": ids},
            ).all()
    finally:
        engine.dispose()
    assert sorted(stored) == [(i, 1) for i in sorted(ids)]  # one result each: none ran twice
    # run by the workers' pool processes, never by the API process (it runs no simulation)
    groups = {p.pid for p in svc.workers_group.procs if p.poll() is None}
    assert len(groups) == 2
    for d in done:
        pid = int(d["worker_id"].rpartition(":")[2])
        assert pid != svc.proc.pid and _worker_group(d) in groups, d["worker_id"]
    # both workers take jobs: awaited (a loaded box may hand all twenty to one worker while
    # the other is descheduled), with four more quick jobs at a time until each has run one
    took = {_worker_group(d) for d in done}

    def both_took_jobs() -> bool:
        if not groups <= took:
            took.update(_worker_group(d) for d in _quick_jobs(svc, 4, "both"))
        return groups <= took

    wait_for("both workers to take jobs", both_took_jobs, timeout=EVENT_DEADLINE_S, interval=0)


def _pgid(pid: int) -> int | None:
    try:
        return os.getpgid(pid)
    except ProcessLookupError:
        return None
