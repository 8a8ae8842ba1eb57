"""Archiving a line from the lines page (issue 18): an admin's *Archive* button (after a
confirm) takes the line out of the list, the service records who did it, *show archived lines*
lists it again with its badge and *Unarchive* brings it back; a viewer sees no such button."""

from __future__ import annotations

import pytest

from .conftest import login
from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE = {
    "id": "BARC",
    "name": "Line to archive",
    "track": "zhai-2004",
    "sections": [{"id": "A", "start_m": 0, "end_m": 60}],
}


def test_admin_archives_and_unarchives_a_line(page, server, artifacts):
    if server.api.get("/lines/BARC").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    page.on("dialog", lambda d: d.accept())
    page.goto(server.url + "/#/lines")
    row = page.locator("[data-testid=line-row-BARC]")
    row.wait_for()
    page.click("[data-testid=line-archive-BARC]")
    row.wait_for(state="detached")
    line = server.api.get("/lines/BARC").json()
    assert line["archived"] is True and line["archived_by"] == server.users["admin"][0]
    events = server.api.get("/audit", params={"target_type": "line", "target_id": "BARC"}).json()
    assert [e["action"] for e in events["items"]][:1] == ["line.archive"]
    listed = [li["id"] for li in server.api.get("/lines", params={"limit": 500}).json()["items"]]
    assert "BARC" not in listed

    page.check("[data-testid=lines-show-archived]")
    page.wait_for_selector("[data-testid=line-archived-BARC]")
    assert "archived" in page.inner_text("[data-testid=line-row-BARC]")
    shot(page, artifacts / "lines-archived.png")
    page.click("[data-testid=line-unarchive-BARC]")
    page.wait_for_selector("[data-testid=line-archive-BARC]")
    assert page.locator("[data-testid=line-archived-BARC]").count() == 0
    assert server.api.get("/lines/BARC").json()["archived"] is False


def test_a_viewer_sees_no_archive_button(anon_page, server):
    if server.api.get("/lines/BARC").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    login(anon_page, server, "viewer")
    anon_page.goto(server.url + "/#/lines")
    anon_page.wait_for_selector("[data-testid=line-row-BARC]")
    assert anon_page.locator("[data-testid^=line-archive-]").count() == 0
    assert anon_page.locator("[data-testid^=line-unarchive-]").count() == 0
