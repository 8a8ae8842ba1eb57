"""Compare two recordings on the line view (issue 18 item 19) in real headless Chromium: the
engineer picks two recordings of the line in the "Compare recordings" control; the page draws
both D1 traces, their difference and the SD per window of both (grouped bars), on a km+m
chainage axis, with a caption naming both recordings by date and the largest change. The
second recording is the first plus a 10 mm dip at 0+700, so the drawn difference is the D1 of
that dip (computed here with the filter of the quality) and the caption reads its place.
Screenshot: tests/artifacts/lines-compare.png."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from trackvib.geometry import d1_filter

from .test_dashboard import shot
from .test_lines import KM_M, ensure_line, recording_samples

pytestmark = pytest.mark.browser

DIP_MM, DIP_AT = 10.0, 700.0


def _dip(x: list[float]) -> list[float]:
    """A Gaussian dip (mm, negative: down) of 2 m half-width at DIP_AT."""
    return [-DIP_MM * math.exp(-(((xi - DIP_AT) / 2.0) ** 2)) for xi in x]


def _upload(server, line_id: str, name: str, day: str, x, z) -> int:
    r = server.api.post(
        f"/lines/{line_id}/recordings",
        json={"name": name, "recorded_on": day, "chainage_m": x, "longitudinal_level_mm": z},
    )
    assert r.status_code == 201, r.text
    return r.json()["id"]


def test_compare_two_recordings_on_the_line_view(page, server, artifacts):
    ensure_line(server, "BLC")
    x, z = recording_samples()
    a = _upload(server, "BLC", "spring run", "2026-03-02", x, z)
    b = _upload(
        server,
        "BLC",
        "autumn run",
        "2026-10-05",
        x,
        [u + v for u, v in zip(z, _dip(x), strict=True)],
    )
    page.console_log.expect(404, "/api/v1/studies")  # a branch without the study service
    page.goto(server.url + "/#/lines/BLC")
    page.wait_for_selector("[data-testid=compare-a]")
    page.select_option("[data-testid=compare-a]", str(a))
    page.select_option("[data-testid=compare-b]", str(b))
    page.wait_for_function(
        "() => document.getElementById('compare-chart') && "
        "(document.getElementById('compare-chart').data || []).length >= 5"
    )
    page.wait_for_selector("#compare-chart .plot-container")
    traces = page.evaluate("""() => document.getElementById('compare-chart').data
        .map(t => ({name: t.name, type: t.type, x: t.x, y: t.y}))""")
    names = [t["name"] for t in traces]
    want = [
        "D1 recording 2026-03-02",
        "D1 recording 2026-10-05",
        "difference 2026-10-05 − 2026-03-02",
        "SD 2026-03-02",
        "SD 2026-10-05",
    ]
    assert names == want, names
    assert [t["type"] for t in traces] == ["scatter"] * 3 + ["bar"] * 2

    # the drawn difference is the D1 of the added dip, peaking at its place
    xa = np.asarray(x)
    want_dip = d1_filter(xa, np.asarray(_dip(x)) / 1000.0) * 1000.0
    dx, dy = np.asarray(traces[2]["x"]), np.asarray(traces[2]["y"])
    assert np.allclose(dy, np.interp(dx, xa, want_dip), atol=2e-3)
    k = int(np.argmax(np.abs(dy)))
    assert abs(dx[k] - DIP_AT) <= 0.25 and dy[k] == pytest.approx(want_dip.min(), abs=2e-3)
    # the SD bars: the same windows for both, b larger only in the window holding the dip
    sa, sb = traces[3], traces[4]
    assert sa["x"] == sb["x"] and len(sa["x"]) == 5
    grew = [cx for cx, u, v in zip(sa["x"], sa["y"], sb["y"], strict=True) if v - u > 0.01]
    assert grew == [700.0], (sa, sb)

    caption = page.inner_text("[data-testid=compare-caption]")
    assert "2026-03-02" in caption and "2026-10-05" in caption, caption
    assert "spring run" in caption and "autumn run" in caption, caption
    m = re.search(r"largest change (−?-?[\d.]+) mm at (\S+)", caption)
    assert m, caption
    assert m.group(2).rstrip(",;.") == "0+700.0", caption
    assert float(m.group(1).replace("−", "-")) == pytest.approx(want_dip.min(), abs=0.01)

    ticks = page.evaluate("""() => [...document.querySelectorAll(
        '#compare-chart .xaxislayer-above text')].map(t => t.textContent.trim())""")
    assert ticks and all(KM_M.match(t) for t in ticks), ticks
    # all three strips are drawn inside the panel: ten SD bars (5 windows x 2 recordings)
    assert page.locator("#compare-chart .barlayer .point").count() == 10
    box = page.locator("#compare-chart .barlayer").bounding_box()
    panel = page.locator("[data-testid=compare-panel]").bounding_box()
    assert box and panel and box["y"] + box["height"] <= panel["y"] + panel["height"]
    page.locator("[data-testid=compare-panel]").scroll_into_view_if_needed()
    page.locator("[data-testid=compare-panel]").screenshot(
        path=str(artifacts / "lines-compare.png")
    )
    shot(page, "/tmp/shots/lines-compare-page.png", full_page=True)
