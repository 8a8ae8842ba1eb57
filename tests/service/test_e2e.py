"""The whole path through HTTP: a real server process, real worker processes, the real solver;
once per queue backend (embedded + SQLite, and celery + PostgreSQL + Redis with two
`trackvib worker` processes)."""

from __future__ import annotations

import csv
import io
import statistics
import time

import pytest

from .conftest import (
    QUEUE_BACKENDS,
    QUICK,
    SOFT_BALLAST,
    backend_service,
    long_scenario,
    partial_limit_set,
    wait_for,
)

pytestmark = pytest.mark.e2e  # every test runs on a real stack (backend_service)


@pytest.fixture(scope="module", params=QUEUE_BACKENDS)
def service(request, tmp_path_factory):
    """This module's server, on each queue backend in turn."""
    with backend_service(request.param, request, tmp_path_factory.mktemp(request.param)) as svc:
        health = svc.client.get("/health").json()
        assert health["queue_backend"] == request.param, health
        yield svc


def test_submit_progress_result_checks_alerts_acknowledge_resolve(service):
    c = service.client
    scenario = long_scenario(3.0)
    job = service.submit(scenario, label="whole-path")
    assert job["status"] == "queued" and job["sections"] == ["T-OK", "T-WEAK", "T-END"]

    seen: list[float] = []
    deadline = time.monotonic() + 300
    while (j := service.job(job["id"]))["status"] in ("queued", "running"):
        assert time.monotonic() < deadline, f"job {job['id']} did not finish: {j}"
        if j["status"] == "running":
            seen.append(j["progress"])
        time.sleep(0.05)
    assert j["status"] == "succeeded", j
    assert j["progress"] == 1.0 and j["error"] is None and j["attempts"] == 1
    inside = sorted(set(p for p in seen if 0 < p < 1))
    print(f"progress values seen while running: {len(inside)} distinct, {inside[:5]}...")
    assert len(inside) >= 3, seen
    assert seen == sorted(seen), "progress never goes back"

    res = c.get(f"/jobs/{job['id']}/result").json()
    assert res["summary"]["max_rail_deflection_mm"] > 0
    assert {s["id"] for s in res["sections"]} == {"T-OK", "T-WEAK", "T-END"}
    assert res["inputs"]["track_length_m"] == 120 and len(res["inputs"]["sleeper_x_m"]) > 100
    assert res["run"]["steps"] == round(scenario["duration_s"] / scenario["time_step_s"])
    # one check per section and registered quantity (the default set holds them all)
    quantities = {
        q["name"] for q in c.get("/quantities").json()["items"] if q["applies_to"] == "response"
    }
    assert {"rail_deflection_mm", "wheel_rail_force_kN", "min_wheel_rail_force_kN"} <= quantities
    by = {(k["section_id"], k["quantity"]): k for k in res["checks"]}
    assert set(by) == {(s, q) for s in ("T-OK", "T-WEAK", "T-END") for q in quantities}
    weak = by[("T-WEAK", "rail_deflection_mm")]
    ok = by[("T-OK", "rail_deflection_mm")]
    assert weak["value"] > ok["value"]
    assert weak["level"] in ("intervention", "immediate_action"), weak
    assert ok["level"] is None, ok
    assert weak["limits"]["alert"] == 5.0 and weak["limits"]["intervention"] == 6.4
    force = by[("T-WEAK", "wheel_rail_force_kN")]
    assert force["limits"]["q_lim_kN"] == 190.0  # 90 kN + 100 kN static, under the 200 kN cap

    # every check at or above alert raised an alert on its section
    flagged = [k for k in res["checks"] if k["level"] is not None]
    alerts = c.get("/alerts", params={"section": "T-WEAK", "status": "open"}).json()
    mine = [a for a in alerts["items"] if a["job_id"] == job["id"]]
    assert len(mine) == len([k for k in flagged if k["section_id"] == "T-WEAK"]) >= 1
    assert {a["check_id"] for a in mine} <= {k["id"] for k in flagged}
    alert = next(a for a in mine if a["quantity"] == "rail_deflection_mm")
    assert alert["level"] == weak["level"] and "T-WEAK" in alert["message"]
    assert not [
        a
        for a in c.get("/alerts", params={"section": "T-OK"}).json()["items"]
        if a["job_id"] == job["id"]
    ]

    sec = c.get("/sections/T-WEAK").json()
    assert sec["worst_open_level"] in ("intervention", "immediate_action")
    assert sec["last_job"]["id"] == job["id"] and sec["label"] == "soft spot"
    assert sec["checks"]["total"] >= len(quantities)
    listed = {s["id"]: s for s in c.get("/sections").json()["items"]}
    assert "T-WEAK" in listed and "T-OK" in listed

    me = c.get("/auth/me").json()["name"]  # the user comes from the token, not the body
    r = c.post(
        f"/alerts/{alert['id']}/acknowledge", json={"by": "j.smith", "comment": "inspection booked"}
    )
    assert r.status_code == 200 and r.json()["status"] == "acknowledged"
    assert r.json()["acknowledged_by"] == me != "j.smith"
    assert c.post(f"/alerts/{alert['id']}/acknowledge", json={"by": "x"}).status_code == 409
    r = c.post(f"/alerts/{alert['id']}/resolve", json={"comment": "tamped"})
    assert r.status_code == 200 and r.json()["status"] == "resolved"
    assert r.json()["resolved_by"] == me and r.json()["resolved_at"]
    assert c.post(f"/alerts/{alert['id']}/resolve").status_code == 409
    resolved = c.get("/alerts", params={"status": "resolved", "section": "T-WEAK"}).json()
    assert alert["id"] in [a["id"] for a in resolved["items"]]

    # filters and pagination
    lst = c.get("/jobs", params={"label": "whole-path"}).json()
    assert lst["total"] == 1 and lst["items"][0]["id"] == job["id"]
    # the label filter is a case-insensitive substring match; % and _ are literal
    assert [j["id"] for j in c.get("/jobs", params={"label": "HOLE-PA"}).json()["items"]] == [
        job["id"]
    ]
    assert c.get("/jobs", params={"label": "%"}).json()["total"] == 0
    assert lst["items"][0]["worst_level"] == service.job(job["id"])["worst_level"]
    assert lst["items"][0]["worst_level"] in ("intervention", "immediate_action")
    assert c.get("/jobs", params={"section": "T-WEAK", "status": "succeeded"}).json()["total"] >= 1
    assert c.get("/jobs", params={"limit": 1}).json()["items"].__len__() == 1

    # histories: decimated with peaks kept, envelopes, CSV
    full = c.get(
        f"/jobs/{job['id']}/histories",
        params={"channels": "wheel_rail_force_kN.wheel_1", "max_points": 20000},
    ).json()
    dec = c.get(
        f"/jobs/{job['id']}/histories",
        params={
            "channels": "wheel_rail_force_kN.wheel_1,leading_wheel_position_m",
            "max_points": 100,
        },
    ).json()
    assert dec["total"] == 2
    f_full, f_dec = full["items"][0], dec["items"][0]
    assert f_dec["decimated"] and len(f_dec["values"]) <= 100 < f_full["points_in"]
    assert max(f_dec["values"]) == max(f_full["values"])
    assert min(f_dec["values"]) == min(f_full["values"])
    assert "wheel_rail_force_kN.wheel_1" in dec["available_channels"]
    env = c.get(f"/jobs/{job['id']}/envelopes").json()
    assert len(env["x_m"]) == len(env["rail_deflection_mm"]) == len(env["section_id"]) > 100
    r = c.get(f"/jobs/{job['id']}/export.csv")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = list(csv.reader(io.StringIO(r.text)))
    assert rows[0][0] == "time_s" and "wheel_rail_force_kN.wheel_1" in rows[0]
    assert len(rows) - 1 == f_full["points_in"]
    r = c.get(f"/jobs/{job['id']}/export.csv", params={"kind": "envelopes"})
    assert r.text.splitlines()[0].startswith("x_m")


def test_strict_limit_set_raises_alerts_on_quick_job(service):
    c = service.client
    body = {
        "name": "strict-test",
        "description": "flags everything",
        "sources": ["test"],
        "quantities": {
            "rail_deflection_mm": {"alert": 0.1, "intervention": 0.2, "immediate_action": 50},
            "wheel_rail_force_kN": {
                "mode": "fixed",
                "alert": 50,
                "intervention": 99,
                "immediate_action": 500,
            },
        },
    }
    assert c.post("/limit-sets", json=partial_limit_set(body)).status_code == 201
    job = service.submit(
        {
            **QUICK,
            "track": {"preset": "zhai-2004", **SOFT_BALLAST},
            # the load runs from 10 m to 12.78 m: the section is assessed
            "sections": [{"id": "Q-WEAK", "start_m": 10, "end_m": 12.5, "track": SOFT_BALLAST}],
        },
        limit_set="strict-test",
    )
    assert job["limit_set"] == "strict-test"
    done = service.wait_done(job["id"])
    assert done["status"] == "succeeded", done
    checks = c.get(f"/jobs/{job['id']}/result").json()["checks"]
    assert {k["quantity"] for k in checks} == {"rail_deflection_mm", "wheel_rail_force_kN"}
    levels = {k["quantity"]: k["level"] for k in checks}
    assert levels == {"rail_deflection_mm": "intervention", "wheel_rail_force_kN": "intervention"}
    alerts = c.get("/alerts", params={"job_id": job["id"]}).json()
    assert alerts["total"] == 2
    assert c.get("/alerts", params={"job_id": job["id"], "level": "alert"}).json()["total"] == 0
    # deleting the job removes its result, checks and alerts with it
    assert c.delete(f"/jobs/{job['id']}").status_code == 204
    assert c.get(f"/jobs/{job['id']}/result").status_code == 404
    assert c.get("/alerts", params={"job_id": job["id"]}).json()["total"] == 0
    assert c.get("/sections/Q-WEAK").status_code == 404


def test_cancel_running_job(service):
    job = service.submit(long_scenario(12.0, speed_kmh=20), label="to-cancel")
    wait_for(
        "the job to run",
        lambda: (j := service.job(job["id"]))["status"] == "running" and j["progress"] > 0.02,
    )
    t0 = time.monotonic()
    r = service.client.post(f"/jobs/{job['id']}/cancel")
    assert r.status_code == 200 and r.json()["cancel_requested"]
    done = service.wait_done(job["id"])
    print(f"cancel honoured after {time.monotonic() - t0:.2f} s")
    assert done["status"] == "cancelled" and done["progress"] < 1.0
    assert service.client.get(f"/jobs/{job['id']}/result").status_code == 409
    assert service.client.post(f"/jobs/{job['id']}/cancel").status_code == 409
    # a cancelled job can be deleted; it is gone afterwards
    assert service.client.delete(f"/jobs/{job['id']}").status_code == 204
    assert service.client.get(f"/jobs/{job['id']}").status_code == 404


def test_cancel_queued_job_and_delete(service):
    # fill both workers, then cancel a job still waiting in the queue
    blockers = [service.submit(long_scenario(3.0)) for _ in range(2)]
    queued = service.submit(QUICK, label="queued-cancel")
    r = service.client.post(f"/jobs/{queued['id']}/cancel")
    assert r.status_code == 200
    assert service.job(queued["id"])["status"] == "cancelled"
    for b in blockers:
        assert service.wait_done(b["id"])["status"] == "succeeded"
    assert service.job(queued["id"])["attempts"] == 0


def test_ten_jobs_pool_of_two_and_health_latency(service):
    jobs = [service.submit({**QUICK, "duration_s": 0.3}, label="ten") for _ in range(10)]
    latencies = []
    deadline = time.monotonic() + 300
    while True:
        assert time.monotonic() < deadline, "the ten jobs did not finish"
        t0 = time.perf_counter()
        r = service.client.get("/health")
        latencies.append((time.perf_counter() - t0) * 1000)
        assert r.status_code == 200
        running = service.client.get("/jobs", params={"status": "running"}).json()["total"]
        assert running <= 2  # one snapshot of the table: never more than the pool
        states = [service.job(j["id"])["status"] for j in jobs]
        if all(s in ("succeeded", "failed", "cancelled") for s in states):
            break
        time.sleep(0.05)
    assert states == ["succeeded"] * 10
    print(
        f"\nGET /health while 10 jobs ran on 2 workers: n={len(latencies)}, "
        f"median {statistics.median(latencies):.1f} ms, max {max(latencies):.1f} ms"
    )
    lst = service.client.get("/jobs", params={"label": "ten", "limit": 5}).json()
    assert lst["total"] == 10 and len(lst["items"]) == 5
    assert (
        service.client.get("/jobs", params={"label": "ten", "offset": 8}).json()["items"].__len__()
        == 2
    )
