"""Probabilistic studies through the API, without running them (issue 23): the request's
samples and variability, the cost limit naming `samples`, the estimate counting the samples,
the seeds recorded per sample, and the limit sets' versioned exceedance_probability."""

from __future__ import annotations

from typing import Any

import pytest

from trackvib.study import variability as var

from .conftest import partial_limit_set

LINE = {
    "id": "PR-L1",
    "name": "probabilistic test line",
    "track": {"preset": "zhai-2004", "rail": {"elements_per_bay": 1}},
    "sections": [
        {"id": "A", "start_m": 0, "end_m": 100},
        {"id": "B", "start_m": 100, "end_m": 200},
    ],
}
RUNS = [{"vehicle": {"type": "moving_load", "loads_kN": [100]}, "speed_kmh": 100}]
SUPPORT = {"parameter": "subgrade.stiffness_N_per_m", "cov": 0.2, "correlation_length_m": 20}


def _study(**extra: Any) -> dict[str, Any]:
    return {"line_id": LINE["id"], "from_m": 0, "to_m": 200, "runs": RUNS, "window_m": 100,
            **extra}  # fmt: skip


@pytest.fixture
def line_client(make_client):
    c = make_client()
    assert c.post("/lines", json=LINE).status_code == 201
    return c


@pytest.fixture(scope="module")
def line_module_client(make_module_client):
    """One client with the line, for the module's tests that write nothing more to it."""
    c = make_module_client()
    assert c.post("/lines", json=LINE).status_code == 201
    return c


def _locs(r) -> list[list]:
    return [d["loc"] for d in r.json()["detail"]]


def test_deterministic_estimate_is_unchanged_and_samples_multiply_the_jobs(line_client):
    c = line_client
    one = c.post("/studies/estimate", json=_study())
    assert one.status_code == 200, one.text
    many = c.post("/studies/estimate", json=_study(samples=20, variability={"support": [SUPPORT]}))
    assert many.status_code == 200, many.text
    a, b = one.json(), many.json()
    assert a["samples"] == 1 and b["samples"] == 21  # the deterministic run and 20 samples
    assert b["jobs"] == 21 * a["jobs"] and b["windows"] == a["windows"]
    assert b["solver_seconds"] == pytest.approx(21 * a["solver_seconds"], abs=21 * 5e-4)  # 3 dp


def test_the_cost_limit_counts_the_samples_and_names_them(make_client):
    c = make_client(max_study_jobs=10)
    assert c.post("/lines", json=LINE).status_code == 201
    ok = c.post("/studies/estimate", json=_study())
    assert ok.status_code == 200 and ok.json()["jobs"] == 2
    r = c.post("/studies", json=_study(samples=5, variability={"support": [SUPPORT]}))
    assert r.status_code == 422, r.text
    assert _locs(r) == [["body", "samples"]]
    assert "12 window jobs" in r.json()["detail"][0]["msg"]
    assert "TRACKVIB_MAX_STUDY_JOBS" in r.json()["detail"][0]["msg"]


@pytest.mark.parametrize(
    ("body", "loc", "words"),
    [
        ({"samples": 3}, ["body", "samples"], "need a variability"),
        ({"samples": 0}, ["body", "samples"], "greater than or equal to 1"),
        ({"samples": 3, "variability": {"support": [{**SUPPORT, "cov": -1}]}},
         ["body", "variability", "support", 0, "cov"], "greater than or equal to 0"),
        ({"samples": 3, "variability": {"support": [{**SUPPORT, "parameter": "rail.E_Pa"}]}},
         ["body", "variability", "support", 0, "parameter"], "subgrade.stiffness_N_per_m"),
        ({"samples": 3, "variability": {"support": [SUPPORT, SUPPORT]}},
         ["body", "variability", "support"], "once"),
        ({"samples": 3, "variability": {"irregularity": "resample"}}, ["body"], "spectrum"),
        ({"samples": 3, "variability": {}}, ["body"], "varies nothing"),
        ({"samples": 3, "sample": 4, "variability": {"support": [SUPPORT]}},
         ["body", "sample"], "not one of"),
    ],
)  # fmt: skip
def test_bad_variability_is_a_422_naming_the_field(line_module_client, body, loc, words):
    r = line_module_client.post(  # a 422: nothing written
        "/studies", json=_study(**body)
    )
    assert r.status_code == 422, r.text
    detail = r.json()["detail"][0]
    assert detail["loc"] == loc and words in detail["msg"], detail


def test_submit_records_each_samples_seed_and_draws_its_field(line_client):
    c = line_client
    body = _study(
        samples=3,
        irregularity={"spectrum": "fra-5", "seed": 4},
        variability={"support": [SUPPORT], "seed": 77},
    )
    r = c.post("/studies", json=body)
    assert r.status_code == 202, r.text
    st = r.json()
    assert st["samples"] == 3
    seeds = st["variability"]["sample_seeds"]
    assert seeds == {"0": None, **{str(k): var.sample_seed(77, k) for k in (1, 2, 3)}}
    assert st["variability"]["exceedance_probability"] == 0.05
    assert st["variability"]["exceedance_probability_assumed"] is True
    assert sorted({w["sample"] for w in st["windows"]}) == [0, 1, 2, 3]
    assert len(st["windows"]) == 4 * 2 and st["progress"]["total"] == 8
    jobs = c.get("/jobs", params={"study_id": st["id"], "limit": 100}).json()["items"]
    scen = {}
    for j in jobs:
        full = c.get(f"/jobs/{j['id']}").json()
        scen[j["label"]] = full.get("scenario") or c.get(f"/jobs/{j['id']}/scenario").json()
    first = {label: s for label, s in scen.items() if "window 1/" in label}
    det = next(s for label, s in first.items() if "sample" not in label)
    s2 = next(s for label, s in first.items() if label.endswith("sample 2"))
    assert det["irregularity"]["seed"] == 4 and not det.get("support_variation")
    assert s2["irregularity"]["seed"] == var.sample_seed(77, 2)
    field = s2["support_variation"][0]
    assert field["parameter"] == SUPPORT["parameter"]
    expected = var.support_field(SUPPORT, field["chainage_m"], var.field_seed(seeds["2"], 0))
    assert field["factor"] == [float(v) for v in expected]  # bit for bit from the seed


def _scenarios(c, study_id: int) -> dict[str, dict]:
    jobs = c.get("/jobs", params={"study_id": study_id, "limit": 100}).json()["items"]
    return {j["label"].split(" ", 2)[2]: c.get(f"/jobs/{j['id']}").json()["scenario"]
            for j in jobs}  # fmt: skip


def test_sample_zero_is_the_deterministic_study_unchanged(line_client):
    """The deterministic sample's window scenarios are those of the study without samples
    (so its results are too: the solver is deterministic); the drawn ones differ."""
    c = line_client
    spectrum = {"spectrum": "fra-5", "seed": 4}
    one = c.post("/studies", json=_study(irregularity=spectrum))
    many = c.post("/studies", json=_study(irregularity=spectrum, samples=2,
                                          variability={"support": [SUPPORT]}))  # fmt: skip
    assert one.status_code == 202 and many.status_code == 202, many.text
    a, b = _scenarios(c, one.json()["id"]), _scenarios(c, many.json()["id"])
    assert len(a) == 2 and len(b) == 6
    for label, scenario in a.items():
        assert b[label] == scenario, label
        drawn = b[f"{label} sample 1"]
        assert drawn["irregularity"]["seed"] != scenario["irregularity"]["seed"]
        assert drawn["support_variation"] and not scenario.get("support_variation")


def test_limit_set_exceedance_probability_is_versioned_with_an_assumed_default(line_client):
    c = line_client
    body = partial_limit_set({"name": "prob-set", "description": "", "sources": ["test"],
                              "quantities": {"rail_deflection_mm": {"alert": 1.0}}})  # fmt: skip
    r = c.post("/limit-sets", json=body)
    assert r.status_code == 201, r.text
    assert r.json()["exceedance_probability"] == 0.05
    assert r.json()["exceedance_probability_assumed"] is True
    put = {k: v for k, v in body.items() if k != "name"} | {"exceedance_probability": 0.1}
    r = c.put("/limit-sets/prob-set", json=put)
    assert r.status_code == 200, r.text
    assert r.json()["exceedance_probability"] == 0.1
    assert r.json()["exceedance_probability_assumed"] is False
    v1 = c.get("/limit-sets/prob-set/versions/1").json()
    v2 = c.get("/limit-sets/prob-set/versions/2").json()
    assert v1["exceedance_probability_assumed"] is True and v2["exceedance_probability"] == 0.1
    bad = c.put("/limit-sets/prob-set", json=put | {"exceedance_probability": 1.5})
    assert bad.status_code == 422 and _locs(bad) == [["body", "exceedance_probability"]]
    st = c.post(
        "/studies",
        json=_study(samples=2, limit_set="prob-set", variability={"support": [SUPPORT]}),
    ).json()
    assert st["variability"]["exceedance_probability"] == 0.1
    assert st["variability"]["exceedance_probability_assumed"] is False


def test_a_studys_jobs_are_queued_window_by_window_and_listed_sample_by_sample(line_client):
    """The queue takes a window's samples one after another (a worker then reuses the
    window's prepared track: solver/share.py); the study still lists its jobs by sample."""
    c = line_client
    body = _study(samples=2, irregularity={"spectrum": "fra-5", "seed": 4},
                  variability={"irregularity": "resample", "seed": 5})  # fmt: skip
    r = c.post("/studies", json=body)
    assert r.status_code == 202, r.text
    st = r.json()
    jobs = c.get("/jobs", params={"study_id": st["id"], "limit": 100}).json()["items"]
    queued = [j["label"] for j in sorted(jobs, key=lambda j: j["id"])]
    windows = [label.split("window ")[1].split("/")[0] for label in queued]
    assert windows == ["1", "1", "1", "2", "2", "2"], queued
    assert [w["sample"] for w in st["windows"]] == [0, 0, 1, 1, 2, 2]
