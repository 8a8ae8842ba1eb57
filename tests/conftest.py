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


def _marks_deselected(config, marks: set[str]) -> bool:
    """Whether ``-m`` deselects every test carrying ``marks``, whatever other markers it has
    (each combination of the other project markers is tried, and any other name both ways)."""
    from itertools import combinations

    from _pytest.mark.expression import Expression

    if not config.option.markexpr:
        return False
    expr = Expression.compile(config.option.markexpr)
    project = {"slow", "browser", "e2e"}
    others = sorted(project - marks)
    for n in range(len(others) + 1):
        for extra in combinations(others, n):
            present = marks | set(extra)
            for rest in (False, True):

                def has(name: str, /, present=present, rest=rest, **kwargs) -> bool:
                    return name in present if name in project else rest

                if expr.evaluate(has):
                    return False
    return True


# The collector's thresholds in a test process (chosen, assumed): a few hundred apps, engines
# and schemas are built one after another, and with the default (700, 10, 10) the collector
# walked the growing heap again and again (the fast set took about 10 % less CPU with these).
GC_THRESHOLDS = (10_000, 20, 10)


def pytest_collection_finish(session) -> None:
    """What collection built (modules, parameters) stays for the whole run: moved out of the
    collector's sight (``gc.freeze``), and the collector runs less often."""
    import gc

    gc.collect()
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)


def pytest_ignore_collect(collection_path: Path, config) -> bool | None:
    """Do not import a ``SLOW_MODULES`` module whose tests ``-m`` deselects anyway: the schema
    fuzz module migrates a database and builds its cases at import (seconds of CPU)."""
    if collection_path in SLOW_MODULES and _marks_deselected(config, {"slow"}):
        return True
    return None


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
