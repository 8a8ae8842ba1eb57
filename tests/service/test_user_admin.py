"""The admin's user screen through the API (issue 18): the roles served from their one home
(GET /roles), a user's role changed and a disabled user enabled again (POST /users/{name}/role,
POST /users/{name}/enable), each audited, admin only, bad input a 422 naming the field."""

from __future__ import annotations

from auth_helpers import bearer
from trackvib.service.auth.roles import ROLES

from .conftest import QUICK


def _audit(client, action: str, target: str) -> list[dict]:
    r = client.get("/audit", params={"action": action, "target_type": "user", "target_id": target})
    assert r.status_code == 200, r.text
    return r.json()["items"]


def test_roles_are_served_lowest_first_to_every_role(client, viewer_token):
    for headers in ({}, bearer(viewer_token)):
        r = client.get("/roles", headers=headers)
        assert r.status_code == 200, r.text
        assert r.json()["items"] == list(ROLES)
        assert r.json() == client.get("/auth/roles", headers=headers).json()  # an alias


def test_admin_changes_a_role_and_it_is_audited(client, engineer_token):
    r = client.post("/users", json={"name": "bo", "role": "viewer"})
    assert r.status_code == 201, r.text
    tok = client.post("/tokens", json={"user": "bo", "name": "ci"}).json()["token"]
    assert client.post("/jobs", json={"scenario": QUICK}, headers=bearer(tok)).status_code == 403
    r = client.post("/users/bo/role", json={"role": "engineer"})
    assert r.status_code == 200, r.text
    assert r.json()["role"] == "engineer" and r.json()["name"] == "bo"
    listed = {u["name"]: u["role"] for u in client.get("/users").json()["items"]}
    assert listed["bo"] == "engineer"
    (event,) = _audit(client, "user.role", "bo")
    assert event["before"]["role"] == "viewer" and event["after"]["role"] == "engineer"
    assert event["user"] == "admin"
    # the token made while bo was a viewer keeps its own role (at most the user's)
    assert client.get("/auth/me", headers=bearer(tok)).json()["role"] == "viewer"
    # an engineer may not change roles: 403, nothing changed, nothing audited
    r = client.post("/users/bo/role", json={"role": "admin"}, headers=bearer(engineer_token))
    assert r.status_code == 403, r.text
    assert {u["name"]: u["role"] for u in client.get("/users").json()["items"]}["bo"] == "engineer"
    assert len(_audit(client, "user.role", "bo")) == 1


def test_a_bad_role_or_user_names_the_field(client):
    assert client.post("/users", json={"name": "cy", "role": "viewer"}).status_code == 201
    r = client.post("/users/cy/role", json={"role": "boss"})
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["body", "role"]
    r = client.post("/users/nobody/role", json={"role": "viewer"})
    assert r.status_code == 404 and r.json()["detail"][0]["loc"] == ["path", "name"]
    assert client.post("/users/nobody/enable").status_code == 404
    # an admin cannot demote themselves (they would lose the user screen at once)
    r = client.post("/users/admin/role", json={"role": "viewer"})
    assert r.status_code == 409, r.text
    assert r.json()["detail"][0]["loc"] == ["path", "name"]
    assert {u["name"]: u["role"] for u in client.get("/users").json()["items"]}["admin"] == "admin"


def test_a_disabled_user_is_enabled_again_and_it_is_audited(client, viewer_token):
    assert client.post("/users/viewer/disable").status_code == 200
    assert client.get("/jobs", headers=bearer(viewer_token)).status_code == 401
    r = client.post("/users/viewer/enable")
    assert r.status_code == 200, r.text
    assert r.json()["disabled"] is False
    assert client.get("/jobs", headers=bearer(viewer_token)).status_code == 200
    (event,) = _audit(client, "user.enable", "viewer")
    assert event["before"]["disabled"] is True and event["after"]["disabled"] is False
    # enabling an enabled user changes nothing and records nothing
    assert client.post("/users/viewer/enable").json()["disabled"] is False
    assert len(_audit(client, "user.enable", "viewer")) == 1
    r = client.post("/users/viewer/enable", headers=bearer(viewer_token))
    assert r.status_code == 403
