"""The study form and a study's progress in real headless Chromium against the real service
(the study service of issue 11): the form on a line, its estimate as the service plans it, a
field error for a bad speed, a run added and removed, the submit, the progress polled until the
study finishes, then the line view with the study's bands and envelopes per run.
Screenshots go to tests/artifacts/ (study-*.png)."""

from __future__ import annotations

import pytest

from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE = {
    "id": "BLS",
    "name": "Study line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "label": "approach", "start_m": 0, "end_m": 60},
        {
            "id": "B",
            "label": "soft",
            "start_m": 60,
            "end_m": 120,
            "track": {"ballast": {"stiffness_N_per_m": 3e7}},
        },
    ],
}


def test_study_form_estimate_submit_progress_and_line_view(page, server, artifacts):
    if server.api.get("/lines/BLS").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    page.goto(server.url + "/#/studies/new?line=BLS")
    page.wait_for_selector("[data-testid=study-form]")
    assert page.input_value("select[data-testid=study-line]") == "BLS"
    assert page.input_value("input[data-testid=study-from]") == "0+000"
    assert page.input_value("input[data-testid=study-to]") == "0+120"
    # a random PSD: the spectrum select lists the service's spectra (GET /presets), in order
    page.select_option("select[data-testid=study-source]", "psd")
    served = server.api.get("/presets").json()["spectra"]
    options = page.eval_on_selector_all(
        "select[data-testid=study-spectrum] option", "os => os.map(o => [o.value, o.textContent])"
    )
    assert options == [[s["name"], s["label"]] for s in served] and len(options) >= 2
    assert page.input_value("select[data-testid=study-spectrum]") == "fra-5"
    assert page.locator("[data-testid=spectra-unavailable]").count() == 0
    shot(page, artifacts / "study-form-spectrum.png")
    page.select_option("select[data-testid=study-source]", "none")

    # a run added, then removed again
    page.click("[data-testid=run-add]")
    assert page.locator("[data-testid^=run-row-]").count() == 2
    page.click("[data-testid=run-remove-1]")
    assert page.locator("[data-testid^=run-row-]").count() == 1

    # a bad speed: the field says so and the study cannot start
    page.fill("[data-testid=run-speed-0]", "-5")
    err = page.locator("[data-testid=err-runs-0-speed_kmh]:not(.hidden)")
    err.wait_for(state="visible")
    assert "km/h" in err.inner_text()
    assert page.locator("[data-testid=study-submit]").is_disabled()

    # fixed: the estimate is the service's own plan of this body
    page.fill("[data-testid=run-speed-0]", "100")
    page.wait_for_function(
        "() => document.querySelector('[data-testid=study-estimate]').dataset.windows !== undefined"
        " && !document.querySelector('[data-testid=run-speed-0]').classList.contains('invalid')"
    )
    est = server.api.post(
        "/studies/estimate",
        json={
            "line_id": "BLS",
            "from_m": 0,
            "to_m": 120,
            "limit_set": "default",
            "runs": [{"vehicle": "manchester-coach", "speed_kmh": 100}],
        },
    ).json()
    text = page.inner_text("[data-testid=study-estimate]")
    windows = page.get_attribute("[data-testid=study-estimate]", "data-windows")
    assert windows == str(est["windows"])
    assert f"{est['windows']} window" in text and f"{est['jobs']} job" in text, text
    assert not page.locator("[data-testid=study-submit]").is_disabled()
    page.fill("input[data-testid=study-label]", "browser study")
    shot(page, artifacts / "study-form.png")
    page.screenshot(path="/tmp/shots/study-form.png", full_page=True)

    page.click("[data-testid=study-submit]")
    page.wait_for_selector("[data-testid=study-progress]")
    sid = int(page.url.split("#/studies/")[1])
    study = server.api.get(f"/studies/{sid}").json()
    assert study["label"] == "browser study" and study["runs"][0]["speed_kmh"] == 100
    page.wait_for_function(
        "() => ['succeeded', 'failed', 'cancelled'].includes("
        "document.querySelector('.study-progress [data-status]')?.dataset.status)",
        timeout=300_000,
    )
    study = server.api.get(f"/studies/{sid}").json()
    assert study["status"] == "succeeded", study
    total = study["progress"]["total"]
    assert f"{total} of {total} window run" in page.inner_text("[data-testid=study-progress-text]")
    assert page.get_attribute("[data-testid=study-progress]", "data-progress") == "1"
    page.screenshot(path="/tmp/shots/study-progress.png", full_page=True)

    # the printable report, fetched with the Bearer header and opened in a new tab
    with page.context.expect_page() as new_tab:
        page.click("[data-testid=study-report]")
    report = new_tab.value
    report.wait_for_function("() => document.body && document.body.innerText.includes('BLS')")
    report.close()

    # the line view with the study: bands from its sections, one envelope per run
    page.click("[data-testid=study-line-view]")
    page.wait_for_selector("#strip-chart .plot-container")
    items = server.api.get(f"/studies/{sid}/sections").json()["items"]
    sections = {s["section_id"]: s for s in items}
    for sec_id in ("A", "B"):
        sec = sections[sec_id]
        # a level reached shows (on a partly covered section too); else OK only if assessed
        want = sec["worst_level"] or ("ok" if sec["assessed"] else "not_assessed")
        assert page.get_attribute(f"[data-testid=band-{sec_id}]", "data-level") == want
    names = page.evaluate("() => document.getElementById('strip-chart').data.map(t => t.name)")
    assert names.count("run 1: manchester-coach 100 km/h") == 2, names  # force, deflection
    n_paths = page.evaluate("""() => [...document.querySelectorAll(
        '#strip-chart .scatterlayer .trace path.js-line')]
        .filter(p => (p.getAttribute('d') || '').length > 20).length""")
    assert n_paths >= 2  # the force and the deflection envelope of the run
    page.click("[data-testid=band-B]")
    page.wait_for_selector("[data-testid=section-panel-B] [data-testid=section-runs]")
    page.click("[data-testid=section-history-load]")
    page.wait_for_selector(f"[data-testid=history-{sid}]")
    page.screenshot(path="/tmp/shots/study-line-view.png", full_page=True)
    shot(page, artifacts / "study-line-view.png", full_page=True)


SOFT = 1.5e6  # N/m: about 1 % of the preset's ballast stiffness, a deliberately weak section


def _finish(server, path: str) -> dict:
    from .conftest import wait_for

    wait_for(
        path,
        lambda: server.api.get(path).json()["status"] in ("succeeded", "failed", "cancelled"),
        timeout=300,
    )
    out = server.api.get(path).json()
    assert out["status"] == "succeeded", out
    return out


def test_alerts_grouped_per_line_section_apart_from_an_adhoc_job(page, server, artifacts):
    from .test_dashboard import WEAK_SCENARIO

    line = {
        "id": "BLA",
        "name": "Alert line",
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
    if server.api.get("/lines/BLA").status_code == 404:
        assert server.api.post("/lines", json=line).status_code == 201
    st = server.api.post(
        "/studies",
        json={
            "line_id": "BLA",
            "from_m": 0,
            "to_m": 120,
            "label": "soft B",
            "runs": [{"vehicle": "manchester-coach", "speed_kmh": 60}],
        },
    )
    assert st.status_code == 202, st.text
    sid = st.json()["id"]
    # an ad-hoc job whose own soft section is also called "B"
    scenario = {
        **WEAK_SCENARIO,
        "sections": [
            {**WEAK_SCENARIO["sections"][0], "id": "A"},
            {**WEAK_SCENARIO["sections"][1], "id": "B"},
        ],
    }
    job = server.api.post("/jobs", json={"scenario": scenario, "label": "ad-hoc B"}).json()
    _finish(server, f"/studies/{sid}")
    _finish(server, f"/jobs/{job['id']}")
    study_alerts = server.api.get("/alerts", params={"study_id": sid}).json()["items"]
    job_alerts = server.api.get("/alerts", params={"job_id": job["id"]}).json()["items"]
    assert any(a["section_id"] == "B" for a in study_alerts), study_alerts
    assert any(a["section_id"] == "B" for a in job_alerts), job_alerts

    page.goto(server.url + "/#/alerts")
    line_group = page.locator("[data-testid='alert-group-line:BLA:B']")
    job_group = page.locator(f"[data-testid='alert-group-job:{job['id']}:B']")
    line_group.wait_for()
    job_group.wait_for()
    head = line_group.locator("tr.group-head").inner_text()
    assert head.startswith("Line BLA · section B · 0+"), head
    assert job_group.locator("tr.group-head").inner_text().startswith(f"Job {job['id']} (ad-hoc)")
    # every study alert on B is in the line group, none in the job's, and the other way round
    in_line = {
        int(t.rsplit("-", 1)[1])
        for t in line_group.locator("tr[data-testid^=alert-row-]").evaluate_all(
            "rs => rs.map(r => r.dataset.testid)"
        )
    }
    in_job = {
        int(t.rsplit("-", 1)[1])
        for t in job_group.locator("tr[data-testid^=alert-row-]").evaluate_all(
            "rs => rs.map(r => r.dataset.testid)"
        )
    }
    assert in_line == {a["id"] for a in study_alerts if a["section_id"] == "B"}
    assert in_job == {a["id"] for a in job_alerts if a["section_id"] == "B"}
    a0 = next(a for a in study_alerts if a["section_id"] == "B")
    assert page.inner_text(f"[data-testid=alert-origin-{a0['id']}]") == f"study {sid}, run 1"
    chain = page.inner_text(f"[data-testid=alert-chainage-{a0['id']}]")
    assert chain.startswith("0+") and 60 <= float(chain.replace("+", "")) <= 120, chain
    # the sections panel lists the line's B and the job's B as two scopes
    page.locator("[data-testid=section-row-B][data-scope='line:BLA:B']").wait_for()
    page.locator(f"[data-testid=section-row-B][data-scope='job:{job['id']}:B']").wait_for()
    scopes = page.locator("[data-testid=section-row-B]").evaluate_all(
        "rs => rs.map(r => r.dataset.scope)"
    )
    assert "line:BLA:B" in scopes and f"job:{job['id']}:B" in scopes
    shot(page, artifacts / "study-alerts.png", full_page=True)
    page.screenshot(path="/tmp/shots/study-alerts.png", full_page=True)

    # the line group's section opens the line view on that section
    page.click(f"[data-testid=alert-section-{a0['id']}]")
    page.wait_for_selector("[data-testid=section-panel-B]")


def test_two_studies_side_by_side_on_the_line_view(page, server):
    if server.api.get("/lines/BLS").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    ids = []
    for speed in (60, 100):
        r = server.api.post(
            "/studies",
            json={
                "line_id": "BLS",
                "from_m": 0,
                "to_m": 120,
                "label": f"{speed} km/h",
                "runs": [{"vehicle": "manchester-coach", "speed_kmh": speed}],
            },
        )
        assert r.status_code == 202, r.text
        ids.append(r.json()["id"])
    for sid in ids:
        _finish(server, f"/studies/{sid}")
    a, b = ids
    page.goto(server.url + f"/#/lines/BLS?study={a}&compare={b}")
    page.wait_for_selector("#strip-chart .plot-container")
    assert page.input_value("select[data-testid=view-compare]") == str(b)
    traces = page.evaluate("""() => document.getElementById('strip-chart').data
        .filter(t => t.name && t.name.includes('run 1'))
        .map(t => ({name: t.name, dash: t.line.dash, n: t.y.length}))""")
    mine = [t for t in traces if t["name"] == f"study {a} · run 1: manchester-coach 60 km/h"]
    other = [t for t in traces if t["name"] == f"study {b} · run 1: manchester-coach 100 km/h"]
    assert len(mine) == 2 and len(other) == 2, traces  # force and deflection of each
    assert {t["dash"] for t in mine} == {"solid"} and {t["dash"] for t in other} == {"dash"}
    page.click("[data-testid=band-B]")
    panel = page.locator("[data-testid=section-panel-B]")
    panel.wait_for()
    assert panel.locator("[data-testid=section-runs]").count() == 2
    assert f"Study {a} results" in panel.inner_text() and f"Study {b} results" in panel.inner_text()
    page.screenshot(path="/tmp/shots/study-compare.png", full_page=True)
