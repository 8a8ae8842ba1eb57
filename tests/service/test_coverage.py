"""Through HTTP: a section no wheel reached is stored and served as not assessed, never OK."""

from __future__ import annotations

from helpers import coverage_repro

from .conftest import QUICK, partial_limit_set

REPRO = coverage_repro("CV-")
# flags everything that is assessed: any assessed section would raise an alert
STRICT = partial_limit_set(
    {
        "name": "coverage-strict",
        "description": "limits every loaded section reaches",
        "sources": ["test"],
        "quantities": {
            "rail_deflection_mm": {"alert": 1e-12, "intervention": 50, "immediate_action": 60},
        },
    }
)


def test_section_never_reached_is_not_assessed_anywhere(service):
    c = service.client
    assert c.post("/limit-sets", json=STRICT).status_code == 201
    job = service.submit(REPRO, limit_set="coverage-strict", label="coverage repro")
    done = service.wait_done(job["id"], timeout=180)
    assert done["status"] == "succeeded", done

    res = c.get(f"/jobs/{job['id']}/result").json()
    secs = {s["id"]: s for s in res["sections"]}
    assert secs["CV-S9"]["assessed"] is False
    assert secs["CV-S9"]["covered_from_m"] is None and secs["CV-S9"]["covered_to_m"] is None
    covered_to = secs["CV-S2"]["covered_to_m"]  # the last wheel's last position
    assert 60 < covered_to < 140 and secs["CV-S2"]["assessed"] is False
    assert any(
        w.startswith("section CV-S9 ") and "not assessed" in w for w in res["run"]["warnings"]
    )
    assert res["inputs"]["defects"][0]["reached"] is False

    # its checks are stored as not assessed, with no level, whatever the value
    s9 = [k for k in res["checks"] if k["section_id"] == "CV-S9"]
    assert s9 and all(k["assessed"] is False and k["level"] is None for k in s9)
    assert all(k["note"].startswith("not assessed: covered up to") for k in s9)
    # every section here is at best partly covered: no check passes, no alert is raised
    assert all(k["assessed"] is False for k in res["checks"])
    assert c.get("/alerts", params={"job_id": job["id"]}).json()["total"] == 0

    # the job says which sections were not assessed, with the covered stretch
    text = f"CV-S9 (covered up to {covered_to:.1f} m)"
    for got in (res["not_assessed"], service.job(job["id"])["not_assessed"]):
        by = {e["section_id"]: e for e in got}
        assert set(by) == {"CV-S1", "CV-S2", "CV-S9"}
        assert by["CV-S9"]["text"] == text
        assert by["CV-S2"]["text"] == f"CV-S2 (covered up to {covered_to:.1f} m)"
    listed = c.get("/jobs", params={"label": "coverage repro"}).json()["items"][0]
    assert [e["text"] for e in listed["not_assessed"] if e["section_id"] == "CV-S9"] == [text]
    assert listed["worst_level"] is None

    # the section views do not call it fine: its last check was not assessed
    sec = c.get("/sections/CV-S9").json()
    assert sec["worst_open_level"] is None and sec["open_alerts"] == 0
    assert sec["not_assessed"]["job_id"] == job["id"]
    assert sec["not_assessed"]["text"] == text
    assert all(k["assessed"] is False for k in sec["checks"]["items"])
    overview = {s["id"]: s for s in c.get("/sections", params={"limit": 500}).json()["items"]}
    assert overview["CV-S9"]["not_assessed"]["text"] == text


def test_covered_section_is_assessed_and_checked(service):
    c = service.client
    # a single load from 10 m to 12.78 m: the section inside is assessed, the rest is not
    scenario = {
        **QUICK,
        "sections": [
            {"id": "CV-IN", "start_m": 10.5, "end_m": 12.5},
            {"id": "CV-OUT", "start_m": 12.5, "end_m": 30},
        ],
    }
    job = service.submit(scenario, limit_set="coverage-strict")
    assert service.wait_done(job["id"])["status"] == "succeeded"
    res = c.get(f"/jobs/{job['id']}/result").json()
    by = {k["section_id"]: k for k in res["checks"]}
    assert by["CV-IN"]["assessed"] is True and by["CV-IN"]["level"] == "alert"
    assert by["CV-OUT"]["assessed"] is False and by["CV-OUT"]["level"] is None
    alerts = c.get("/alerts", params={"job_id": job["id"]}).json()["items"]
    assert [a["section_id"] for a in alerts] == ["CV-IN"]
    assert [e["section_id"] for e in res["not_assessed"]] == ["CV-OUT"]
    assert c.get("/sections/CV-IN").json()["not_assessed"] is None


def test_check_of_a_section_not_assessed_has_no_level():
    from trackvib.service import checks, limit_defaults

    rules = limit_defaults.load_default_limit_set()["quantities"]
    section = {
        "id": "S9",
        "max_rail_deflection_mm": 99.0,  # far above every limit, but not a measured pass/fail
        "min_wheel_rail_force_kN": 0.0,
        "contact_loss": True,
        "max_static_wheel_load_kN": 100.0,
        "assessed": False,
        "covered_from_m": None,
        "covered_to_m": None,
        "coverage_note": "covered up to 76.7 m",
    }
    out = checks.evaluate({"max_speed_kmh": 120}, [section], rules)
    assert out and all(c.level is None and c.assessed is False for c in out)
    rail = next(c for c in out if c.quantity == "rail_deflection_mm")
    assert rail.value == 99.0 and rail.limits["alert"] is not None  # still served, marked
    assert rail.note.startswith("not assessed: covered up to 76.7 m")
    assessed = checks.evaluate({"max_speed_kmh": 120}, [{**section, "assessed": True}], rules)
    assert next(c for c in assessed if c.quantity == "rail_deflection_mm").level is not None
