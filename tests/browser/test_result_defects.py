"""The result page draws each defect from the served ``inputs.defects[i].drawing`` (issue 20
item 3): one trace per served profile or set of markers, with the served points, and the list
of defects in words from the served summary. Screenshot: tests/artifacts/result-defects.png."""

from __future__ import annotations

import pytest

from .conftest import wait_for
from .test_dashboard import WEAK_SCENARIO, shot

pytestmark = pytest.mark.browser

DEFECTS = [
    {"type": "rail_dip", "position_m": 38.0, "length_m": 1.0, "depth_mm": 2.0},
    {"type": "voided_sleeper", "position_m": 50.0, "gap_mm": 1.5},
    {"type": "soft_spot", "start_m": 55.0, "end_m": 60.0, "stiffness_factor": 0.5},
]

TRACK_DATA_JS = """() => {
    const d = document.getElementById('track-plot');
    if (!d || !d.data) return null;
    return {traces: d.data.map(t => ({name: t.name, x: t.x, y: t.y, yaxis: t.yaxis})),
            drawn: [...d.querySelectorAll('.scatterlayer .trace')].length,
            bands: (d.layout.shapes || []).filter(s => s.name).map(s => [s.name, s.x0, s.x1])};
}"""


def test_result_page_draws_the_served_defects(page, server, artifacts):
    scenario = {**WEAK_SCENARIO, "duration_s": 0.3, "defects": DEFECTS}
    job = server.api.post("/jobs", json={"scenario": scenario, "label": "drawn defects"}).json()
    wait_for(
        "the defects job",
        lambda: server.api.get(f"/jobs/{job['id']}").json()["status"] in ("succeeded", "failed"),
        timeout=120,
    )
    served = server.api.get(f"/jobs/{job['id']}/result").json()["inputs"]["defects"]
    assert [d["type"] for d in served] == [d["type"] for d in DEFECTS]
    page.goto(f"{server.url}/#/jobs/{job['id']}")
    page.wait_for_selector("[data-testid=defect-2]")
    page.wait_for_function(f"() => {{ const r = ({TRACK_DATA_JS})(); return r && r.drawn > 0; }}")
    drawn = page.evaluate(TRACK_DATA_JS)
    defect_traces = [t for t in drawn["traces"] if "irregularity" not in t["name"]]
    expected = [
        (d["drawing"][part]["chainage_m"], d["drawing"][part]["value"])
        for d in served
        for part in ("profile", "markers")
        if d["drawing"][part] is not None
    ]
    assert len(expected) == 3  # the dip's profile, the void's marker, the soft spot's factor
    assert [(t["x"], t["y"]) for t in defect_traces] == expected
    names = [t["name"] for t in defect_traces]
    assert names[0] == "rail dip 1" and names[1].startswith("voided sleeper 2")
    assert names[2].startswith("soft spot 3") and defect_traces[2]["yaxis"] == "y2"
    assert drawn["drawn"] == len(drawn["traces"])  # each trace is in the SVG
    # a band over the dip and over the soft spot, none for a point
    assert drawn["bands"] == [["rail dip 1", 37.5, 38.5], ["soft spot 3", 55.0, 60.0]]
    for i, d in enumerate(served):
        text = page.inner_text(f"[data-testid=defect-{i}]")
        assert d["drawing"]["summary"] in text, text
    assert "position 38 m, length 1 m, depth 2 mm" in page.inner_text("[data-testid=defect-0]")
    page.locator("#track-plot").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "result-defects.png"))
    shot(page, artifacts / "result-defects-top.png")
