"""The printable report in real Chromium (issue 18 item 14): the study page's *Printable report*
is a plain link (not a blob: URL) that opens in a new tab, and in a tab that never logged in;
its exceedances' lengths are the ones the served envelope gives (computed again here), the
quantities are labels, and every tick label of the strip chart is drawn inside its SVG."""

from __future__ import annotations

import pytest

from helpers import wait_for

from .test_dashboard import shot
from .test_study_form import SOFT

pytestmark = pytest.mark.browser

LINE = {
    "id": "BRP",
    "name": "Report line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "label": "firm", "start_m": 0, "end_m": 60},
        {
            "id": "B",
            "label": "very soft",
            "start_m": 60,
            "end_m": 120,
            "track": {"ballast": {"stiffness_N_per_m": SOFT}},
        },
    ],
}


def expected_stretch(x_m, values, start_m, end_m, limit, direction) -> float | None:
    """Length (m) of [start_m, end_m] where the per-sleeper envelope reaches ``limit``: each
    sleeper stands for the half bays either side of it, clipped to the section."""
    pts = sorted((x, v) for x, v in zip(x_m, values, strict=True) if v is not None)
    total, any_hit = 0.0, False
    for i, (x, v) in enumerate(pts):
        hit = v >= limit if direction == "above" else v <= limit
        if not (start_m <= x <= end_m and hit):
            continue
        lo = (x + pts[i - 1][0]) / 2 if i else x
        hi = (x + pts[i + 1][0]) / 2 if i + 1 < len(pts) else x
        total += max(min(hi, end_m) - max(lo, start_m), 0.0)
        any_hit = True
    return total if any_hit else None


TICKS_INSIDE = """() => [...document.querySelectorAll('svg')].map((svg) => {
    const vb = svg.viewBox.baseVal;
    return [...svg.querySelectorAll('text.tick')].map((t) => {
        const b = t.getBBox();
        return {text: t.textContent, left: b.x, right: b.x + b.width,
                min: vb.x, max: vb.x + vb.width};
    });
})"""


def test_report_link_opens_in_a_new_tab_and_without_login(page, server, browser, artifacts):
    if server.api.get("/lines/BRP").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    r = server.api.post(
        "/studies",
        json={
            "line_id": "BRP",
            "from_m": 0,
            "to_m": 120,
            "label": "report",
            "runs": [{"vehicle": "manchester-coach", "speed_kmh": 120}],
        },
    )
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    final = ("succeeded", "failed", "cancelled")
    wait_for(
        f"study {sid}",
        lambda: server.api.get(f"/studies/{sid}").json()["status"] in final,
        timeout=1200,  # a loaded 2-core box: the deadline only bounds a hung study
    )
    assert server.api.get(f"/studies/{sid}").json()["status"] == "succeeded"

    # what the report must say, from the API: every assessed check at a level, its length
    specs = {q["name"]: q for q in server.api.get("/quantities").json()["items"]}
    expected = []
    for sec in server.api.get(f"/studies/{sid}/sections").json()["items"]:
        for run in sec["runs"]:
            for chk in run["checks"]:
                if not chk["level"] or not chk["assessed"]:
                    continue
                env = server.api.get(
                    f"/studies/{sid}/envelope", params={"quantity": chk["quantity"]}
                ).json()["runs"][run["run"]]
                spec = specs[chk["quantity"]]
                length = expected_stretch(
                    env["chainage_m"],
                    env["values"],
                    sec["start_m"],
                    sec["end_m"],
                    chk["limits"][chk["level"]],
                    spec["direction"],
                )
                expected.append((spec["label"], length))
    assert expected, "the very soft section B reaches no level: the test line needs softer B"

    page.goto(server.url + f"/#/studies/{sid}")
    link = page.locator("a[data-testid=study-report]")
    link.wait_for()
    href = link.get_attribute("href")
    assert not href.startswith("blob:") and href.startswith(f"/api/v1/studies/{sid}/report?key=")
    with page.context.expect_page() as new_tab:
        link.click()
    report = new_tab.value
    report.wait_for_load_state()
    assert report.url == server.url + href  # the address bar shows the stable URL
    text = report.inner_text("body")
    assert f"Study {sid}: line BRP" in text
    table = text.split("Exceedances", 1)[1].split("Sections", 1)[0]
    for label, length in expected:
        assert label in table, (label, table)
        want = "under one sleeper bay" if length is None else f"{length:.1f} m"
        assert want in table, (want, table)
    for name in specs:
        assert name not in text  # labels, not the quantities' keys
    strips = report.evaluate(TICKS_INSIDE)
    assert len(strips) >= 2
    for ticks in strips:
        assert ticks[-1]["text"] == "0+120"
        for t in ticks:
            assert t["min"] <= t["left"] and t["right"] <= t["max"], t
    shot(report, artifacts / "study-report.png", full_page=True)
    report.close()

    # shared: a tab that never logged in opens the same link; without the key it is refused
    context = browser.new_context()
    try:
        other = context.new_page()
        resp = other.goto(server.url + href)
        assert resp.status == 200 and f"Study {sid}: line BRP" in other.inner_text("body")
        resp = other.goto(server.url + href.split("?")[0])
        assert resp.status == 401
        assert "report link" in other.inner_text("body")
    finally:
        context.close()
