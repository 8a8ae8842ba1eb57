"""The admin's user screen (issue 18): #/users lists the users with their roles and the tokens;
an admin creates a user, changes its role, disables and enables it, and revokes a token, each
seen in the visible table and checked against the API. The roles offered are GET /roles. A
non-admin has no nav entry and gets a plain refusal. Screenshots go to /tmp/shots/."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from .conftest import logged_in_tab
from .test_dashboard import shot

pytestmark = pytest.mark.browser
SHOTS = Path("/tmp/shots")


@pytest.fixture
def engineer_tab(browser, server) -> Iterator[Any]:
    """A tab logged in as the engineer test user."""
    yield from logged_in_tab(browser, server, "engineer")


NAME = "ui-user-1"


def _cell(page, testid: str) -> str:
    return page.inner_text(f"[data-testid={testid}]").strip()


def test_admin_creates_a_user_changes_its_role_disables_it_and_revokes_a_token(page, server):
    SHOTS.mkdir(parents=True, exist_ok=True)
    api = server.api
    # the entry shows once the service's roles are loaded too, which may come after the name
    # in the top bar (the login's wait): wait for it, do not read it at once
    page.wait_for_selector("[data-testid=nav-users]", state="visible")
    page.click("[data-testid=nav-users]")
    page.wait_for_selector("[data-testid=users-table]")
    # the users the service has, with their roles
    for u in api.get("/users").json()["items"]:
        assert _cell(page, f"user-role-text-{u['name']}") == u["role"]
    # the roles offered are the service's list, in its order
    offered = page.eval_on_selector_all(
        "[data-testid=user-new-role] option", "os => os.map(o => o.value)"
    )
    assert offered == api.get("/roles").json()["items"]

    # create
    page.fill("[data-testid=user-new-name]", NAME)
    page.select_option("[data-testid=user-new-role]", "viewer")
    page.fill("[data-testid=user-new-password]", "a-long-password-1")
    page.click("[data-testid=user-new-submit]")
    page.wait_for_selector(f"[data-testid=user-row-{NAME}]")
    assert _cell(page, f"user-role-text-{NAME}") == "viewer"
    assert _cell(page, f"user-state-{NAME}") == "active"
    users = {u["name"]: u for u in api.get("/users").json()["items"]}
    assert users[NAME]["role"] == "viewer" and users[NAME]["can_log_in"] is True

    # change its role
    page.select_option(f"[data-testid=user-role-{NAME}]", "engineer")
    page.wait_for_selector(f"[data-testid=user-row-{NAME}][data-role=engineer]")
    assert _cell(page, f"user-role-text-{NAME}") == "engineer"
    users = {u["name"]: u for u in api.get("/users").json()["items"]}
    assert users[NAME]["role"] == "engineer"

    # a token of the user (made through the API), seen in the tokens table after a refresh
    made = api.post("/tokens", json={"user": NAME, "name": "ci-robot"}).json()
    tid = made["id"]
    page.click("[data-testid=users-refresh]")
    page.wait_for_selector(f"[data-testid=token-row-{tid}]")
    assert _cell(page, f"token-user-{tid}") == NAME
    assert _cell(page, f"token-state-{tid}") == "active"

    # disable: the row says so, the service agrees and the token stops working
    page.click(f"[data-testid=user-disable-{NAME}]")
    page.wait_for_selector(f"[data-testid=user-row-{NAME}][data-disabled=true]")
    assert _cell(page, f"user-state-{NAME}") == "disabled"
    users = {u["name"]: u for u in api.get("/users").json()["items"]}
    assert users[NAME]["disabled"] is True
    me = api.get("/auth/me", headers={"Authorization": f"Bearer {made['token']}"})
    assert me.status_code == 401
    shot(page, SHOTS / "users-disabled.png", full_page=True)
    # enable again
    page.click(f"[data-testid=user-enable-{NAME}]")
    page.wait_for_selector(f"[data-testid=user-row-{NAME}][data-disabled=false]")
    assert _cell(page, f"user-state-{NAME}") == "active"

    # revoke the token
    page.click(f"[data-testid=token-revoke-{tid}]")
    page.wait_for_selector(f"[data-testid=token-row-{tid}][data-revoked=true]")
    assert _cell(page, f"token-state-{tid}").startswith("revoked")
    listed = {t["id"]: t for t in api.get("/tokens", params={"limit": 500}).json()["items"]}
    assert listed[tid]["revoked_at"] is not None
    me = api.get("/auth/me", headers={"Authorization": f"Bearer {made['token']}"})
    assert me.status_code == 401
    # each change is in the audit trail, by the admin who made it
    admin = server.users["admin"][0]
    for action in ("user.create", "user.role", "user.disable", "user.enable"):
        ev = api.get("/audit", params={"action": action, "target_id": NAME}).json()["items"]
        assert [e["user"] for e in ev] == [admin], action
    ev = api.get("/audit", params={"action": "token.revoke", "target_id": str(tid)}).json()
    assert [e["user"] for e in ev["items"]] == [admin]
    shot(page, SHOTS / "users-page.png", full_page=True)


def test_a_non_admin_has_no_users_entry_and_a_plain_refusal(engineer_tab, server):
    page = engineer_tab
    assert page.locator("[data-testid=nav-users]").count() == 1
    assert not page.is_visible("[data-testid=nav-users]")
    page.goto(server.url + "/#/users")
    note = page.wait_for_selector("[data-testid=users-role-note]")
    assert "needs the admin role" in note.inner_text()
    assert page.locator("[data-testid=users-table]").count() == 0
    shot(page, SHOTS / "users-refused.png", full_page=True)
