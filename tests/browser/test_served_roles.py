"""The page reads the roles and the role each action needs from GET /auth/roles (issue 20
item 7), not from a typed copy: a tab whose answer is changed on its way (one more role,
``owner``, above admin, needed for the users screen and the audit trail) hides those from the
admin and names the served role in its note; the unchanged answer shows them. Screenshots go
to /tmp/shots/."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .conftest import _tab, login
from .test_dashboard import shot

pytestmark = pytest.mark.browser
SHOTS = Path("/tmp/shots")


def test_the_page_follows_the_served_roles(browser, server):
    real = server.api.get("/auth/roles").json()
    assert real["actions"]["manageUsers"] == real["actions"]["viewAudit"] == real["items"][-1]
    changed = {
        **real,
        "items": [*real["items"], "owner"],
        "actions": {**real["actions"], "manageUsers": "owner", "viewAudit": "owner"},
    }
    served: list[str] = []

    def serve_changed(route) -> None:
        served.append(route.request.url)
        route.fulfill(status=200, content_type="application/json", body=json.dumps(changed))

    context, page = _tab(browser)
    try:
        page.route("**/api/v1/auth/roles", serve_changed)
        login(page, server, "admin")
        # the jobs list the login leads to is drawn first (it appends after an await)
        page.wait_for_selector("[data-testid=new-job]:has-text('+ New scenario')")
        page.goto(server.url + "/#/users")
        note = page.wait_for_selector("[data-testid=users-role-note]").inner_text()
        assert "needs the owner role" in note, note  # the served role, not a typed "admin"
        assert page.inner_text("#main").count("Jobs") == 0  # the users page alone
        assert served, "the page never asked GET /api/v1/auth/roles"
        # the admin is below the served "owner": no users or audit entry in the top bar
        assert page.is_hidden("[data-testid=nav-users]")
        assert page.is_hidden("[data-testid=nav-audit]")
        SHOTS.mkdir(parents=True, exist_ok=True)
        shot(page, SHOTS / "served-roles-owner.png")
    finally:
        context.close()
    assert not page.console_log.errors, "\n".join(page.console_log.errors)

    context, page = _tab(browser)  # the service's own answer: the admin manages users
    try:
        login(page, server, "admin")
        page.wait_for_selector("[data-testid=nav-users]", state="visible")
        assert page.is_visible("[data-testid=nav-audit]")
    finally:
        context.close()
    assert not page.console_log.errors, "\n".join(page.console_log.errors)
