"""The study estimate's work is bounded (issue 19 item 7): windows of the same shape (their
lengths and sections relative to the window) share one solver cost check, so an estimate of
120 km x 10 runs checks a bounded number of scenarios, and gives the same figures as
checking every window; a study whose distinct windows exceed the cap is a 422 naming the
field."""

from __future__ import annotations

import json
import socket
import threading
from typing import Any

import httpx
import numpy as np
import pytest

from helpers import wait_for
from trackvib.service.core import solver_adapter

SOFT = {"ballast": {"stiffness_N_per_m": 6e7}}
LINE: dict[str, Any] = {
    "id": "EST1",
    "name": "estimate line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "start_m": 0, "end_m": 60_000},
        {"id": "B", "start_m": 60_000, "end_m": 120_000, "track": SOFT},
    ],
}
RUNS = [{"vehicle": "manchester-coach", "speed_kmh": 80 + 10 * i} for i in range(10)]


@pytest.fixture
def counted(monkeypatch) -> list[int]:
    """Counts the solver's scenario checks (parse, resolve and cost of one scenario)."""
    calls: list[int] = []
    real = solver_adapter.validate

    def validate(data):
        calls.append(1)
        return real(data)

    monkeypatch.setattr(solver_adapter, "validate", validate)
    return calls


def test_an_estimate_of_120_km_and_10_runs_checks_a_bounded_number_of_scenarios(client, counted):
    assert client.post("/lines", json=LINE).status_code == 201
    r = client.post(
        "/studies/estimate", json={"line_id": "EST1", "from_m": 0, "to_m": 120_000, "runs": RUNS}
    )
    assert r.status_code == 200, r.text[:500]
    est = r.json()
    assert est["jobs"] == est["windows"] * len(RUNS) and est["windows"] >= 120
    # a handful of window shapes per run (three sleeper-grid phases of the 1000 m windows on
    # each of the two tracks, the first and last windows, the two at the section change),
    # not one check per window x run
    assert len(counted) <= 12 * len(RUNS), len(counted)
    assert est["solver_seconds"] > 0


SHORT: dict[str, Any] = {
    **LINE,
    "id": "EST2",
    "sections": [
        {"id": "A", "start_m": 0, "end_m": 5_000},
        {"id": "B", "start_m": 5_000, "end_m": 9_000, "track": SOFT},
    ],
}


def test_the_shared_checks_give_the_figures_of_checking_every_window(client, counted):
    """A 9 km study of two runs across the section change: the estimate's solver seconds are
    the sum of every window x run scenario's own cost check, done here one by one."""
    assert client.post("/lines", json=SHORT).status_code == 201
    runs = RUNS[:2]
    body = {"line_id": "EST2", "from_m": 0, "to_m": 9_000, "runs": runs, "window_m": 500}
    r = client.post("/studies/estimate", json=body)
    assert r.status_code == 200, r.text[:500]
    est = r.json()
    assert len(counted) < est["jobs"]  # some windows shared a check
    plan = solver_adapter.plan_study(
        SHORT["track"], SHORT["sections"], [(x["vehicle"], x["speed_kmh"]) for x in runs],
        0, 9_000, 500,
    )  # fmt: skip
    assert len(plan.windows) == est["windows"] == 18
    total = 0.0
    for i, run in enumerate(runs):
        for w in plan.windows:
            data = solver_adapter.study_window_scenario(
                w, SHORT["track"], SHORT["sections"], run["vehicle"], run["speed_kmh"], None, i
            )
            total += solver_adapter.validate(data)[1]["expected_seconds"]
    assert est["solver_seconds"] == pytest.approx(total, rel=1e-9, abs=2e-3)


def test_a_study_beyond_the_estimate_cap_is_a_422_naming_the_field(client, counted, monkeypatch):
    from trackvib.service.studies import create

    monkeypatch.setattr(create, "MAX_ESTIMATE_CHECKS", 5)
    assert client.post("/lines", json=LINE).status_code == 201
    r = client.post(
        "/studies/estimate", json={"line_id": "EST1", "from_m": 0, "to_m": 120_000, "runs": RUNS}
    )
    assert r.status_code == 422, r.text[:500]
    item = r.json()["detail"][0]
    assert item["loc"] == ["body", "to_m"], item
    assert "more than 5" in item["msg"] and "runs" in item["msg"], item
    assert len(counted) == 5  # the work stopped at the cap


def test_an_estimate_on_a_recording_gives_the_submitted_jobs_figures(client, counted):
    """On a recording (each window cuts its own stretch of it), the estimate's shared checks
    give the solver seconds of the jobs the submit then stores, each checked on its own."""
    from sqlalchemy import create_engine, select
    from sqlalchemy.orm import Session

    from trackvib.service.core.models import JobRow

    assert client.post("/lines", json=SHORT).status_code == 201
    x = np.arange(0.0, 9_000.125, 0.25)
    z = 1.5 + np.sin(2 * np.pi * x / 23.0)
    r = client.post(
        "/lines/EST2/recordings",
        json={"name": "run", "chainage_m": x.tolist(), "longitudinal_level_mm": z.tolist()},
    )
    assert r.status_code == 201, r.text[:300]
    body = {
        "line_id": "EST2",
        "from_m": 0,
        "to_m": 9_000,
        "recording_id": r.json()["id"],
        "runs": RUNS[:1],
        "window_m": 500,
    }
    est = client.post("/studies/estimate", json=body)
    assert est.status_code == 200, est.text[:500]
    est = est.json()
    assert len(counted) < est["jobs"] == 18
    study = client.post("/studies", json=body)
    assert study.status_code == 202, study.text[:500]
    engine = create_engine(client.database_url)
    try:
        with Session(engine) as s:
            seconds = s.scalars(
                select(JobRow.expected_seconds).where(JobRow.study_id == study.json()["id"])
            ).all()
    finally:
        engine.dispose()
    assert len(seconds) == est["jobs"]
    assert est["solver_seconds"] == pytest.approx(sum(seconds), rel=1e-9, abs=2e-3)


def test_an_estimate_stops_when_its_client_goes_away(served, monkeypatch):
    """A real server: the first solver check of an estimate is held until the server has seen
    the client disconnect (the plan's stop event); the plan then stops before its next check."""
    from trackvib.service.studies import create

    base, headers = served
    stops: list[threading.Event] = []
    ended: dict[str, Any] = {}
    reached = threading.Event()
    real_plan, real_validate = create.plan, solver_adapter.validate

    def plan(*args, stop=None, **kw):
        stops.append(stop)
        try:
            return real_plan(*args, stop=stop, **kw)
        except BaseException as err:
            ended["error"] = err
            raise
        finally:
            ended["done"] = True

    checks: list[bool] = []

    def validate(data):
        reached.set()
        checks.append(stops[0].wait(120))  # held until the disconnect is seen
        return real_validate(data)

    monkeypatch.setattr(create, "plan", plan)
    monkeypatch.setattr(solver_adapter, "validate", validate)
    with httpx.Client(base_url=base, headers=headers, timeout=120) as c:
        assert c.post("/lines", json=LINE).status_code == 201
    payload = json.dumps({"line_id": "EST1", "from_m": 0, "to_m": 120_000, "runs": RUNS})
    url = httpx.URL(base)
    request = (
        f"POST {url.path}/studies/estimate HTTP/1.1\r\nHost: {url.host}:{url.port}\r\n"
        + "".join(f"{k}: {v}\r\n" for k, v in headers.items() if k.lower() != "host")
        + f"content-type: application/json\r\ncontent-length: {len(payload)}\r\n\r\n{payload}"
    )
    with socket.create_connection((url.host, url.port)) as sock:
        sock.sendall(request.encode())
        assert reached.wait(120), "the estimate never reached the solver"
    # the socket is closed: the server sees the disconnect and the plan stops
    wait_for("the plan to end", lambda: ended.get("done"), timeout=120)
    assert checks == [True]  # one check, released by the stop event, and no other
    assert isinstance(ended.get("error"), create.PlanStoppedError), ended
