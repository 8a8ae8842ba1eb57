"""Access control: tokens, roles, login, the CLI's users / token commands, the first start and
TRACKVIB_AUTH=off. In-process ``client`` unless a real `serve` is the point."""

from __future__ import annotations

import os
import re
import sqlite3
import stat
import subprocess
import sys

import pytest

from auth_helpers import bearer, make_token
from trackvib.service.auth.roles import ROLES, at_least

from .conftest import BACKEND, QUICK, REPO, ROOT_URL, Service

NEEDS_NO_TOKEN = {"/api/v1/health", "/api/v1/auth/login"}


def _detail(r) -> list[dict]:
    body = r.json()
    assert isinstance(body["detail"], list) and body["detail"], body
    for item in body["detail"]:
        assert {"loc", "msg", "type"} <= set(item), item
    return body["detail"]


def _assert_401(r, type_: str) -> None:
    assert r.status_code == 401, r.text
    assert _detail(r)[0]["type"] == type_, r.text
    assert r.headers["www-authenticate"] == "Bearer"


def _cli(*args: str, db, stdin: str | None = None, **env: str) -> subprocess.CompletedProcess:
    full_env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
        "TRACKVIB_DATABASE_URL": f"sqlite:///{db}",
        **env,
    }
    return subprocess.run(
        [sys.executable, "-m", "trackvib.cli", *args],
        cwd=REPO,
        env=full_env,
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_roles_are_ordered():
    assert ROLES == ("viewer", "engineer", "admin")
    assert at_least("admin", "engineer") and at_least("engineer", "engineer")
    assert not at_least("viewer", "engineer")


@pytest.fixture(scope="module")
def anonymous(make_module_client):
    """A client without a token, shared by the module's tests that only meet 401s."""
    return make_module_client(token=None)


def test_every_api_route_but_health_and_login_needs_a_token(anonymous):
    c = anonymous  # every write is refused (401): nothing written
    doc = c.get(ROOT_URL + "/openapi.json").json()
    ops = [(p, m, op) for p, item in doc["paths"].items() for m, op in item.items()]
    assert len(ops) > 20
    for path, method, op in ops:
        assert ("security" in op) == (path not in NEEDS_NO_TOKEN), (method, path)
        if path in NEEDS_NO_TOKEN:
            continue
        url = re.sub(r"\{[^}]+\}", "1", path).removeprefix("/api/v1")
        r = c.request(method.upper(), url, json={})
        assert r.status_code == 401, (method, path, r.text)


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("GET", "/jobs"),
        ("GET", "/limit-sets/default"),
        ("PUT", "/limit-sets/default"),
        ("DELETE", "/jobs/1"),
        ("POST", "/alerts/1/resolve"),
        ("GET", "/users"),
        ("GET", "/auth/me"),
    ],
)
def test_missing_token_gets_401_in_the_error_shape(anonymous, method, path):
    c = anonymous
    _assert_401(c.request(method, path), "not_authenticated")
    assert c.get("/health").status_code == 200  # health needs none


def test_bad_token_and_other_schemes_get_401(make_client):
    c = make_client(token="tv_not-a-real-token")
    _assert_401(c.get("/jobs"), "invalid_token")
    r = c.get("/jobs", headers={"Authorization": "Basic YWRtaW46YWRtaW4="})
    _assert_401(r, "not_authenticated")


def test_revoked_token_gets_401(client):
    created = client.post("/tokens", json={"user": "engineer", "role": "viewer", "name": "ci"})
    assert created.status_code == 201, created.text
    token = created.json()["token"]
    assert client.get("/auth/me", headers=bearer(token)).json() == {
        "name": "engineer",
        "role": "viewer",
    }
    r = client.post(f"/tokens/{created.json()['id']}/revoke")
    assert r.status_code == 200 and r.json()["revoked_at"] is not None
    _assert_401(client.get("/jobs", headers=bearer(token)), "token_revoked")
    listed = {t["id"]: t for t in client.get("/tokens").json()["items"]}
    mine = listed[created.json()["id"]]
    assert mine["last_used_at"] is not None and "token" not in mine  # no secret listed


def test_disabled_user_gets_401(client, viewer_token):
    assert client.get("/jobs", headers=bearer(viewer_token)).status_code == 200
    r = client.post("/users/viewer/disable")
    assert r.status_code == 200 and r.json()["disabled"] is True
    _assert_401(client.get("/jobs", headers=bearer(viewer_token)), "user_disabled")
    # an admin cannot lock themselves out
    assert client.post("/users/admin/disable").status_code == 409


def test_tokens_are_stored_hashed(client):
    token = client.post("/tokens", json={"user": "admin", "name": "x"}).json()["token"]
    db = client.database_url.removeprefix("sqlite:///")
    with sqlite3.connect(db) as con:
        dump = "\n".join(con.iterdump())
    assert token not in dump and token.removeprefix("tv_") not in dump


def test_viewer_reads_but_cannot_submit_a_job(module_client, viewer_token):
    client = module_client  # refused writes only
    h = bearer(viewer_token)
    assert client.get("/jobs", headers=h).status_code == 200
    assert client.get("/limit-sets/default", headers=h).status_code == 200
    r = client.post("/jobs", json={"scenario": QUICK}, headers=h)
    assert r.status_code == 403, r.text
    assert _detail(r)[0]["type"] == "forbidden"
    assert client.post("/scenarios/validate", json=QUICK, headers=h).status_code == 403
    assert client.get("/jobs").json()["total"] == 0  # nothing was stored


def test_engineer_submits_and_cancels_but_cannot_edit_limits_or_delete(client, engineer_token):
    h = bearer(engineer_token)
    job = client.post("/jobs", json={"scenario": QUICK}, headers=h)
    assert job.status_code == 202, job.text
    assert job.json()["submitted_by"] == "engineer"
    job_id = job.json()["id"]
    assert client.post(f"/jobs/{job_id}/cancel", headers=h).status_code == 200
    assert client.delete(f"/jobs/{job_id}", headers=h).status_code == 403
    before = client.get("/limit-sets/default").json()
    r = client.put(
        "/limit-sets/default",
        json={"description": "x", "sources": [], "quantities": {}},
        headers=h,
    )
    assert r.status_code == 403, r.text
    assert _detail(r)[0]["type"] == "forbidden"
    assert client.get("/limit-sets/default").json() == before
    assert client.get("/users", headers=h).status_code == 403
    assert client.post("/tokens", json={"user": "engineer"}, headers=h).status_code == 403


def test_admin_can_edit_limit_sets_delete_jobs_and_manage_users(client):
    body = client.get("/limit-sets/default").json()
    r = client.put(
        "/limit-sets/default",
        json={
            "description": "edited",
            "sources": body["sources"],
            "quantities": body["quantities"],
        },
    )
    assert r.status_code == 200, r.text
    job_id = client.post("/jobs", json={"scenario": QUICK}).json()["id"]
    assert client.delete(f"/jobs/{job_id}").status_code == 204
    r = client.post("/users", json={"name": "ann", "role": "engineer", "password": "pw-12345678"})
    assert r.status_code == 201 and r.json()["can_log_in"] is True
    assert client.post("/users", json={"name": "ann", "role": "viewer"}).status_code == 409
    names = {u["name"]: u["role"] for u in client.get("/users").json()["items"]}
    assert names["ann"] == "engineer"


def test_a_token_role_cannot_exceed_its_user(module_client):
    client = module_client  # 422s only
    r = client.post("/tokens", json={"user": "viewer", "role": "admin"})
    assert r.status_code == 422 and _detail(r)[0]["type"] == "role_above_user"
    assert client.post("/tokens", json={"user": "nobody"}).status_code == 422


def test_login_returns_a_token_that_works(client):
    client.post("/users", json={"name": "eve", "role": "engineer", "password": "correct-horse"})
    anon = {"Authorization": ""}
    r = client.post(
        "/auth/login", json={"username": "eve", "password": "wrong-horse"}, headers=anon
    )
    assert r.status_code == 401 and _detail(r)[0]["type"] == "bad_credentials"
    r = client.post("/auth/login", json={"username": "nobody", "password": "x"}, headers=anon)
    assert r.status_code == 401
    r = client.post(
        "/auth/login", json={"username": "eve", "password": "correct-horse"}, headers=anon
    )
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["token_type"] == "bearer" and body["user"] == {"name": "eve", "role": "engineer"}
    h = bearer(body["token"])
    assert client.get("/auth/me", headers=h).json() == {"name": "eve", "role": "engineer"}
    assert client.post("/jobs", json={"scenario": QUICK}, headers=h).status_code == 202
    assert client.get("/users", headers=h).status_code == 403
    expires = [t for t in client.get("/tokens").json()["items"] if t["name"] == "login"]
    assert expires and expires[0]["expires_at"] is not None
    client.post("/users/eve/disable")
    r = client.post(
        "/auth/login", json={"username": "eve", "password": "correct-horse"}, headers=anon
    )
    assert r.status_code == 401


def test_per_user_cap_on_queued_jobs(make_client, engineer_token):
    c = make_client(token="engineer", max_queued_jobs_per_user=2)
    for _ in range(2):
        assert c.post("/jobs", json={"scenario": QUICK}).status_code == 202
    r = c.post("/jobs", json={"scenario": QUICK})
    assert r.status_code == 429, r.text
    item = _detail(r)[0]
    assert (
        item["type"] == "too_many_queued_jobs"
        and "TRACKVIB_MAX_QUEUED_JOBS_PER_USER" in (item["msg"])
    )
    # another user is not held up by this one's queue
    assert (
        c.post(
            "/jobs",
            json={"scenario": QUICK},
            headers=bearer(make_token(c.database_url, "admin", "admin")),
        ).status_code
        == 202
    )
    # a cancelled job no longer counts
    first = c.get("/jobs").json()["items"][-1]["id"]
    assert c.post(f"/jobs/{first}/cancel").status_code == 200
    assert c.post("/jobs", json={"scenario": QUICK}).status_code == 202


def test_openapi_declares_the_bearer_scheme(anonymous):
    r = anonymous.get(ROOT_URL + "/openapi.json")
    assert r.status_code == 200  # the schema itself is public, like /docs
    doc = r.json()
    scheme = doc["components"]["securitySchemes"]["HTTPBearer"]
    assert (scheme["type"], scheme["scheme"]) == ("http", "bearer")
    ops = doc["paths"]
    assert "security" in ops["/api/v1/jobs"]["post"]
    assert {"401", "403"} <= set(ops["/api/v1/jobs"]["post"]["responses"])
    assert "security" not in ops["/api/v1/health"]["get"]
    assert "security" not in ops["/api/v1/auth/login"]["post"]


# ---- CLI ---------------------------------------------------------------------------------


@pytest.mark.slow  # CLI subprocesses
def test_token_create_prints_a_working_token_last(tmp_path, make_client):
    db = tmp_path / "cli.db"
    r = _cli("token", "create", "--user", "ci-bot", "--role", "engineer", "--name", "ci", db=db)
    assert r.returncode == 0, r.stderr
    token = r.stdout.strip().splitlines()[-1]
    assert token.startswith("tv_") and " " not in token
    r = _cli(
        "users",
        "add",
        "--user",
        "ann",
        "--role",
        "viewer",
        "--password-stdin",
        db=db,
        stdin="a-long-password\n",
    )
    assert r.returncode == 0, r.stderr
    r = _cli("users", "list", db=db)
    assert "ci-bot" in r.stdout and "ann" in r.stdout and "engineer" in r.stdout
    from fastapi.testclient import TestClient

    from trackvib.service.core.settings import Settings
    from trackvib.service.main import create_app

    app = create_app(Settings(database_url=f"sqlite:///{db}", workers=0, auto_migrate=False))
    with TestClient(app, base_url="http://testserver/api/v1") as c:
        assert c.get("/auth/me", headers=bearer(token)).json() == {
            "name": "ci-bot",
            "role": "engineer",
        }
        r = c.post("/auth/login", json={"username": "ann", "password": "a-long-password"})
        assert r.status_code == 200
        # revoke and disable through the CLI take effect at once
        token_id = c.get("/tokens", headers=bearer(r.json()["token"])).status_code
        assert token_id == 403  # a viewer cannot list tokens
        assert _cli("token", "revoke", "--id", "1", db=db).returncode == 0
        _assert_401(c.get("/auth/me", headers=bearer(token)), "token_revoked")
        assert _cli("users", "disable", "--user", "ann", db=db).returncode == 0
        _assert_401(c.get("/auth/me", headers=bearer(r.json()["token"])), "user_disabled")
    assert _cli("token", "revoke", "--id", "99", db=db).returncode == 1
    bad = _cli("token", "create", "--user", "ann", "--role", "admin", db=db)
    assert bad.returncode == 1 and "exceed" in bad.stderr


@pytest.mark.e2e  # starts `trackvib serve`
def test_first_start_creates_admin_and_writes_the_password_file(tmp_path):
    db = tmp_path / "data" / "first.db"
    db.parent.mkdir()
    svc = Service(db, workers=0, token="unused-before-login")
    try:
        svc.start()
        log = svc.log_path.read_text()
    finally:
        svc.stop()
    path = db.parent / "first.db.initial-admin-password"
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    password = path.read_text().strip()
    assert len(password) >= 16 and password in log and "trackvib token create" in log
    svc = Service(db, workers=0, token="unused")
    try:
        svc.start()
        r = svc.client.post("/auth/login", json={"username": "admin", "password": password})
        assert r.status_code == 200, r.text
        assert r.json()["user"] == {"name": "admin", "role": "admin"}
        assert password not in svc.log_path.read_text()  # printed at the first start only
    finally:
        svc.stop()


@pytest.mark.slow  # CLI subprocesses
def test_auth_off_refuses_a_non_loopback_bind(tmp_path):
    r = _cli("serve", "--host", "0.0.0.0", "--port", "1", db=tmp_path / "x.db", TRACKVIB_AUTH="off")
    assert r.returncode == 2
    assert "TRACKVIB_AUTH=off" in r.stderr and "loopback" in r.stderr
    assert not (tmp_path / "x.db").exists()  # refused before touching anything


@pytest.mark.e2e  # starts `trackvib serve`
def test_auth_off_serves_everyone_with_a_loud_warning(tmp_path):
    svc = Service(tmp_path / "off.db", workers=0, TRACKVIB_AUTH="off")
    try:
        svc.start()
        assert svc.token is None
        assert svc.client.get("/auth/me").json() == {"name": "anonymous", "role": "admin"}
        assert svc.client.get("/jobs").status_code == 200
        assert "NO ACCESS CONTROL" in svc.log_path.read_text()
    finally:
        svc.stop()
    assert not (tmp_path / "off.db.initial-admin-password").exists()


def test_expired_token_and_demoted_user(client):
    from datetime import timedelta

    from trackvib.service.auth import store
    from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
    from trackvib.service.core.models import utcnow

    engine = make_engine(client.database_url)
    with session_scope(make_sessionmaker(engine)) as s:
        user = store.create_user(s, "temp", "admin")
        _, expired = store.create_token(s, user, "admin", "old", utcnow() - timedelta(seconds=1))
        _, admin_token = store.create_token(s, user, "admin", "new")
    _assert_401(client.get("/jobs", headers=bearer(expired)), "token_expired")
    assert client.get("/users", headers=bearer(admin_token)).status_code == 200
    with session_scope(make_sessionmaker(engine)) as s:
        store.get_user(s, "temp").role = "viewer"  # demoted: old tokens act as a viewer
    engine.dispose()
    assert client.get("/auth/me", headers=bearer(admin_token)).json()["role"] == "viewer"
    assert client.get("/users", headers=bearer(admin_token)).status_code == 403
