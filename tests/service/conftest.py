"""Fixtures for the service tests.

- ``client``: the app in-process (FastAPI's ``TestClient``) on its own freshly migrated temporary
  SQLite file, with no worker pool (jobs are stored and queued, never run). Use it for every
  route test that needs no job to run: validation, 4xx shapes, CRUD, presets, docs.
- ``module_client`` / ``make_module_client``: the same, but one app and database for a whole
  module, for tests that write nothing to it (refusals, reads): a new app costs ~0.1-0.3 s.
- ``service``: a real `trackvib serve` process (uvicorn + worker pool) on a temporary SQLite
  file and a free loopback port, shared by the session. Tests that use it, or start their own
  ``Service``, must be marked ``e2e`` (``pytestmark``): ``Service.start()`` refuses otherwise.
- ``served``: the in-process app behind a real uvicorn in a thread, for a test that holds a
  request mid-way with an event.

Every API call carries a token: ``Service`` puts an admin token into its database before it
starts (``service.token``) and its ``client`` sends it; the in-process ``client`` sends
``ADMIN`` token of the template database. ``viewer_token`` / ``engineer_token`` /
``admin_token`` are tokens of users with those roles, valid in every ``client`` database;
``bearer(token)`` is the header dict.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import shutil
import signal
import socket
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from fastapi.testclient import TestClient

from auth_helpers import bearer, make_token
from helpers import share_openapi, wait_for
from infra import require_e2e

REPO = Path(__file__).resolve().parents[2]
BACKEND = REPO / "backend"

# Small scenarios for the real solver (zhai-2004 track needs time_step_s <= 4.7e-4 s).
QUICK: dict[str, Any] = {
    "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
    "track": "zhai-2004",
    "track_length_m": 30,
    "speed_kmh": 50,
    "duration_s": 0.2,
    "time_step_s": 2e-4,
}
SOFT_BALLAST = {"ballast": {"stiffness_N_per_m": 3e6}}  # a deliberately weak section


def partial_limit_set(body: dict[str, Any]) -> dict[str, Any]:
    """``body`` with the ``allow_missing`` a limit set needs when it leaves out quantities of
    the default set (the installed default, from default_limits.json)."""
    from trackvib.service.limits.defaults import load_default_limit_set

    default = load_default_limit_set()["quantities"]
    return {**body, "allow_missing": [q for q in default if q not in body["quantities"]]}


def long_scenario(duration_s: float = 4.0, speed_kmh: float = 50) -> dict[str, Any]:
    """A few seconds of solver time: long enough to watch progress, cancel or kill it (a step
    of 5e-5 s: with 1e-4 s, 3 s of run took 0.6 s once the solver's step got faster, and two
    such jobs no longer ran at the same time)."""
    return {
        **QUICK,
        "track_length_m": 120,
        "duration_s": duration_s,
        "speed_kmh": speed_kmh,
        "time_step_s": 5e-5,
        "sections": [
            # the load starts at 10 m and travels >= 30 m: T-OK and T-WEAK are assessed
            {"id": "T-OK", "label": "good track", "start_m": 10, "end_m": 25},
            {
                "id": "T-WEAK",
                "label": "soft spot",
                "start_m": 25,
                "end_m": 40,
                "track": SOFT_BALLAST,
            },
            {"id": "T-END", "label": "far end", "start_m": 40, "end_m": 120},
        ],
    }


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service:
    """`python -m trackvib.service serve` in its own process group."""

    def __init__(
        self,
        db_path: Path,
        workers: int = 2,
        token: str | None = None,
        popen_kwargs: dict | None = None,
        database_url: str | None = None,
        **env: str,
    ) -> None:
        """``token``: what ``client`` sends (default: a new admin token put into the database
        before the start; none when TRACKVIB_AUTH=off is in ``env``). ``popen_kwargs``: extra
        arguments of the server's Popen (e.g. a preexec_fn in test_safe_operation.py).
        ``database_url``: another database than the SQLite file ``db_path`` (e.g. PostgreSQL;
        ``db_path`` then only names the log file)."""
        self.db_path = db_path
        self.database_url = database_url or f"sqlite:///{db_path}"
        self.workers = workers
        self.token = token
        self.popen_kwargs = popen_kwargs or {}
        self.extra_env = env
        self.port = 0
        self.proc: subprocess.Popen | None = None
        self.client: httpx.Client | None = None
        self.log_path = db_path.with_suffix(f".{id(self)}.log")

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    def start(self) -> Service:
        require_e2e("`trackvib serve`")
        self.port = free_port()
        env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
            "TRACKVIB_DATABASE_URL": self.database_url,
            "TRACKVIB_WORKERS": str(self.workers),
            "TRACKVIB_LOG_LEVEL": "warning",
            **self.extra_env,
        }
        auth_off = self.extra_env.get("TRACKVIB_AUTH", "on").lower() in ("off", "false", "0")
        if self.token is None and not auth_off:
            self.token = make_token(self.database_url, "admin", "admin", "service")
        self._log = open(self.log_path, "ab")  # noqa: SIM115
        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "trackvib.service",
                "serve",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
            ],
            cwd=REPO,
            env=env,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            **self.popen_kwargs,
        )
        headers = bearer(self.token) if self.token else {}
        self.client = httpx.Client(base_url=self.url + "/api/v1", timeout=30, headers=headers)

        def up() -> bool:
            if self.proc.poll() is not None:
                raise AssertionError(f"server exited: {self.log_path.read_text()[-3000:]}")
            try:
                h = self.client.get("/health").json()
            except httpx.HTTPError:
                return False
            return h["workers_alive"] == self.workers

        wait_for("the service to start", up, timeout=90)
        return self

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)  # uvicorn stops the pool in its lifespan
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        self._close()

    def crash(self) -> None:
        """SIGKILL the server and every worker (the whole process group): a power cut."""
        assert self.proc is not None
        os.killpg(self.proc.pid, signal.SIGKILL)
        self.proc.wait()
        self._close()

    def _close(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if getattr(self, "_log", None):
            self._log.close()

    def diagnosis(self) -> str:
        """Whether the server still runs (else its exit code) and the tail of its log: what a
        failed end-to-end test prints, e.g. after "Server disconnected"."""
        code = None if self.proc is None else self.proc.poll()
        state = "running" if self.proc is not None and code is None else f"exited ({code})"
        log = self.log_path.read_text(errors="replace")[-4000:] if self.log_path.exists() else ""
        return f"--- server on port {self.port}: {state}; its log:\n{log}"

    # ---- helpers -----------------------------------------------------------------
    def submit(self, scenario: dict, **extra: Any) -> dict:
        r = self.client.post("/jobs", json={"scenario": scenario, **extra})
        assert r.status_code == 202, r.text
        return r.json()

    def job(self, job_id: int) -> dict:
        r = self.client.get(f"/jobs/{job_id}")
        assert r.status_code == 200, r.text
        return r.json()

    def wait_done(self, job_id: int, timeout: float = 120) -> dict:
        return wait_for(
            f"job {job_id} to finish",
            lambda: (j := self.job(job_id))["status"] in ("succeeded", "failed", "cancelled") and j,
            timeout=timeout,
        )


QUEUE_BACKENDS = ("embedded", "celery")  # the stacks the end-to-end suite runs on
_REDIS_DB = itertools.count(1)  # each celery stack its own Redis database (0-15)


@contextlib.contextmanager
def backend_service(
    kind: str,
    request,
    directory: Path,
    workers: int = 2,
    *,
    postgres: Any = None,
    redis: Any = None,
    **env: str,
) -> Iterator[Service]:
    """A running stack for the end-to-end tests: ``embedded`` (`trackvib serve` with its pool
    on a SQLite file) or ``celery`` (`trackvib serve` with TRACKVIB_QUEUE=celery on a new
    PostgreSQL database, plus ``workers`` `trackvib worker` processes on the session's Redis;
    ``svc.workers_group`` is the :class:`infra.CeleryWorkers`). ``request``: the fixture
    request (for the session's servers); ``postgres`` / ``redis``: a test's own
    :class:`infra.PostgresServer` / :class:`infra.RedisServer` instead of the session's (a
    test that stops them); ``env``: more TRACKVIB_* settings."""
    if kind == "embedded":
        svc = Service(directory / "trackvib.db", workers=workers, **env).start()
        try:
            yield svc
        except BaseException:
            print(svc.diagnosis())
            raise
        finally:
            svc.stop()
        return
    from infra import CeleryWorkers
    from trackvib.service.core.migrate import upgrade

    redis_server = redis or request.getfixturevalue("redis_server")
    url = (postgres or request.getfixturevalue("postgres_server")).create_database("e2e")
    upgrade(url)
    settings = {
        "TRACKVIB_QUEUE": "celery",
        "TRACKVIB_BROKER_URL": redis_server.database_url(next(_REDIS_DB)),
        "TRACKVIB_DATABASE_URL": url,
        "TRACKVIB_LOG_LEVEL": "warning",
        **env,
    }
    redis_server.flush(settings["TRACKVIB_BROKER_URL"])  # nothing left from an earlier stack
    group = CeleryWorkers(
        {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
            **settings,
        },
        directory,
        n=workers,
    ).start()
    svc = Service(directory / "api.db", workers=workers, database_url=url, **settings)
    svc.workers_group = group
    try:
        svc.start()
        yield svc
    except BaseException:
        print(svc.diagnosis())
        print(group.logs()[-6000:])
        raise
    finally:
        svc.stop()
        group.stop()


@pytest.fixture(scope="session")
def service(tmp_path_factory) -> Iterator[Service]:
    svc = Service(tmp_path_factory.mktemp("svc") / "trackvib.db", workers=2).start()
    yield svc
    svc.stop()


@pytest.fixture
def fresh_db(tmp_path) -> Path:
    return tmp_path / "trackvib.db"


# ---- in-process app ----------------------------------------------------------------------
ROOT_URL = "http://testserver"  # the TestClient's host: ROOT_URL + "/docs" is outside /api/v1


ROLE_TOKENS: dict[str, str] = {}  # role -> token of user "<role>" in the template database


# TRACKVIB_TEST_DATABASE=postgresql runs the in-process ``client`` tests on PostgreSQL (a real
# server, tests/infra.py; each client a new database copied from a migrated template), to
# check a change against both databases. Default: SQLite. Tests that open the SQLite file
# themselves do not apply there.
TEST_DATABASE = os.environ.get("TRACKVIB_TEST_DATABASE", "sqlite")


@pytest.fixture(scope="session")
def migrated_db(tmp_path_factory, request) -> Path:
    """One SQLite file upgraded to the head revision, with users admin, engineer and viewer
    (one token each, in ``ROLE_TOKENS``) and the shipped limit sets; each ``client`` works on
    a copy of it. (With
    TRACKVIB_TEST_DATABASE=postgresql the template is a PostgreSQL database instead, its URL
    in ``PG_TEMPLATE``.)"""
    db = tmp_path_factory.mktemp("template") / "trackvib.db"
    url = f"sqlite:///{db}"
    if TEST_DATABASE == "postgresql":
        url = request.getfixturevalue("postgres_server").create_database("template")
        PG_TEMPLATE[:] = [url]
    for role in ("admin", "engineer", "viewer"):
        ROLE_TOKENS[role] = make_token(url, role, role, "template")
    _ensure_limit_sets(url)
    return db


def _ensure_limit_sets(url: str) -> None:
    """The shipped limit sets put into the template, as every app's start-up does (main.py's
    lifespan): each client's start then finds them there instead of writing them again."""
    from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
    from trackvib.service.core.settings import Settings
    from trackvib.service.limits.defaults import (
        ensure_default_limit_set,
        ensure_shipped_limit_sets,
    )

    engine = make_engine(url)
    try:
        with session_scope(make_sessionmaker(engine)) as s:
            ensure_default_limit_set(s, Settings(database_url=url).default_limit_set)
            ensure_shipped_limit_sets(s)
    finally:
        engine.dispose()


PG_TEMPLATE: list[str] = []  # the PostgreSQL template's URL (TRACKVIB_TEST_DATABASE=postgresql)


@pytest.fixture
def admin_token(migrated_db) -> str:
    return ROLE_TOKENS["admin"]


@pytest.fixture
def engineer_token(migrated_db) -> str:
    return ROLE_TOKENS["engineer"]


@pytest.fixture
def viewer_token(migrated_db) -> str:
    return ROLE_TOKENS["viewer"]


def _new_client(
    stack: contextlib.ExitStack,
    migrated_db: Path,
    db: Path,
    request,
    token: str | None = "admin",
    **overrides: Any,
) -> TestClient:
    """The app in-process on ``db``, a fresh copy of the migrated template (see
    ``make_client``), entered in ``stack`` (its lifespan runs)."""
    from trackvib.service.core.settings import Settings
    from trackvib.service.main import create_app

    url = f"sqlite:///{db}"
    if PG_TEMPLATE:
        url = request.getfixturevalue("postgres_server").create_database(
            "client", template=PG_TEMPLATE[0]
        )
    for suffix in ("", "-wal", "-shm"):
        src = migrated_db.with_name(migrated_db.name + suffix)
        if src.exists() and not PG_TEMPLATE:
            shutil.copy(src, db.with_name(db.name + suffix))
    fields = {"workers": 0, "auto_migrate": False, **overrides}
    app = create_app(Settings(database_url=url, **fields))
    share_openapi(app)
    token = ROLE_TOKENS.get(token, token) if token else None
    headers = bearer(token) if token else None
    client = TestClient(app, base_url=ROOT_URL + "/api/v1", headers=headers)
    client.database_url = url
    return stack.enter_context(client)  # runs the lifespan


@pytest.fixture
def make_client(migrated_db, tmp_path, request) -> Iterator[Callable[..., TestClient]]:
    """``make_client(**settings)``: the app in-process on a fresh copy of the migrated database,
    no workers unless asked, other settings as given (e.g. ``max_job_memory_mb=50``). Requests
    are relative to /api/v1 like ``service.client``'s and send a token: ``token`` is a role
    name (that role's template token, default admin), a token, or None for none. Closed
    (lifespan ended) at teardown."""
    counter = itertools.count()
    with contextlib.ExitStack() as stack:

        def make(token: str | None = "admin", **overrides: Any) -> TestClient:
            db = tmp_path / f"client-{next(counter)}.db"
            return _new_client(stack, migrated_db, db, request, token, **overrides)

        yield make


@pytest.fixture(scope="module")
def make_module_client(
    migrated_db, tmp_path_factory, request
) -> Iterator[Callable[..., TestClient]]:
    """``make_client`` for a whole module: each client made is one app and database shared by
    the module's tests that use it, for tests that write nothing to it (refusals, 422s that
    must store nothing) beyond what the module's fixture put there once. They then do not each
    pay for a new app (FastAPI builds an app's route state on its first requests: ~0.1-0.3 s
    of CPU each). A test that writes uses ``client`` / ``make_client``."""
    directory = tmp_path_factory.mktemp("module-client")
    counter = itertools.count()
    with contextlib.ExitStack() as stack:

        def make(token: str | None = "admin", **overrides: Any) -> TestClient:
            db = directory / f"client-{next(counter)}.db"
            return _new_client(stack, migrated_db, db, request, token, **overrides)

        yield make


@pytest.fixture(scope="module")
def module_client(make_module_client) -> TestClient:
    """One admin client (no workers) for the module's tests that write nothing to it (see
    ``make_module_client``)."""
    return make_module_client()


@pytest.fixture
def client(make_client) -> TestClient:
    """The app in-process on its own migrated database, no workers (see ``make_client``)."""
    return make_client()


@pytest.fixture
def served(make_client):
    """The in-process app served by a real uvicorn on a loopback port, in a thread (so a test
    can hold a request mid-way with an event, in this process); yields (base URL, headers)."""
    import threading

    import uvicorn

    c = make_client()
    port = free_port()
    server = uvicorn.Server(
        uvicorn.Config(c.app, host="127.0.0.1", port=port, lifespan="off", log_level="warning")
    )
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    wait_for("the server", lambda: server.started, timeout=60)
    yield f"http://127.0.0.1:{port}/api/v1", dict(c.headers)
    server.should_exit = True
    thread.join(timeout=30)
