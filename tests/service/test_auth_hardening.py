"""Access-control hardening (issue 19, items 2, 3, 10, 11): reads during a storage outage
(the token's last_used_at is bookkeeping, skipped), login throttling (per user name and per
address, exponential back-off, 429 + Retry-After, audited lockouts), argon2 in a bounded pool
that a login flood cannot use to starve the API, the same work for unknown and token-only
users as for a wrong password, the initial admin password file per database, and one user
name validator for the CLI and the API.

No timing assertions: the throttle runs on an injected clock, and the pool test waits on
events (a blocked hasher), with deadlines only."""

from __future__ import annotations

import contextlib
import subprocess
import threading
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from auth_helpers import bearer, make_token
from trackvib.service import cli
from trackvib.service.auth import hashing, store
from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
from trackvib.service.core.settings import Settings
from trackvib.service.main import create_app

from .conftest import ROOT_URL

ANON = {"Authorization": ""}
DEADLINE_S = 30.0  # waits on a loaded 2-core box: a deadline, never a measured duration


class FakeClock:
    """A monotonic clock the test moves by hand (s)."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def _login(c: TestClient, user: str, password: str):
    return c.post("/auth/login", json={"username": user, "password": password}, headers=ANON)


def _retry_after(r) -> int:
    assert r.status_code == 429, r.text
    item = r.json()["detail"][0]
    assert item["type"] == "too_many_failed_logins", item
    value = int(r.headers["retry-after"])
    assert value >= 1
    return value


def _throttled_client(make_client, **settings):
    fields = {
        "login_max_failures": 3,
        "login_max_failures_per_address": 50,
        "login_lockout_s": 30,
        "login_lockout_max_s": 100,
        **settings,
    }
    c = make_client(**fields)
    clock = FakeClock()
    c.app.state.login_throttle.clock = clock
    r = c.post("/users", json={"name": "eve", "role": "engineer", "password": "correct-horse"})
    assert r.status_code == 201, r.text
    return c, clock


# ---- item 2: reads while the storage is down --------------------------------------------------


@contextlib.contextmanager
def immutable(path: Path):
    """``chattr +i``: not even root may write the file (the storage guard sees it read-only)."""
    subprocess.run(["chattr", "+i", str(path)], check=True)
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(path)], check=True)


def test_a_never_used_token_reads_while_the_database_is_read_only(make_client):
    c = make_client()
    token = make_token(c.database_url, "reader", "viewer", "fresh")  # last_used_at is NULL
    db = Path(c.database_url.removeprefix("sqlite:///"))
    with immutable(db):
        r = c.get("/jobs", headers=bearer(token))
        assert r.status_code == 200, r.text
        assert c.get("/auth/me", headers=bearer(token)).json()["name"] == "reader"
        r = c.post("/users", json={"name": "x1", "role": "viewer"})  # writes still refused
        assert r.status_code == 503 and r.json()["detail"][0]["type"] == "storage_unavailable"
    # back: the bookkeeping write happens again on the next use
    assert c.get("/jobs", headers=bearer(token)).status_code == 200
    used = [t for t in c.get("/tokens").json()["items"] if t["name"] == "fresh"]
    assert used[0]["last_used_at"] is not None


# ---- item 3: throttling -------------------------------------------------------------------------


@pytest.mark.slow  # many argon2 hashes (seconds of CPU)
def test_repeated_wrong_passwords_lock_the_user_out_even_for_the_right_one(make_client):
    c, clock = _throttled_client(make_client)
    for _ in range(3):
        assert _login(c, "eve", "wrong-horse").status_code == 401
    first = _retry_after(_login(c, "eve", "wrong-horse"))
    assert first == 30
    assert _retry_after(_login(c, "eve", "correct-horse")) == 30  # locked: not even checked
    clock.now += 29
    assert _retry_after(_login(c, "eve", "correct-horse")) == 1
    clock.now += 1
    # the lockout passed: one more wrong password doubles it (exponential back-off)
    assert _login(c, "eve", "wrong-horse").status_code == 401
    assert _retry_after(_login(c, "eve", "correct-horse")) == 60
    clock.now += 60
    assert _login(c, "eve", "wrong-horse").status_code == 401
    assert _retry_after(_login(c, "eve", "x")) == 100  # capped by login_lockout_max_s
    clock.now += 100
    r = _login(c, "eve", "correct-horse")
    assert r.status_code == 200, r.text
    # a success forgets the user's failures: three more before the next lockout
    for _ in range(3):
        assert _login(c, "eve", "wrong-horse").status_code == 401
    assert _retry_after(_login(c, "eve", "correct-horse")) == 30


@pytest.mark.slow  # many argon2 hashes (seconds of CPU)
def test_an_unknown_name_is_throttled_like_a_real_one(make_client):
    c, _ = _throttled_client(make_client)
    for name in ("eve", "nobody"):
        for _ in range(3):
            assert _login(c, name, "wrong-horse").status_code == 401
        assert _retry_after(_login(c, name, "wrong-horse")) == 30


@pytest.mark.slow  # many argon2 hashes (seconds of CPU)
def test_one_address_trying_many_names_is_throttled(make_client):
    c, clock = _throttled_client(make_client, login_max_failures_per_address=5)
    for i in range(5):  # one failure per name: below the per-user limit
        assert _login(c, f"user{i}", "wrong-horse").status_code == 401
    assert _retry_after(_login(c, "eve", "correct-horse")) == 30
    other = TestClient(c.app, base_url=ROOT_URL + "/api/v1", client=("192.0.2.7", 50000))
    r = _login(other, "eve", "correct-horse")  # another address: not locked
    assert r.status_code == 200, r.text
    clock.now += 30
    assert _login(c, "eve", "correct-horse").status_code == 200


def test_a_lockout_is_audited(make_client):
    c, _ = _throttled_client(make_client, login_max_failures_per_address=3)
    for _ in range(3):
        _login(c, "eve", "wrong-horse")
    events = c.get("/audit", params={"action": "auth.lockout"}).json()["items"]
    targets = {(e["target_type"], e["target_id"]): e for e in events}
    assert set(targets) == {("user", "eve"), ("address", "testclient")}, events
    after = targets[("user", "eve")]["after"]
    assert after == {"failures": 3, "locked_for_s": 30.0}
    _retry_after(_login(c, "eve", "wrong-horse"))  # refused while locked: no new event
    assert c.get("/audit", params={"action": "auth.lockout"}).json()["total"] == 2


class SpyHasher:
    """Wraps the argon2 hasher: records each verify's hash; ``gate``, when set, blocks every
    verify until it is set, counting how many run at once."""

    def __init__(self, real, gate: threading.Event | None = None) -> None:
        self.real = real
        self.gate = gate
        self.hashes: list[str] = []
        self.lock = threading.Lock()
        self.running = 0
        self.most_running = 0
        self.entered = threading.Semaphore(0)
        self.threads: set[str] = set()

    def hash(self, password: str) -> str:
        return self.real.hash(password)

    def verify(self, password_hash: str, password: str) -> bool:
        with self.lock:
            self.hashes.append(password_hash)
            self.running += 1
            self.most_running = max(self.most_running, self.running)
            self.threads.add(threading.current_thread().name)
        self.entered.release()
        try:
            if self.gate is not None:
                assert self.gate.wait(DEADLINE_S * 4), "gate never opened"
            return self.real.verify(password_hash, password)
        finally:
            with self.lock:
                self.running -= 1


def test_unknown_and_token_only_users_cost_one_argon2_verification(make_client, monkeypatch):
    c = make_client()
    assert c.post("/users", json={"name": "bot", "role": "viewer"}).status_code == 201
    r = c.post("/users", json={"name": "eve", "role": "viewer", "password": "correct-horse"})
    assert r.status_code == 201
    spy = SpyHasher(hashing._HASHER)
    monkeypatch.setattr(hashing, "_HASHER", spy)
    for name in ("nobody", "bot", "eve"):
        assert _login(c, name, "wrong-horse").status_code == 401
    assert len(spy.hashes) == 3, spy.hashes  # one verification each, also without a hash
    dummy, token_only, real = spy.hashes
    assert dummy.startswith("$argon2id$") and token_only == dummy
    engine = make_engine(c.database_url)
    try:
        with session_scope(make_sessionmaker(engine)) as s:
            assert real == store.get_user(s, "eve").password_hash != dummy
    finally:
        engine.dispose()


class Arrivals:
    """ASGI wrapper counting the login requests that reached the app."""

    def __init__(self, app) -> None:
        self.app = app
        self.logins = 0

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] == "http" and scope["path"].endswith("/auth/login"):
            self.logins += 1
        await self.app(scope, receive, send)


@pytest.mark.slow  # a flood of argon2 logins (~17 s of CPU)
def test_a_login_flood_neither_starves_the_api_nor_runs_more_hashes_than_the_pool(
    make_client, admin_token, monkeypatch
):
    """48 logins in flight (more than the 40 threads of the default pool that every sync route
    shares) with argon2 blocked: GET /jobs still answers, and at most login_hash_threads
    verifications run at once, on the pool's own threads."""
    url = make_client().database_url  # a fresh migrated database
    settings = Settings(
        database_url=url,
        workers=0,
        auto_migrate=False,
        login_hash_threads=2,
        login_max_failures_per_address=1000,
    )
    app = Arrivals(create_app(settings))
    gate = threading.Event()
    spy = SpyHasher(hashing._HASHER, gate)
    monkeypatch.setattr(hashing, "_HASHER", spy)
    n = 48
    codes: list[int] = []
    got: dict[str, int] = {}
    with TestClient(app, base_url=ROOT_URL + "/api/v1", headers=bearer(admin_token)) as c:
        workers = [
            threading.Thread(
                target=lambda i=i: codes.append(_login(c, f"user{i}", "wrong-horse").status_code)
            )
            for i in range(n)
        ]
        try:
            for w in workers:
                w.start()
            assert spy.entered.acquire(timeout=DEADLINE_S), "no verification started"
            poll = threading.Event()
            for _ in range(int(DEADLINE_S * 10)):
                if app.logins == n:
                    break
                poll.wait(0.1)  # polling the arrival count with a deadline
            assert app.logins == n
            reader = threading.Thread(target=lambda: got.update(code=c.get("/jobs").status_code))
            reader.start()
            reader.join(DEADLINE_S)
            assert got.get("code") == 200, "GET /jobs did not answer while logins were in flight"
            assert spy.most_running <= 2, spy.most_running
        finally:
            gate.set()
            for w in workers:
                w.join(DEADLINE_S * 4)
    assert codes == [401] * n
    assert all(t.startswith(hashing.POOL_THREAD_PREFIX) for t in spy.threads), spy.threads


# ---- item 10: the initial admin password file per database -----------------------------------


@pytest.mark.slow  # many argon2 hashes (seconds of CPU)
def test_two_databases_in_one_folder_keep_their_own_initial_password(tmp_path, capsys):
    passwords = {}
    for name in ("db1.db", "db2.db"):
        url = f"sqlite:///{tmp_path / name}"
        cli.first_start(Settings(database_url=url, workers=0))
        passwords[name] = (tmp_path / f"{name}.initial-admin-password").read_text().strip()
    assert passwords["db1.db"] != passwords["db2.db"]
    for name, password in passwords.items():
        engine = make_engine(f"sqlite:///{tmp_path / name}")
        try:
            with session_scope(make_sessionmaker(engine)) as s:
                admin = store.get_user(s, store.FIRST_ADMIN)
                assert hashing.verify_password(admin.password_hash, password), name
        finally:
            engine.dispose()
    assert not (tmp_path / "initial-admin-password").exists()
    capsys.readouterr()


def test_an_existing_password_file_is_not_overwritten(tmp_path, capsys):
    path = tmp_path / "db1.db.initial-admin-password"
    path.write_text("kept\n")
    cli.first_start(Settings(database_url=f"sqlite:///{tmp_path / 'db1.db'}", workers=0))
    assert path.read_text() == "kept\n"
    out = capsys.readouterr().out
    assert "not overwritten" in out


# ---- item 11: one user name validator for the CLI and the API ----------------------------------

BAD_NAMES = ["<img src=x onerror=alert(1)>", "a b", "-leading-dash", "x" * 101, ""]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_cli_and_api_refuse_the_same_bad_user_names(name, tmp_path, module_client, capsys):
    r = module_client.post("/users", json={"name": name, "role": "viewer"})  # 422: no write
    assert r.status_code == 422 and r.json()["detail"][0]["loc"][-1] == "name", r.text
    url = f"sqlite:///{tmp_path / 'cli.db'}"
    user = f"--user={name}"  # one argv item also for a name that starts with a dash
    assert cli.main(["users", "add", user, "--role", "viewer", "--database-url", url]) == 1
    err = capsys.readouterr().err
    assert "user name" in err, err
    assert cli.main(["token", "create", user, "--role", "viewer", "--database-url", url]) == 1
    assert "user name" in capsys.readouterr().err
    engine = make_engine(url)
    try:
        with session_scope(make_sessionmaker(engine)) as s:
            assert store.count_users(s) == 0
    finally:
        engine.dispose()


def test_cli_and_api_accept_the_same_good_user_names(tmp_path, client, capsys):
    url = f"sqlite:///{tmp_path / 'cli.db'}"
    for name in ("ann.b@example-1", "Z9_x"):
        assert client.post("/users", json={"name": name, "role": "viewer"}).status_code == 201
        argv = ["users", "add", "--user", name, "--role", "viewer", "--database-url", url]
        assert cli.main(argv) == 0
    capsys.readouterr()


def test_the_login_pool_works_again_after_the_lifespan_ran_once(make_client):
    """The app's lifespan shuts the argon2 pool down; an app started again (a second test
    client over the same app, as schemathesis' ASGI transport does) must verify logins, not
    answer 500 "cannot schedule new futures after shutdown"."""
    c = make_client()
    r = c.post("/users", json={"name": "ada", "role": "viewer", "password": "correct-horse"})
    assert r.status_code == 201, r.text
    assert _login(c, "ada", "correct-horse").status_code == 200
    c.__exit__(None, None, None)  # the lifespan ends: the pool is shut down
    with TestClient(c.app, base_url=str(c.base_url)) as again:
        assert _login(again, "ada", "correct-horse").status_code == 200
        assert _login(again, "ada", "wrong-password").status_code == 401
