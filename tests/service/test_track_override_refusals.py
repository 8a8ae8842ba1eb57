"""A track override that cannot take effect is a 422 naming the field, for jobs and for lines
(issue 18, item 7): uic60-b90 stands on rigid ground, so a subgrade stiffness does nothing."""

from __future__ import annotations

from typing import Any

from .conftest import QUICK

RIGID_WITH_SPRING = {"preset": "uic60-b90", "subgrade": {"stiffness_N_per_m": 5e7}}
SUBGRADE_SPRING = {"subgrade": {"stiffness_N_per_m": 5e7}}


def _hit(r, loc: list) -> dict[str, Any]:
    assert r.status_code == 422, r.text
    hits = [d for d in r.json()["detail"] if d["loc"] == loc]
    assert hits, r.json()["detail"]
    return hits[0]


def test_a_job_with_a_subgrade_spring_on_rigid_ground_is_422_naming_the_field(client):
    r = client.post("/jobs", json={"scenario": {**QUICK, "track": RIGID_WITH_SPRING}})
    hit = _hit(r, ["body", "scenario", "track", "subgrade", "stiffness_N_per_m"])
    assert '"rigid": false' in hit["msg"]
    assert client.get("/jobs").json()["total"] == 0  # nothing queued


def test_a_job_section_with_a_subgrade_spring_on_rigid_ground_is_422(client):
    sc = {
        **QUICK,
        "track": "uic60-b90",
        "sections": [{"id": "S", "start_m": 10, "end_m": 20, "track": SUBGRADE_SPRING}],
    }
    r = client.post("/jobs", json={"scenario": sc})
    hit = _hit(r, ["body", "scenario", "sections", 0, "track", "subgrade", "stiffness_N_per_m"])
    assert '"rigid": false' in hit["msg"]


def test_a_line_with_a_subgrade_spring_on_rigid_ground_is_422_naming_the_field(client):
    line = {
        "id": "R1",
        "name": "rigid line",
        "track": RIGID_WITH_SPRING,
        "sections": [{"id": "A", "start_m": 0, "end_m": 600}],
    }
    hit = _hit(client.post("/lines", json=line), ["body", "track", "subgrade", "stiffness_N_per_m"])
    assert '"rigid": false' in hit["msg"]
    line = {
        **line,
        "track": "uic60-b90",
        "sections": [
            {"id": "A", "start_m": 0, "end_m": 600},
            {"id": "B", "start_m": 600, "end_m": 1000, "track": SUBGRADE_SPRING},
        ],
    }
    r = client.post("/lines", json=line)
    hit = _hit(r, ["body", "sections", 1, "track", "subgrade", "stiffness_N_per_m"])
    assert '"rigid": false' in hit["msg"]
    assert client.get("/lines").json()["total"] == 0  # nothing half-written
    # the way out is accepted
    line["sections"][1]["track"] = {
        "ballast": {"mass_kg": 300.0},
        "subgrade": {"rigid": False, "stiffness_N_per_m": 5e7, "damping_Ns_per_m": 3e4},
    }
    line["track"] = {"preset": "uic60-b90", **line["sections"][1]["track"]}
    line["sections"][1]["track"] = {"subgrade": {"stiffness_N_per_m": 2.5e7}}
    r = client.post("/lines", json=line)
    assert r.status_code == 201, r.text
