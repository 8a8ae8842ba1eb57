"""Issue 18 leftovers: the study form offers the run-in profiles GET /presets serves (for a
recording), and the study page names the stretches beyond the recording where the chosen
profile stood in, in km+m, read from the visible text against the API's own figures.
Screenshots go to tests/artifacts/ (study-unmeasured-*.png)."""

from __future__ import annotations

import math

import pytest

from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE_ID = "BLU"
START_M, END_M = 2000.0, 2120.0
LINE = {
    "id": LINE_ID,
    "name": "Unmeasured line",
    "track": {"preset": "zhai-2004", "rail": {"elements_per_bay": 2}},
    "sections": [
        {"id": "A", "label": "first", "start_m": START_M, "end_m": 2060},
        {"id": "B", "label": "second", "start_m": 2060, "end_m": END_M},
    ],
}


def km_m(m: float) -> str:
    """Chainage as km+m in whole metres (2045 -> "2+045"), computed here for the test."""
    whole = round(m)
    return f"{whole // 1000}+{whole % 1000:03d}"


def test_run_in_profile_chosen_and_unmeasured_stretches_shown(page, server, artifacts):
    api = server.api
    if api.get(f"/lines/{LINE_ID}").status_code == 404:
        assert api.post("/lines", json=LINE).status_code == 201
    n = int((END_M - START_M) / 0.25) + 1
    x = [START_M + 0.25 * i for i in range(n)]
    z = [1.0 + math.sin(2 * math.pi * xi / 23.0) for xi in x]  # not zero at its ends
    r = api.post(
        f"/lines/{LINE_ID}/recordings",
        json={
            "name": "exact",
            "recorded_on": "2026-10-01",
            "chainage_m": x,
            "longitudinal_level_mm": z,
        },
    )
    assert r.status_code == 201, r.text
    rec = r.json()["id"]

    page.goto(server.url + f"/#/studies/new?line={LINE_ID}")
    page.wait_for_selector("[data-testid=study-form]")
    assert page.input_value("select[data-testid=study-source]") == str(rec)
    served = api.get("/presets").json()["run_in_profiles"]
    options = page.eval_on_selector_all(
        "select[data-testid=study-run-in-profile] option",
        "os => os.map(o => [o.value, o.textContent])",
    )
    assert options == [[p["name"], p["label"]] for p in served] and len(options) >= 2
    default = next(p["name"] for p in served if p["default"])
    assert page.input_value("select[data-testid=study-run-in-profile]") == default
    other = next(p for p in served if not p["default"])
    page.select_option("select[data-testid=study-run-in-profile]", other["name"])

    body = {
        "line_id": LINE_ID,
        "from_m": START_M,
        "to_m": END_M,
        "recording_id": rec,
        "run_in_profile": other["name"],
        "limit_set": "default",
        "runs": [{"vehicle": "manchester-coach", "speed_kmh": 120}],
    }
    est = api.post("/studies/estimate", json=body).json()
    stretches = est["unmeasured_stretches"]
    assert len(stretches) == 2 and stretches[0]["start_m"] < START_M < END_M < stretches[1]["end_m"]
    want = (
        "Unmeasured: "
        + ", ".join(f"{km_m(s['start_m'])} – {km_m(s['end_m'])}" for s in stretches)
        + f" (beyond the recording: {other['label']})"
    )
    unmeasured = page.locator("[data-testid=study-estimate-unmeasured]")
    unmeasured.wait_for(state="visible")
    assert page.inner_text("[data-testid=study-estimate-unmeasured]") == want
    shot(page, artifacts / "study-unmeasured-form.png", full_page=True)

    page.click("[data-testid=study-submit]")
    page.wait_for_selector("[data-testid=study-unmeasured]")
    sid = int(page.url.split("#/studies/")[1])
    study = api.get(f"/studies/{sid}").json()
    assert study["run_in_profile"] == other["name"]
    for got, planned in zip(study["unmeasured_stretches"], stretches, strict=True):
        assert got == pytest.approx(planned)
    assert page.inner_text("[data-testid=study-unmeasured]") == want
    shot(page, artifacts / "study-unmeasured-page.png", full_page=True)
    api.post(f"/studies/{sid}/cancel")  # the figures shown are the plan's: no need to solve
