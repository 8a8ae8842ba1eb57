"""A recording's geometry alert on the alerts review (issue 18, item 5): an intervention-level
D1 dip uploaded through the API appears on #/alerts under its line section, saying it comes
from the recording (its id and date), not from a job."""

from __future__ import annotations

import numpy as np
import pytest

from trackvib.geometry import d1_filter

from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE_ID = "RA-L1"
SECTIONS = [
    {"id": "RA", "start_m": 0, "end_m": 600},
    {"id": "RB", "start_m": 600, "end_m": 1000},
]


def test_alerts_page_shows_a_recording_alert(page, server, artifacts):
    api = server.api
    r = api.post(
        "/lines",
        json={"id": LINE_ID, "name": "recorded line", "track": "zhai-2004", "sections": SECTIONS},
    )
    assert r.status_code == 201, r.text
    x = np.arange(0.0, 1000.0 + 0.125, 0.25)
    u = (x - 700.0) / 8.0
    y = -np.where(np.abs(u) <= 0.5, 12.0 * (1 + np.cos(2 * np.pi * u)), 0.0)  # 24 mm dip
    body = {
        "name": "october",
        "recorded_on": "2026-10-01",
        "chainage_m": x.tolist(),
        "longitudinal_level_mm": y.tolist(),
    }
    r = api.post(f"/lines/{LINE_ID}/recordings", json=body)
    assert r.status_code == 201, r.text
    rid = r.json()["id"]
    (alert,) = api.get("/alerts", params={"line_id": LINE_ID}).json()["items"]
    peak = float(np.max(np.abs(d1_filter(x, y / 1000.0)))) * 1000.0
    assert alert["value"] == pytest.approx(peak, abs=1e-3)

    page.goto(server.url + f"/#/alerts?section=line:{LINE_ID}:RB")
    row = page.locator(f"[data-testid=alert-row-{alert['id']}]")
    row.wait_for()
    assert row.get_attribute("data-level") == "intervention"
    assert page.inner_text(f"[data-testid=alert-section-{alert['id']}]") == f"{LINE_ID} · RB"
    origin = page.locator(f"[data-testid=alert-origin-{alert['id']}]")
    assert origin.is_visible()
    assert origin.inner_text() == f"recording {rid} of 2026-10-01"
    assert origin.locator("a").get_attribute("href") == f"#/lines/{LINE_ID}?recording={rid}"
    assert "job" not in page.inner_text(f"[data-testid=alert-job-cell-{alert['id']}]")
    text = row.inner_text()
    assert "Intervention (IL)" in text
    assert f"{peak:.5g} mm\t{alert['limit']:g} mm" in text  # the value as fmt() shows it
    # the section list names the line section with its worst open level
    sec = page.locator(f"[data-testid=section-row-RB][data-scope='line:{LINE_ID}:RB']")
    sec.wait_for()
    assert sec.get_attribute("data-level") == "intervention"
    shot(page, artifacts / "alerts-recording.png", full_page=True)
