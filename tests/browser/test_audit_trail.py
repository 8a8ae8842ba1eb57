"""The audit trail in the dashboard (issue 10, item 2): a limit set's History panel (who saved
which version, what changed), the allow-missing confirmation, who acknowledged or resolved an
alert and why (a comment is required to resolve), the re-check control on a result, and the
admin-only Audit page. Screenshots go to tests/artifacts/."""

from __future__ import annotations

import copy

import pytest

from .conftest import login
from .test_dashboard import ensure_weak_job, shot

pytestmark = pytest.mark.browser

LEVELS = ("alert", "intervention", "immediate_action")


def norm_level(level: str | None) -> str:
    """The dashboard's data-level of a check level (state/levels.js: no level -> 'ok')."""
    return level if level in LEVELS else "ok"


def default_quantities(server) -> dict:
    return server.api.get("/limit-sets/default").json()["quantities"]


def test_limit_set_edited_twice_shows_both_versions_with_who_and_what(page, server, artifacts):
    quantities = default_quantities(server)
    assert "rail_deflection_mm" in quantities
    dropped = sorted(q for q in quantities if q != "rail_deflection_mm")[0]
    r = server.api.post(
        "/limit-sets",
        json={"name": "hist-set", "description": "history test", "quantities": quantities},
    )
    assert r.status_code in (200, 201), r.text
    assert r.json()["version"] == 1
    old_alert = quantities["rail_deflection_mm"]["alert"]
    admin = server.users["admin"][0]

    page.goto(server.url + "/#/limits/hist-set")
    page.wait_for_selector("[data-testid=ls-version-1]")
    assert "version 1" in page.inner_text("[data-testid=ls-version]")

    # edit 1: a tighter alert level
    page.fill("[data-testid=ls-rail_deflection_mm-alert]", "1.25")
    page.click("[data-testid=ls-save]")
    page.wait_for_selector("[data-testid=ls-saved]")
    assert "version 2" in page.inner_text("[data-testid=ls-saved]")
    page.wait_for_selector("[data-testid=ls-version-2]")

    # edit 2: stop checking a quantity the default set checks: refused in plain words, then
    # saved with the explicit confirmation (allow_missing)
    page.console_log.expect(422, "/api/v1/limit-sets/hist-set")
    page.uncheck(f"[data-testid=ls-{dropped}-enabled]")
    page.click("[data-testid=ls-save]")
    page.wait_for_selector("[data-testid=ls-missing]")
    missing_text = page.inner_text("[data-testid=ls-missing]")
    assert dropped in missing_text and "not saved" in missing_text.lower()
    assert server.api.get("/limit-sets/hist-set").json()["version"] == 2  # refused: unchanged
    page.click("[data-testid=ls-allow-missing]")
    page.wait_for_selector("[data-testid=ls-saved]")
    assert "version 3" in page.inner_text("[data-testid=ls-saved]")
    got = server.api.get("/limit-sets/hist-set").json()
    assert got["version"] == 3 and dropped not in got["quantities"]
    assert got["quantities"]["rail_deflection_mm"]["alert"] == 1.25

    # the History panel after a reload: three versions, newest first, with who and what
    page.reload()
    page.wait_for_selector("[data-testid=ls-version-3]")
    order = page.eval_on_selector_all(
        "[data-testid=ls-history-table] tbody tr", "rs => rs.map(r => r.dataset.testid)"
    )
    assert order == ["ls-version-3", "ls-version-2", "ls-version-1"]
    versions = server.api.get("/limit-sets/hist-set/versions").json()["items"]
    by_version = {v["version"]: v for v in versions}
    for v in (1, 2, 3):
        assert page.inner_text(f"[data-testid=ls-version-{v}-user]") == by_version[v]["user"]
    assert by_version[2]["user"] == admin and by_version[3]["user"] == admin
    v2 = page.inner_text("[data-testid=ls-version-2-changes]")
    assert "rail_deflection_mm" in v2 and f"{old_alert:g} → 1.25" in v2
    v3 = page.inner_text("[data-testid=ls-version-3-changes]")
    assert f"removed {dropped}" in v3 and "rail_deflection_mm" not in v3
    assert "created" in page.inner_text("[data-testid=ls-version-1-changes]")
    page.locator("#limit-set-history").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "limit-set-history.png"))


def test_resolve_needs_a_comment_and_the_review_shows_who_and_why(anon_page, server, artifacts):
    ensure_weak_job(server)
    items = server.api.get("/alerts", params={"section": "S2", "limit": 200}).json()["items"]
    unresolved = [a for a in items if a["status"] != "resolved"]
    assert unresolved, "the weak job raised no alert left unresolved"
    alert_id = unresolved[-1]["id"]

    # the service refuses a resolve without a comment
    r = server.api.post(f"/alerts/{alert_id}/resolve", json={})
    assert r.status_code == 422 and "comment" in r.text

    page = anon_page
    login(page, server, "engineer")
    engineer = server.users["engineer"][0]
    assert not page.locator("[data-testid=nav-audit]").is_visible()  # admins only
    page.goto(server.url + "/#/audit")
    page.wait_for_selector("[data-testid=audit-role-note]")
    page.goto(server.url + "/#/alerts?section=S2")
    page.click(f"[data-testid=alert-resolve-{alert_id}]")
    submit = page.locator(f"[data-testid=resolve-submit-{alert_id}]")
    assert submit.is_disabled()  # no comment yet
    page.fill(f"[data-testid=resolve-comment-{alert_id}]", "   ")
    assert submit.is_disabled()  # blanks are no comment
    # a comment the service refuses (over its 4000 characters): its 422 shows on the field
    page.console_log.expect(422, f"/api/v1/alerts/{alert_id}/resolve")
    page.fill(f"[data-testid=resolve-comment-{alert_id}]", "x" * 4001)
    assert submit.is_enabled()
    submit.click()
    page.wait_for_selector(f"[data-testid=resolve-error-{alert_id}]:visible")
    assert server.api.get(f"/alerts/{alert_id}").json()["status"] != "resolved"

    why = "ballast tamped and re-measured on 12 Dec"
    page.fill(f"[data-testid=resolve-comment-{alert_id}]", why)
    submit.click()
    page.wait_for_selector(f"[data-testid=alert-row-{alert_id}][data-status=resolved]")

    page.reload()
    page.wait_for_selector(f"[data-testid=alert-row-{alert_id}][data-status=resolved]")
    note = page.inner_text(f"[data-testid=alert-ack-note-{alert_id}]")
    assert f"resolved by {engineer}" in note and why in note
    stored = server.api.get(f"/alerts/{alert_id}").json()
    assert stored["resolved_by"] == engineer and stored["resolve_comment"] == why
    shot(page, artifacts / "alerts-resolved.png")


def test_audit_page_lists_events_for_admins_only(page, server, artifacts):
    r = server.api.post(
        "/limit-sets", json={"name": "audit-probe", "quantities": default_quantities(server)}
    )
    assert r.status_code in (200, 201), r.text
    events = server.api.get(
        "/audit", params={"action": "limit_set.create", "target_id": "audit-probe"}
    ).json()["items"]
    assert len(events) == 1

    assert page.locator("[data-testid=nav-audit]").is_visible()
    page.click("[data-testid=nav-audit]")
    page.wait_for_selector("[data-testid=audit-table]")
    # newest first, as the service lists them
    ids = page.eval_on_selector_all("#audit-table tbody tr", "rs => rs.map(r => r.dataset.testid)")
    newest = server.api.get("/audit", params={"limit": len(ids)}).json()["items"]
    assert ids == [f"audit-row-{e['id']}" for e in newest]

    page.select_option("[data-testid=audit-action]", "limit_set.create")
    page.wait_for_function(
        "() => { const rs = [...document.querySelectorAll('#audit-table tbody tr')];"
        " return rs.length > 0 && rs.every(r => r.dataset.action === 'limit_set.create'); }"
    )
    page.fill("[data-testid=audit-target-id]", "audit-probe")
    page.wait_for_function("() => document.querySelectorAll('#audit-table tbody tr').length === 1")
    row = page.locator(f"[data-testid=audit-row-{events[0]['id']}]")
    text = row.inner_text()
    assert events[0]["user"] in text and "audit-probe" in text and "limit_set.create" in text
    shot(page, artifacts / "audit.png")


def test_recheck_control_shows_levels_beside_the_stored_ones(page, server, artifacts):
    job_id = ensure_weak_job(server)
    job = server.api.get(f"/jobs/{job_id}").json()
    stored = {
        (c["section_id"], c["quantity"]): c
        for c in server.api.get(f"/jobs/{job_id}/result").json()["checks"]
    }
    key = ("S2", "rail_deflection_mm")
    assert stored[key]["level"] in LEVELS  # the soft spot is flagged by the default set

    # "lenient" version 1 does not flag the deflection; version 2 is the default's levels again
    quantities = default_quantities(server)
    lenient = copy.deepcopy(quantities)
    lenient["rail_deflection_mm"].update(alert=100.0, intervention=200.0, immediate_action=300.0)
    r = server.api.post("/limit-sets", json={"name": "lenient", "quantities": lenient})
    assert r.status_code in (200, 201), r.text
    r = server.api.put("/limit-sets/lenient", json={"quantities": quantities})
    assert r.status_code == 200 and r.json()["version"] == 2, r.text

    page.goto(server.url + f"/#/jobs/{job_id}")
    page.wait_for_selector("[data-testid=checks-table]")
    meta = page.inner_text("[data-testid=job-limit-set]")
    assert job["limit_set"] in meta and f"version {job['limit_set_version']}" in meta

    def recheck(version: str) -> dict:
        page.select_option("[data-testid=recheck-set]", "lenient")
        page.fill("[data-testid=recheck-version]", version)
        page.click("[data-testid=recheck-run]")
        page.wait_for_selector("[data-testid=recheck-head]")
        want = 2 if version == "" else int(version)
        page.wait_for_selector(f"[data-testid=recheck-head]:has-text('lenient v{want}')")
        body = {"limit_set": "lenient", **({"version": int(version)} if version else {})}
        answer = server.api.post(f"/jobs/{job_id}/recheck", json=body).json()
        assert answer["limit_set_version"] == want
        return {(c["section_id"], c["quantity"]): c for c in answer["checks"]}

    cell = "[data-testid=recheck-S2-rail_deflection_mm]"
    v1 = recheck("1")
    assert v1[key]["level"] is None
    assert page.get_attribute(cell, "data-level") == "ok"
    # the stored level stays beside it, and the page says the re-check is not stored
    assert page.get_attribute(
        "[data-testid=check-S2-rail_deflection_mm]", "data-level"
    ) == norm_level(stored[key]["level"])
    assert "not stored" in page.inner_text("[data-testid=recheck-head]")
    page.locator("#checks-panel").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "recheck.png"))

    latest = recheck("")
    assert page.get_attribute(cell, "data-level") == norm_level(latest[key]["level"])
    assert latest[key]["level"] == stored[key]["level"]
    # nothing stored: the job's checks are those of its own run
    again = {
        (c["section_id"], c["quantity"]): c["level"]
        for c in server.api.get(f"/jobs/{job_id}/result").json()["checks"]
    }
    assert again == {k: c["level"] for k, c in stored.items()}


def test_viewer_sees_the_checked_version_but_no_recheck(anon_page, server):
    job_id = ensure_weak_job(server)
    login(anon_page, server, "viewer")
    anon_page.goto(server.url + f"/#/jobs/{job_id}")
    anon_page.wait_for_selector("[data-testid=checks-table]")
    assert "version" in anon_page.inner_text("[data-testid=job-limit-set]")
    assert anon_page.locator("[data-testid=recheck-run]").count() == 0
