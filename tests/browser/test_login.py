"""The dashboard's login (issue 10, item 1), in real Chromium against the real service: a tab
that has not logged in lands on the login page, a wrong password is refused with a message, the
right one enters and goes back to the page asked for, the token lives in sessionStorage and is
sent as the Bearer header (no cookie is ever set), a viewer sees no write action and a 403 reads
as a plain sentence, a refused token sends the user to the login page and back, and logging out
returns to the login page. Screenshots go to tests/artifacts/."""

from __future__ import annotations

import pytest

from .conftest import login
from .test_dashboard import ensure_weak_job, shot

pytestmark = pytest.mark.browser

TOKEN_JS = "sessionStorage.getItem('trackvib.token')"


def test_login_wrong_then_right_password_token_in_session_storage_no_cookie(
    anon_page, server, artifacts
):
    page = anon_page
    name, password = server.users["admin"]
    # asking for a page without a token shows the login page, remembering where to go after
    page.goto(server.url + "/#/alerts")
    page.wait_for_selector("[data-testid=login-form]")
    assert page.evaluate("location.hash") == "#/login?next=%23%2Falerts"
    assert page.locator("[data-testid=session-user]").count() == 0
    assert not page.locator("[data-testid=nav-jobs]").is_visible()  # no nav before logging in
    # the health bar needs no token
    page.wait_for_function(
        "() => document.querySelector('[data-testid=health]').textContent"
        ".startsWith('service online')"
    )
    # it names the queue backend (the embedded one has no broker to report)
    bar = page.text_content("[data-testid=health]")
    assert " · embedded · " in bar and "broker" not in bar, bar
    shot(page, artifacts / "login.png")

    # a wrong password: a message, no token, still on the login page
    page.console_log.expect(401, "/api/v1/auth/login")
    page.fill("[data-testid=login-username]", name)
    page.fill("[data-testid=login-password]", password + "-wrong")
    page.click("[data-testid=login-submit]")
    err = page.locator("[data-testid=login-error]")
    err.wait_for()
    assert "Wrong user name or password" in err.inner_text()
    assert page.evaluate(TOKEN_JS) is None
    assert page.input_value("[data-testid=login-password]") == ""
    assert page.input_value("[data-testid=login-username]") == name
    shot(page, artifacts / "login-wrong-password.png")

    # the right password: back to the page asked for, the user and role in the top bar
    page.fill("[data-testid=login-password]", password)
    with page.expect_request(lambda r: "/api/v1/alerts" in r.url) as req:
        page.click("[data-testid=login-submit]")
    page.wait_for_selector("#alerts-box")
    assert page.evaluate("location.hash") == "#/alerts"
    assert page.locator("[data-testid=session-user]").inner_text().split() == [name, "admin"]
    token = page.evaluate(TOKEN_JS)
    assert token and len(token) >= 20
    assert req.value.headers.get("authorization") == f"Bearer {token}"
    # nothing but sessionStorage holds it: no cookie, nothing in localStorage
    assert page.context.cookies() == []
    assert page.evaluate("document.cookie") == ""
    assert token not in page.evaluate("JSON.stringify(Object.assign({}, localStorage))")
    # the same token is what the service knows this user by
    me = server.api.get("/auth/me", headers={"Authorization": f"Bearer {token}"})
    assert me.status_code == 200 and me.json() == {"name": name, "role": "admin"}
    # a reload of the tab keeps the session (sessionStorage lives as long as the tab)
    page.reload()
    page.wait_for_selector(f"[data-testid=session-user]:has-text('{name}')")
    page.wait_for_selector("#alerts-box")
    shot(page, artifacts / "after-login-alerts.png")


def test_log_out_returns_to_the_login_page_and_forgets_the_token(page, server, artifacts):
    page.goto(server.url + "/#/jobs")
    page.wait_for_selector("#jobs-body")
    shot(page, artifacts / "after-login-jobs.png")
    assert page.evaluate(TOKEN_JS)
    page.click("[data-testid=logout]")
    page.wait_for_selector("[data-testid=login-form]")
    assert page.evaluate("location.hash").startswith("#/login")
    assert page.evaluate(TOKEN_JS) is None
    assert page.locator("[data-testid=session-user]").count() == 0
    # the pages are closed again without a token, even by going back
    page.go_back()
    page.wait_for_selector("[data-testid=login-form]")
    page.goto(server.url + "/#/limits")
    page.wait_for_selector("[data-testid=login-form]")
    assert page.evaluate("location.hash") == "#/login?next=%23%2Flimits"


def test_viewer_sees_no_write_action_and_a_403_is_a_plain_message(anon_page, server, artifacts):
    page = anon_page
    job_id = ensure_weak_job(server)
    login(page, server, "viewer")
    assert page.locator("[data-testid=session-role]").inner_text() == "viewer"

    # the scenario form: no submit button, a note why; the form can still be checked and saved
    page.goto(server.url + "/#/new")
    page.wait_for_selector("[data-testid=in-vehicle-preset]")
    page.wait_for_selector("[data-testid=submit-role-note]")
    assert page.locator("[data-testid=submit-job]").count() == 0
    assert "engineer role" in page.locator("[data-testid=submit-role-note]").inner_text()
    assert page.locator("[data-testid=save-json]").is_visible()
    # checking with the service (POST /scenarios/validate) needs the engineer role too
    page.wait_for_function(
        "() => document.querySelector('[data-testid=validation-state]').textContent"
        ".includes('needs the engineer role')"
    )
    shot(page, artifacts / "viewer-new.png")

    # the jobs list and the result: open and re-run, but no cancel or delete
    page.goto(server.url + "/#/jobs")
    page.wait_for_selector(f"[data-testid=job-row-{job_id}]")
    assert page.locator(f"[data-testid=job-open-{job_id}]").is_visible()
    assert page.locator("[data-testid^=job-delete-]").count() == 0
    assert page.locator("[data-testid^=job-cancel-]").count() == 0

    # the alerts: shown, with no acknowledge or resolve button
    page.goto(server.url + "/#/alerts?section=S2")
    page.wait_for_selector("#alerts-table [data-testid^=alert-row-]")
    assert (
        page.locator(
            "[data-testid^=alert-ack-]:not([data-testid^=alert-ack-note-])"
            ":not([data-testid^=alert-ack-form-])"
        ).count()
        == 0
    )
    assert page.locator("[data-testid^=alert-resolve-]").count() == 0

    # the limit sets: read only, no new, no save
    page.goto(server.url + "/#/limits")
    page.wait_for_selector("[data-testid=ls-readonly]")
    assert page.locator("[data-testid=new-limit-set]").count() == 0
    assert page.locator("[data-testid=ls-save]").count() == 0
    assert page.locator("[data-testid=ls-readonly]").evaluate("f => f.disabled") is True
    assert "admin role" in page.locator("[data-testid=ls-role-note]").inner_text()

    # what the service refuses (403) reads as a plain sentence through the dashboard's client
    page.console_log.expect(403, f"/api/v1/jobs/{job_id}")
    msg = page.evaluate(
        """async (id) => {
            const { api } = await import('/static/js/api.js');
            try { await api.remove(id); return 'deleted'; }
            catch (e) { return `${e.status} ${e.message}`; }
        }""",
        job_id,
    )
    assert msg == "403 Your role (viewer) cannot do this."
    assert server.api.get(f"/jobs/{job_id}").status_code == 200


def test_engineer_may_submit_but_not_delete(anon_page, server):
    page = anon_page
    job_id = ensure_weak_job(server)
    login(page, server, "engineer")
    page.goto(server.url + "/#/new")
    page.wait_for_selector("[data-testid=submit-job]")
    assert page.locator("[data-testid=submit-role-note]").count() == 0
    page.wait_for_function(
        "() => document.querySelector('[data-testid=validation-state]').textContent.includes('✓')"
    )
    page.goto(server.url + "/#/jobs")
    page.wait_for_selector(f"[data-testid=job-row-{job_id}]")
    assert page.locator("[data-testid^=job-delete-]").count() == 0
    page.goto(server.url + "/#/alerts?section=S2")
    page.wait_for_selector("#alerts-table [data-testid^=alert-row-]")
    unresolved = page.locator(
        "#alerts-table tr[data-testid^=alert-row-]:not([data-status=resolved])"
    )
    assert page.locator("[data-testid^=alert-resolve-]").count() == unresolved.count()


def test_a_refused_token_sends_to_the_login_page_and_back(page, server):
    page.goto(server.url + "/#/limits")
    page.wait_for_selector("[data-testid=limits-table]")
    # the token stops being valid (as when it is revoked): the next call answers 401
    page.console_log.expect(401, "/api/v1/auth/me")
    page.evaluate("sessionStorage.setItem('trackvib.token', 'not-a-valid-token')")
    page.reload()
    page.wait_for_selector("[data-testid=login-form]")
    page.wait_for_selector("[data-testid=login-expired]")
    assert page.evaluate("location.hash").startswith("#/login?next=%23%2Flimits")
    assert page.evaluate(TOKEN_JS) is None
    name, password = server.users["admin"]
    page.fill("[data-testid=login-username]", name)
    page.fill("[data-testid=login-password]", password)
    page.click("[data-testid=login-submit]")
    page.wait_for_selector("[data-testid=limits-table]")
    assert page.evaluate("location.hash") == "#/limits"
