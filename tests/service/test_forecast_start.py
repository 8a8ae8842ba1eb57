"""Which recording a forecast starts from, and the measured trend's caveats (issue 18, items 3
and 16), through HTTP against a real server: a study made on an older recording of a line,
then a newer recording; two recordings of one date count as one date."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from .conftest import Service
from .test_forecasts import RUNS, SOFT, TRACK, TRAFFIC, wait_study

pytestmark = pytest.mark.e2e  # the module's fixture starts a real `trackvib serve`

LINE_ID = "FS-L1"
SECTIONS: list[dict[str, Any]] = [
    {"id": "S", "label": "stiff", "start_m": 400, "end_m": 550},
    {"id": "W", "label": "soft", "start_m": 550, "end_m": 700, "track": SOFT},
]


def _recording(on: str, amplitude_mm: float, first_m: float = 0.0) -> dict[str, Any]:
    x = np.arange(first_m, 1100.0 + 1e-9, 0.25)
    return {
        "name": f"run {on} from {first_m:g} m",
        "recorded_on": on,
        "chainage_m": x.tolist(),
        "longitudinal_level_mm": (amplitude_mm * np.sin(2 * np.pi * x / 12.0)).tolist(),
    }


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    svc = Service(tmp_path_factory.mktemp("fcstart") / "t.db").start()
    c = svc.client
    r = c.post(
        "/lines", json={"id": LINE_ID, "name": "start line", "track": TRACK, "sections": SECTIONS}
    )
    assert r.status_code == 201, r.text
    old = []
    for first in (0.0, 12.5):  # the same day, two runs starting at different samples
        r = c.post(f"/lines/{LINE_ID}/recordings", json=_recording("2025-03-01", 2.3, first))
        assert r.status_code == 201, r.text
        old.append(r.json())
    r = c.post(
        "/studies",
        json={
            "line_id": LINE_ID,
            "from_m": 400,
            "to_m": 700,
            "runs": RUNS,
            "recording_id": old[0]["id"],
        },
    )
    assert r.status_code == 202, r.text
    study = wait_study(c, r.json()["id"])
    assert study["status"] == "succeeded", study
    try:
        yield svc, study, old
    finally:
        svc.stop()


def _forecast(c, study, **extra) -> dict[str, Any]:
    r = c.post(
        f"/studies/{study['id']}/forecast",
        json={"model": "shenton", "years": 10, "traffic": TRAFFIC, **extra},
    )
    assert r.status_code == 202, r.text
    assert r.json()["status"] == "succeeded", r.json()
    return r.json()


def test_recordings_of_one_date_count_as_one_and_the_forecast_says_so(world):
    svc, study, old = world
    fc = _forecast(svc.client, study)
    assert fc["recording_id"] == old[1]["id"]  # the newest: same date, uploaded last
    assert fc["measured"] == []
    note = fc["measured_note"]
    assert "2 recordings" in note and "one date (2025-03-01)" in note, note
    assert "count as one" in note and "fewer than two dated recordings" not in note
    assert svc.client.get(f"/forecasts/{fc['id']}").json()["measured_note"] == note


def test_a_newer_recording_is_where_the_forecast_starts(world):
    svc, study, old = world
    c = svc.client
    assert study["recording_id"] == old[0]["id"]
    r = c.post(f"/lines/{LINE_ID}/recordings", json=_recording("2026-03-01", 2.83))
    assert r.status_code == 201, r.text
    new = r.json()
    fc = _forecast(c, study)
    assert (fc["recording_id"], fc["recorded_on"]) == (new["id"], "2026-03-01")
    assert fc["study_recording_id"] == old[0]["id"]
    sd_new = {s["section_id"]: s["max_sd_mm"] for s in new["quality"]["sections"]}
    for it in fc["items"]:
        assert it["recorded_sd_mm"] == pytest.approx(sd_new[it["section_id"]])
    # the trend: three recordings on two dates, the same-day pair as one point (their mean)
    assert fc["measured_note"] is None
    for m in fc["measured"]:
        assert len(m["recordings"]) == 3 and len(m["fit"]["x"]) == 2
        same_day = [p["sd_mm"] for p in m["recordings"] if p["recorded_on"] == "2025-03-01"]
        assert m["fit"]["sd_mm"][0] == pytest.approx(np.mean(same_day), abs=1e-9)
        assert any("fewer than 3" in w for w in m["warnings"]), m["warnings"]
    # the engineer may choose the study's own recording instead
    chosen = _forecast(c, study, recording_id=old[0]["id"])
    assert (chosen["recording_id"], chosen["recorded_on"]) == (old[0]["id"], "2025-03-01")
    listed = c.get("/forecasts", params={"study_id": study["id"]}).json()["items"]
    assert {f["recording_id"] for f in listed} >= {new["id"], old[0]["id"]}


def test_a_recording_of_another_line_or_unknown_is_422_on_recording_id(world):
    svc, study, _ = world
    c = svc.client
    r = c.post(
        "/lines", json={"id": "FS-L2", "name": "other", "track": TRACK, "sections": SECTIONS}
    )
    assert r.status_code == 201, r.text
    r = c.post("/lines/FS-L2/recordings", json=_recording("2026-01-01", 1.0))
    other = r.json()["id"]
    for rid in (other, 999999):
        r = c.post(
            f"/studies/{study['id']}/forecast",
            json={"model": "shenton", "years": 10, "traffic": TRAFFIC, "recording_id": rid},
        )
        assert r.status_code == 422, r.text
        assert r.json()["detail"][0]["loc"] == ["body", "recording_id"]
        assert LINE_ID in r.json()["detail"][0]["msg"]
