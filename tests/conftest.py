"""Test configuration for the whole suite.

- ``tests/helpers.py`` is importable from every test module.
- Markers (``make test-fast`` deselects all three; ``make test`` runs all):
  - ``browser``: everything under tests/browser/ (headless Chromium against a real server),
    added here by location, with ``e2e``;
  - ``e2e``: a test that starts a real `trackvib serve` or `trackvib worker` process, in a
    fixture of any scope or in its body, carries it explicitly (module ``pytestmark`` or
    ``@pytest.mark.e2e``). ``Service.start()`` (and the Celery workers' and the dashboard
    server's start) refuse to run in a test without it, and a test requesting one of the
    session's servers (``SERVER_FIXTURES``) is refused at setup, so the rule enforces itself;
  - ``slow``: the modules in ``SLOW_MODULES`` (migrations in subprocesses, the schema fuzz
    run); slow physics tests and every test running CLI subprocesses carry an explicit
    ``@pytest.mark.slow``.
"""

import os
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parent
sys.path.insert(0, str(TESTS))
# FastAPI's TestClient sends `Host: testserver`, which the default allow-list (the bound host and
# the loopback names) refuses; the servers the tests spawn inherit this list and are reached at
# 127.0.0.1. tests/service/test_security.py checks the default list with this variable unset.
os.environ.setdefault("TRACKVIB_ALLOWED_HOSTS", "127.0.0.1,localhost,::1,testserver")

# session-scoped real servers: started by the first test that asks, so checked per test
SERVER_FIXTURES = {"service", "server", "celery_service"}
SLOW_MODULES = {
    TESTS / "service" / "test_migrations.py",  # alembic up/down/up in subprocesses
    TESTS / "service" / "test_schema_fuzz.py",  # property-based sweep of every operation
}


def pytest_collection_modifyitems(config, items) -> None:
    for item in items:
        path = Path(str(item.path))
        if TESTS / "browser" in path.parents:
            item.add_marker(pytest.mark.browser)
            item.add_marker(pytest.mark.e2e)
        if path in SLOW_MODULES:
            item.add_marker(pytest.mark.slow)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item) -> None:
    """Record the test for ``infra.require_e2e`` (fixtures are set up after this hook)."""
    import infra

    infra.CURRENT_TEST[:] = [item]
    if SERVER_FIXTURES & set(item.fixturenames):
        used = ", ".join(sorted(SERVER_FIXTURES & set(item.fixturenames)))
        infra.require_e2e(f"a real server ({used})")


# ---- real Redis and PostgreSQL servers (tests/infra.py), one each per session -------------


@pytest.fixture(scope="session")
def redis_server(tmp_path_factory):
    """A real `redis-server` on a free loopback port (``.url``, ``.restart()``)."""
    from infra import RedisServer

    server = RedisServer(tmp_path_factory.mktemp("redis"))
    try:
        yield server.start()
    finally:
        server.stop()


@pytest.fixture(scope="session")
def postgres_server():
    """A real PostgreSQL cluster on a free loopback port; ``.create_database()`` gives a
    new empty database's URL (``postgresql+psycopg://...``)."""
    from infra import PostgresServer

    server = PostgresServer()
    try:
        yield server.start()
    finally:
        server.cleanup()  # stops the server and removes its directory
