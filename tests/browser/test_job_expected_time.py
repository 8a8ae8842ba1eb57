"""Issue 18 leftovers: the scenario form and the job page show the calibrated wall time
(``expected_wall_seconds``, measured on the service's recent jobs) where the service gives it,
labelled as calibrated, not the cost model's raw estimate. Read from the visible text against
the service's own answers. Screenshots go to tests/artifacts/ (job-expected-*.png)."""

from __future__ import annotations

import re

import pytest

from .conftest import wait_for
from .test_dashboard import shot

pytestmark = pytest.mark.browser

QUICK = {
    "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
    "track": "zhai-2004",
    "track_length_m": 30,
    "speed_kmh": 50,
    "duration_s": 0.2,
    "time_step_s": 2e-4,
}


def fmt_duration(s: float) -> str:
    """The job page's duration text (ms below 1 s, one decimal below 60 s), for the test."""
    if s < 1:
        return f"{s * 1000:.0f} ms"
    if s < 60:
        return f"{s:.1f} s"
    m = int(s // 60)
    return f"{m} min {round(s - 60 * m)} s"


def _finished_job(server) -> dict:
    job = server.api.post("/jobs", json={"scenario": QUICK, "label": "calibration"}).json()
    wait_for(
        "the quick job",
        lambda: server.api.get(f"/jobs/{job['id']}").json()["status"] in ("succeeded", "failed"),
        timeout=180,
    )
    out = server.api.get(f"/jobs/{job['id']}").json()
    assert out["status"] == "succeeded", out
    return out


def test_form_and_job_page_show_the_calibrated_wall_time(page, server, artifacts):
    _finished_job(server)  # at least one measured job: the factor is no longer 1 by default
    answers: list[dict] = []
    page.on(
        "response",
        lambda r: (
            answers.append(r.json()) if "/scenarios/validate" in r.url and r.status == 200 else None
        ),
    )
    page.goto(server.url + "/#/new")
    page.wait_for_selector("[data-testid=cost-seconds][data-calibrated=true]", timeout=60_000)
    wait_for("a validate answer", lambda: answers, timeout=30)
    res = answers[-1]
    assert res["calibration"]["jobs"] >= 1
    assert page.inner_text("[data-testid=cost-seconds-label]") == "Expected wall time (calibrated)"
    shown = page.inner_text("[data-testid=cost-seconds]")
    seconds = float(re.match(r"([0-9.]+) s", shown).group(1))
    assert seconds == pytest.approx(res["expected_wall_seconds"], rel=0.01, abs=0.01), shown
    n = res["calibration"]["jobs"]
    note = page.inner_text("[data-testid=cost-seconds-note]")
    assert note.startswith(f"calibrated on the last {n} job"), note
    if abs(res["calibration"]["factor"] - 1) > 0.05:  # the model's figure differs: not it
        model = res["cost"]["expected_seconds"]
        assert seconds != pytest.approx(model, rel=0.01), (seconds, model)
    shot(page, artifacts / "job-expected-form.png", full_page=True)

    job = _finished_job(server)
    page.goto(server.url + f"/#/jobs/{job['id']}")
    page.wait_for_selector("[data-testid=job-duration]")
    text = page.inner_text("[data-testid=job-duration]")
    served = server.api.get(f"/jobs/{job['id']}").json()
    n = served["calibration"]["jobs"]
    assert (
        f"(expected {fmt_duration(served['expected_wall_seconds'])}, calibrated on the last {n} job"
        in text
    ), text
    shot(page, artifacts / "job-expected-result.png")
