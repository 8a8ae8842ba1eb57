"""Fixtures for the dashboard tests: the real service (`python -m trackvib.service serve`, with
its worker pool) on a temporary SQLite file and a free loopback port, and Debian's headless
Chromium driven by Playwright. Never `playwright install`: the browser is /usr/bin/chromium.

Access control (issue 10): before the server starts, the fixture creates one user per role with
a known password (`trackvib users add --password-stdin`) and an admin API token for `server.api`
(`trackvib token create`, the token is the last line it prints). The `page` fixture logs in as
the admin through the dashboard's login page, so every test starts logged in; `anon_page` is a
tab that has not logged in."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from helpers import wait_for
from infra import require_e2e

REPO = Path(__file__).resolve().parents[2]
BACKEND = REPO / "backend"
ARTIFACTS = REPO / "tests" / "artifacts"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]

pytestmark = pytest.mark.browser


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


# One user per role, with a known password (test data, not a secret). Roles: service/auth/roles.py.
USERS = {
    "admin": ("browser-admin", "admin-pass-for-browser-tests-1"),
    "engineer": ("browser-engineer", "engineer-pass-for-browser-tests-2"),
    "viewer": ("browser-viewer", "viewer-pass-for-browser-tests-3"),
}
API_TOKEN_USER = "browser-api"


class Server:
    def __init__(self, tmp: Path) -> None:
        self.db = tmp / "dashboard.db"
        self.log_path = tmp / "server.log"
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.env = {
            **os.environ,
            "PYTHONPATH": os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")]),
            "TRACKVIB_DATABASE_URL": f"sqlite:///{self.db}",
            "TRACKVIB_WORKERS": "2",
            "TRACKVIB_LOG_LEVEL": "warning",
        }
        self.proc: subprocess.Popen | None = None
        self.users = USERS
        self.api = httpx.Client(base_url=self.url + "/api/v1", timeout=30)

    def cli(self, *args: str, stdin: str | None = None) -> str:
        """Run `trackvib ARGS` on this server's database; its stdout."""
        proc = subprocess.run(
            [sys.executable, "-m", "trackvib.cli", *args],
            cwd=REPO,
            env=self.env,
            input=stdin,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 0, f"trackvib {' '.join(args)}: {proc.stdout}{proc.stderr}"
        return proc.stdout

    def start(self) -> Server:
        require_e2e("the dashboard's `trackvib serve`")  # browser tests are e2e by location
        # migrate first (the same as `trackvib migrate`), then the users, then serve
        subprocess.run(
            [sys.executable, "-m", "trackvib.service", "migrate"],
            cwd=REPO,
            env=self.env,
            check=True,
            capture_output=True,
            timeout=120,
        )
        for role, (name, password) in self.users.items():
            self.cli(
                "users",
                "add",
                "--user",
                name,
                "--role",
                role,
                "--password-stdin",
                stdin=password + "\n",
            )
        out = self.cli(
            "token",
            "create",
            "--user",
            API_TOKEN_USER,
            "--role",
            "admin",
            "--name",
            "browser-tests",
        )
        token = out.strip().splitlines()[-1].strip()
        assert token and " " not in token, f"no token on the last line of: {out!r}"
        self.api.headers["Authorization"] = f"Bearer {token}"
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
                "--workers",
                "2",
            ],
            cwd=REPO,
            env=self.env,
            stdout=self._log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )

        def up() -> bool:
            if self.proc.poll() is not None:
                raise AssertionError(f"server exited: {self.log_path.read_text()[-3000:]}")
            try:
                return self.api.get("/health").json().get("workers_alive") == 2
            except (httpx.HTTPError, ValueError):
                return False

        wait_for("the service to start", up, timeout=90)
        return self

    def stop(self) -> None:
        if self.proc and self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
        self.api.close()
        if getattr(self, "_log", None):
            self._log.close()


@pytest.fixture(scope="session")
def server(tmp_path_factory) -> Iterator[Server]:
    srv = Server(tmp_path_factory.mktemp("dashboard")).start()
    try:
        yield srv
    finally:
        srv.stop()


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    assert Path(CHROMIUM).exists(), "Debian's chromium is required (apt-get install chromium)"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            yield b
        finally:
            b.close()


class ConsoleLog:
    """Console errors and uncaught page errors of one page.

    Chromium logs every non-2xx fetch as a console error ("Failed to load resource: ... 422").
    The scenario form gets 422 from POST /scenarios/validate by design (that is how field errors
    arrive), and so does the limit-set editor from POST/PUT /limit-sets when the tests enter a
    wrong order of levels on purpose; exactly those 422 network lines are not counted. Every
    other console error (and every uncaught exception) fails the test."""

    EXPECTED_4XX = (
        "/api/v1/scenarios/validate",
        "/api/v1/limit-sets",
        "/api/v1/limit-sets/strict-soft-spots",
    )

    def __init__(self) -> None:
        self.errors: list[str] = []
        self.ignored: list[str] = []
        self.expected: list[tuple[int, str]] = []

    def expect(self, status: int, path: str) -> None:
        """A test that provokes `status` from `path` on purpose (e.g. a wrong password: 401
        from /api/v1/auth/login) declares it; only that network line is then not counted."""
        self.expected.append((status, path))

    def on_console(self, msg) -> None:
        if msg.type != "error":
            return
        text = msg.text
        url = (msg.location or {}).get("url", "")
        prefix = "Failed to load resource: the server responded with a status of "
        if text.startswith(prefix + "422") and url.endswith(self.EXPECTED_4XX):
            self.ignored.append(f"{text} ({url})")
            return
        if any(
            text.startswith(f"{prefix}{status}") and url.split("?")[0].endswith(path)
            for status, path in self.expected
        ):
            self.ignored.append(f"{text} ({url})")
            return
        self.errors.append(f"console: {text} ({url})")

    def on_pageerror(self, err) -> None:
        self.errors.append(f"pageerror: {err}")


def login(page, server: Server, role: str = "admin") -> None:
    """Log in through the dashboard's login page as the test user of `role`; the tab then holds
    the token in its sessionStorage and shows the user in the top bar."""
    name, password = server.users[role]
    page.goto(server.url + "/#/login")
    page.fill("[data-testid=login-username]", name)
    page.fill("[data-testid=login-password]", password)
    page.click("[data-testid=login-submit]")
    page.wait_for_selector(f"[data-testid=session-user]:has-text('{name}')")


# A deadline for each awaited event (the tests poll for it, they never sleep it out). On a
# 2-core machine under heavy load (load average 15-20) a first page load, most of it
# plotly.min.js, was seen to take up to 59 s; an idle run takes well under 1 s.
PAGE_DEADLINE_MS = 90_000


def _tab(browser, **context_args: Any) -> tuple[Any, Any]:
    context = browser.new_context(
        **{"viewport": {"width": 1366, "height": 768}, "accept_downloads": True, **context_args}
    )
    context.set_default_timeout(PAGE_DEADLINE_MS)  # also for the tabs a test opens from it
    pg = context.new_page()
    log = ConsoleLog()
    pg.on("console", log.on_console)
    pg.on("pageerror", log.on_pageerror)
    pg.console_log = log
    return context, pg


@pytest.fixture
def anon_page(browser, server) -> Iterator[Any]:
    """A dashboard tab that has not logged in."""
    context, pg = _tab(browser)
    try:
        yield pg
    finally:
        context.close()
    log = pg.console_log
    assert not log.errors, "console errors on the dashboard:\n" + "\n".join(log.errors)


def logged_in_tab(browser, server: Server, role: str = "admin") -> Iterator[Any]:
    """A dashboard tab logged in as the test user of ``role``, for a fixture to ``yield
    from``; at its end, no console error."""
    context, pg = _tab(browser)
    try:
        login(pg, server, role)
        yield pg
    finally:
        context.close()
    log = pg.console_log
    assert not log.errors, "console errors on the dashboard:\n" + "\n".join(log.errors)


@pytest.fixture
def page(browser, server) -> Iterator[Any]:
    """A dashboard tab logged in as the admin test user."""
    yield from logged_in_tab(browser, server)


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
