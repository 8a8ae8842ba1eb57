"""A recording that covers exactly the line's sections is studied (issue 18, item 8), on both
queue backends: the first window's run-in and the last one's run-out reach beyond the
recording, where the stated ``run_in_profile`` (default ``flat``) stands in; every section is
assessed, and the study names the unmeasured stretches, which lie outside every section. A
section the recording does not cover is refused (422 on the range field at fault)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from .conftest import QUEUE_BACKENDS, backend_service
from .test_studies import wait_study

pytestmark = pytest.mark.e2e  # the module's stacks are real servers (backend_service)

LINE_ID = "RI-L1"
# two rail elements per sleeper bay (the preset has four): half the unknowns, a quicker run
TRACK = {"preset": "zhai-2004", "rail": {"elements_per_bay": 2}}
START_M, END_M = 12000.0, 12600.0
SECTIONS: list[dict[str, Any]] = [
    {"id": "S1", "label": "first", "start_m": 12000, "end_m": 12200},
    {"id": "S2", "label": "middle", "start_m": 12200, "end_m": 12400},
    {"id": "S3", "label": "last", "start_m": 12400, "end_m": 12600},
]
RUNS = [{"vehicle": "manchester-coach", "speed_kmh": 120}]


def upload(c, name: str, start_m: float, end_m: float) -> int:
    """A recording from start_m to end_m inclusive at 0.25 m: a gentle 23 m wave about 1.5 mm,
    not zero at its ends (so a flat run-in has something to blend)."""
    x = np.arange(start_m, end_m + 0.125, 0.25)
    z = 1.5 + np.sin(2 * np.pi * x / 23.0)
    r = c.post(
        f"/lines/{LINE_ID}/recordings",
        json={
            "name": name,
            "recorded_on": "2026-10-01",
            "chainage_m": x.tolist(),
            "longitudinal_level_mm": z.tolist(),
        },
    )
    assert r.status_code == 201, r.text
    return r.json()["id"]


def body(recording_id: int | None, **extra: Any) -> dict[str, Any]:
    return {
        "line_id": LINE_ID,
        "from_m": START_M,
        "to_m": END_M,
        "recording_id": recording_id,
        "runs": RUNS,
        **extra,
    }


@pytest.fixture(scope="module", params=QUEUE_BACKENDS)
def exact_cover(request, tmp_path_factory):
    """The line, its exactly covering recording, and one study with the default run-in."""
    directory = tmp_path_factory.mktemp(f"exact-cover-{request.param}")
    with backend_service(request.param, request, directory) as svc:
        c = svc.client
        assert c.get("/health").json()["queue_backend"] == request.param
        r = c.post(
            "/lines",
            json={"id": LINE_ID, "name": "exact cover", "track": TRACK, "sections": SECTIONS},
        )
        assert r.status_code == 201, r.text
        rec = upload(c, "exact", START_M, END_M)
        est = c.post("/studies/estimate", json=body(rec))
        assert est.status_code == 200, est.text
        r = c.post("/studies", json=body(rec, label="exact cover"))
        assert r.status_code == 202, r.text
        done = wait_study(c, r.json()["id"])
        yield svc, rec, est.json(), r.json(), done


def outside_every_section(stretch: dict[str, float], studied: str = "S1 S2 S3") -> bool:
    """Whether the stretch lies outside every studied (assessed) section."""
    return all(
        stretch["end_m"] <= s["start_m"] or stretch["start_m"] >= s["end_m"]
        for s in SECTIONS
        if s["id"] in studied.split()
    )


def test_the_exactly_covering_recording_is_studied_with_every_section_assessed(exact_cover):
    svc, rec, _, _, done = exact_cover
    c = svc.client
    assert done["status"] == "succeeded", done
    assert done["recording_id"] == rec
    assert done["failed_windows"] == [] and done["not_assessed"] == []
    items = c.get(f"/studies/{done['id']}/sections").json()["items"]
    assert [s["section_id"] for s in items] == ["S1", "S2", "S3"]
    for sec in items:
        assert sec["assessed"] is True, sec
        assert all(r["assessed"] and r["max_wheel_rail_force_kN"] > 0 for r in sec["runs"])
    env = c.get(f"/studies/{done['id']}/envelope", params={"quantity": "rail_deflection_mm"})
    x = env.json()["runs"][0]["chainage_m"]
    assert x[0] < START_M + 1 and x[-1] > END_M - 1  # the first and the last section too


def test_the_study_names_the_unmeasured_stretches_in_the_margins_only(exact_cover):
    svc, _, est, submitted, done = exact_cover
    windows = sorted(submitted["windows"], key=lambda w: w["window"])
    first, last = windows[0], windows[-1]
    assert first["model_from_m"] < START_M and last["model_to_m"] > END_M
    expected = [
        {"start_m": first["model_from_m"], "end_m": START_M},
        {"start_m": END_M, "end_m": last["model_to_m"]},
    ]
    assert done["run_in_profile"] == "flat"  # the default
    for out in (est, submitted, done):
        got = out["unmeasured_stretches"]
        assert len(got) == 2
        for g, e in zip(got, expected, strict=True):
            assert g == pytest.approx(e)
        assert all(outside_every_section(s) for s in got)
    # per window: the first window's run-in and the last one's run-out
    detail = svc.client.get(f"/studies/{done['id']}").json()
    by_window = {w["window"]: w["unmeasured_stretches"] for w in detail["windows"]}
    assert by_window[first["window"]] == [pytest.approx(expected[0])]
    assert by_window[last["window"]] == [pytest.approx(expected[1])]
    assert all(by_window[w["window"]] == [] for w in windows[1:-1])


def test_the_run_in_profile_is_chosen_and_checked(exact_cover):
    svc, rec, *_ = exact_cover
    c = svc.client
    r = c.post("/studies/estimate", json=body(rec, run_in_profile="mirrored"))
    assert r.status_code == 200, r.text
    assert r.json()["run_in_profile"] == "mirrored" and len(r.json()["unmeasured_stretches"]) == 2
    bad = c.post("/studies/estimate", json=body(rec, run_in_profile="tilted"))
    assert bad.status_code == 422
    assert bad.json()["detail"][0]["loc"][:2] == ["body", "run_in_profile"]
    # without a recording there is nothing to run in from: said, not silently ignored
    r = c.post("/studies/estimate", json=body(None, run_in_profile="flat"))
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["body", "run_in_profile"], r.text
    smooth = c.post("/studies/estimate", json=body(None)).json()
    assert smooth["run_in_profile"] is None and smooth["unmeasured_stretches"] == []


def test_a_section_the_recording_does_not_cover_is_refused_on_the_range(exact_cover):
    svc, *_ = exact_cover
    c = svc.client
    short = upload(c, "short", 12100.0, 12500.0)  # misses the start of S1 and the end of S3
    r = c.post("/studies", json=body(short))
    assert r.status_code == 422, r.text
    err = r.json()["detail"][0]
    assert err["loc"] == ["body", "from_m"] and "S1" in err["msg"], err
    r = c.post("/studies", json=body(short, from_m=12200.0))
    err = r.json()["detail"][0]
    assert r.status_code == 422 and err["loc"] == ["body", "to_m"] and "S3" in err["msg"], err
    # the section it covers whole can be studied with it; the run-in and run-out reach into
    # S1 and S3 beyond the recording, which are not studied
    r = c.post("/studies/estimate", json=body(short, from_m=12200.0, to_m=12400.0))
    assert r.status_code == 200, r.text
    stretches = r.json()["unmeasured_stretches"]
    assert [s["end_m"] for s in stretches[:1]] == [12100.0]
    assert all(outside_every_section(s, "S2") for s in stretches)


def km_m(m: float) -> str:
    """Chainage as the report writes it, km+m to a tenth of a metre, the tenth left out when
    it is 0 (12345 -> "12+345", 12637.6 -> "12+637.6"); positive chainage only."""
    tenths = round(m * 10)
    km, rest = divmod(tenths, 10_000)
    return f"{km}+{rest // 10:03d}" + (f".{rest % 10}" if rest % 10 else "")


def test_the_report_names_the_unmeasured_stretches_and_what_stood_in(exact_cover):
    """The printable report lists each unmeasured stretch in km+m with the run-in profile's
    label as GET /presets serves it."""
    import html
    import re

    svc, _, _, _, done = exact_cover
    c = svc.client
    labels = {p["name"]: p["label"] for p in c.get("/presets").json()["run_in_profiles"]}
    rep = c.get(f"/studies/{done['id']}/report")
    assert rep.status_code == 200, rep.text
    text = html.unescape(re.sub(r"<[^>]+>", " ", rep.text))
    stretches = done["unmeasured_stretches"]
    want = ", ".join(f"{km_m(s['start_m'])} – {km_m(s['end_m'])}" for s in stretches)
    assert len(stretches) == 2 and stretches[0]["start_m"] < START_M
    assert f"unmeasured {want} (beyond the recording: {labels['flat']})" in " ".join(text.split())
