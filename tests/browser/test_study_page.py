"""The study page (#/studies/{id}) in real headless Chromium (issue 18, item 11): its header
reads as words while the study runs and once it is over (no "null" or "undefined" printed for
the actions it does not offer), and the progress shows the time the study took."""

from __future__ import annotations

import re

import pytest

from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE = {
    "id": "BSP",
    "name": "Study page line",
    "track": {"preset": "zhai-2004", "rail": {"elements_per_bay": 2}},
    "sections": [{"id": f"S{i + 1}", "start_m": 20 * i, "end_m": 20 * (i + 1)} for i in range(3)],
}
RUN = {"vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]}, "speed_kmh": 200}
NOT_WORDS = re.compile(r"null|undefined|NaN|\[object")


def _header(page) -> str:
    return page.inner_text(".page-head")


def test_study_header_reads_as_words_running_and_finished(page, server, artifacts):
    if server.api.get("/lines/BSP").status_code == 404:
        assert server.api.post("/lines", json=LINE).status_code == 201
    r = server.api.post(
        "/studies",
        json={"line_id": "BSP", "from_m": 0, "to_m": 60, "window_m": 20, "runs": [RUN],
              "label": "header check"},
    )  # fmt: skip
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    page.goto(server.url + f"/#/studies/{sid}")
    page.wait_for_selector(".study-progress [data-status]")
    first = _header(page)
    assert f"Study {sid}" in first and "line BSP" in first and "header check" in first, first
    assert not NOT_WORDS.search(first), first
    status, timing = page.evaluate(  # one read: the page redraws every second
        """() => [document.querySelector('.study-progress [data-status]').dataset.status,
                  document.querySelector('[data-testid=study-timing]').innerText]"""
    )
    if status in ("queued", "running"):  # caught while it runs: elapsed, or still waiting
        assert timing == "waiting for a worker" or timing.startswith("elapsed "), timing
        assert not NOT_WORDS.search(timing), timing
    page.wait_for_function(
        "() => ['succeeded', 'failed', 'cancelled'].includes("
        "document.querySelector('.study-progress [data-status]')?.dataset.status)",
        timeout=300_000,
    )
    page.wait_for_selector("[data-testid=study-report]")
    done = _header(page)
    assert not NOT_WORDS.search(done), done
    assert "Printable report" in done and "Delete" in done, done
    study = server.api.get(f"/studies/{sid}").json()
    assert study["status"] == "succeeded", study
    timing = page.inner_text("[data-testid=study-timing]")
    assert timing.startswith("took "), timing
    shot(page, artifacts / "study-page-header.png")
