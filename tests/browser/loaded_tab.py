"""A logged-in dashboard tab for a box under heavy load (issue 18 helpers): the same tab and
console checks as conftest's ``page``, but the first navigation (which parses Plotly, 3.5 MB)
and the waits get a longer deadline. Deadlines only: nothing asserts a duration."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from .conftest import _tab, login

DEADLINE_MS = 120_000


def loaded_tab(browser, server, role: str = "admin") -> Iterator[Any]:
    context, pg = _tab(browser)
    pg.set_default_timeout(DEADLINE_MS)
    pg.default_timeout = DEADLINE_MS
    try:
        login(pg, server, role)
        yield pg
    finally:
        context.close()
    log = pg.console_log
    assert not log.errors, "console errors on the dashboard:\n" + "\n".join(log.errors)
