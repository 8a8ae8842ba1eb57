"""What a person sees for a section no wheel reached: grey "not assessed" with the covered
stretch on the result page, the section page and the alerts review, never "OK"."""

from __future__ import annotations

import pytest

from helpers import coverage_repro, wait_for

pytestmark = pytest.mark.browser

REPRO = coverage_repro("NA-")
GREY = "rgb(86, 98, 109)"  # .lvl-not_assessed text colour (#56626d)


@pytest.fixture(scope="module")
def repro_job(server) -> dict:
    job = server.api.post("/jobs", json={"scenario": REPRO, "label": "coverage repro"}).json()
    wait_for(
        "the coverage job",
        lambda: server.api.get(f"/jobs/{job['id']}").json()["status"] in ("succeeded", "failed"),
        timeout=180,
    )
    res = server.api.get(f"/jobs/{job['id']}/result").json()
    assert server.api.get(f"/jobs/{job['id']}").json()["status"] == "succeeded"
    return {"id": job["id"], "result": res}


def _covered_to(repro_job) -> float:
    s2 = next(s for s in repro_job["result"]["sections"] if s["id"] == "NA-S2")
    return s2["covered_to_m"]


def _grey(page, locator) -> None:
    assert locator.evaluate("e => getComputedStyle(e).color") == GREY


def test_result_page_says_not_assessed_never_ok(page, server, repro_job, artifacts):
    # S9 (140-150 m) lies beyond the covered stretch: "not reached", not "covered up to 1xx m"
    assert _covered_to(repro_job) < 140
    stretch = "not reached"
    page.goto(server.url + f"/#/jobs/{repro_job['id']}")
    badge = page.locator("[data-testid=section-level-NA-S9] .badge")
    badge.wait_for()
    assert (
        badge.inner_text().strip() == f"○ not assessed ({stretch})"
        or badge.inner_text().strip() == f"not assessed ({stretch})"
    )
    _grey(page, badge)
    # the sections table and the checks table never say OK for this job's sections
    assert page.locator("#sections-summary .lvl-ok").count() == 0
    rows = page.locator("#checks-table tr[data-section=NA-S9]")
    assert rows.count() > 0
    for i in range(rows.count()):
        cell = rows.nth(i).locator(".badge")
        assert "not assessed" in cell.inner_text() and stretch in cell.inner_text()
        _grey(page, cell)
    assert page.locator("#checks-table .lvl-ok").count() == 0
    # the alerts panel names the sections not assessed instead of "every section stayed below"
    note = page.locator("#job-alerts [data-testid=not-assessed]")
    note.wait_for()
    assert f"NA-S9 ({stretch})" in note.inner_text()
    assert "every section stayed below" not in page.inner_text("#job-alerts")
    card = page.inner_text("[data-testid=card-worst-level]")
    assert "not assessed" in card and "OK" not in card
    # the envelope plot's section bands say "not assessed" with the stretch, in grey
    page.wait_for_function(
        "() => { const d = document.getElementById('envelope-plot');"
        " return d && d.data && d.data.length > 0; }"
    )
    bands = page.evaluate(
        "document.getElementById('envelope-plot').layout.annotations.map(a => a.text)"
    )
    s9_band = next(t for t in bands if "NA-S9" in t)
    assert f"not assessed ({stretch})" in s9_band and "OK" not in " ".join(bands)
    page.locator("#envelope-plot").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "coverage-result-envelope.png"))
    page.locator("#sections-summary").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "coverage-result-sections.png"))
    page.locator("#checks-table tr[data-section=NA-S9]").first.scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "coverage-result-checks.png"))


def test_section_page_and_alerts_review_say_not_assessed(page, server, repro_job, artifacts):
    stretch = "not reached"
    page.goto(server.url + "/#/sections/NA-S9")
    head = page.locator("[data-testid=section-not-assessed]")
    head.wait_for()
    assert f"job {repro_job['id']}" in head.inner_text()
    assert f"not assessed ({stretch})" in head.inner_text()
    _grey(page, head.locator(".badge"))
    assert page.locator("[data-testid=section-worst] .lvl-ok").count() == 0
    table = page.locator("#section-checks tbody tr")
    assert table.count() > 0
    for i in range(table.count()):
        assert f"not assessed ({stretch})" in table.nth(i).inner_text()
    assert page.locator("#section-checks .lvl-ok").count() == 0
    page.screenshot(path=str(artifacts / "coverage-section.png"), full_page=True)

    page.goto(server.url + "/#/alerts")
    cell = page.locator("[data-testid=section-level-NA-S9]")
    cell.wait_for()
    assert f"not assessed ({stretch})" in cell.inner_text()
    assert cell.locator(".lvl-ok").count() == 0
    _grey(page, cell.locator(".badge"))
    cell.scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "coverage-alerts.png"))


def _band_labels(page) -> dict[str, str]:
    """The envelope plot's drawn section labels, by section id (HTML tags dropped)."""
    texts = page.evaluate(
        "document.getElementById('envelope-plot').layout.annotations.map(a => a.text)"
    )
    out = {}
    for t in texts:
        head, _, rest = t.partition("<br>")
        out[head.replace("<b>", "").replace("</b>", "").split(" ")[0]] = rest
    return out


def test_envelope_bands_say_not_checked_and_not_assessed(page, server, repro_job, artifacts):
    """Issue 18, item 2: the pad-force envelope (no limit set checks pad force) read "OK" on
    every section, even S9 that no wheel reached."""
    served = server.api.get("/quantities").json()["items"]
    # no quantity is read from the pad-force envelope (the served list says so)
    assert "pad_force_kN" not in [q.get("envelope") for q in served]
    rail = next(q for q in served if q["name"] == "rail_deflection_mm")
    sections = {s["id"]: s for s in repro_job["result"]["sections"]}

    page.goto(server.url + f"/#/jobs/{repro_job['id']}")
    page.wait_for_function(
        "() => { const d = document.getElementById('envelope-plot');"
        " return d && d.data && d.data.length > 0; }"
    )
    page.select_option("#envelope-quantity", "pad_force_kN")
    page.wait_for_function(
        "() => document.getElementById('envelope-plot').data[0].name.startsWith('Rail pad force')"
    )
    labels = _band_labels(page)
    assert set(labels) == set(sections)
    assert all(v == "not checked" for v in labels.values()), labels
    page.locator("#envelope-plot").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "coverage-envelope-pad-force.png"))

    # a checked quantity (rail deflection) on a section not reached: "not assessed (not reached)"
    assert sections["NA-S9"]["assessed"] is False
    assert sections["NA-S9"]["coverage_note"] == "not reached"
    page.select_option("#envelope-quantity", rail["envelope"])
    page.wait_for_function(
        "() => document.getElementById('envelope-plot').data[0].name.startsWith('Rail deflection')"
    )
    labels = _band_labels(page)
    assert labels["NA-S9"] == "not assessed (not reached)"
    for sid in sections:  # none of them was assessed: none reads OK
        assert labels[sid].startswith("not assessed") or "partly covered" in labels[sid]
        assert "OK" not in labels[sid]
    page.screenshot(path=str(artifacts / "coverage-envelope-rail.png"))
