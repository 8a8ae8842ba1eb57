"""Issue 20: the peak wheel-rail force's envelope had no limit line (its quantity was tied to its
envelope by a naming rule it broke). The envelopes plot now reads GET /outputs: the drawn
limit segments are compared with the job's check rows, and the minimum force drawn with it
with the envelope the service serves."""

from __future__ import annotations

import pytest

from .test_dashboard import ensure_weak_job

pytestmark = pytest.mark.browser

LIMIT_SHORT = {"alert": "AL", "intervention": "IL", "immediate_action": "IAL"}


def _segments(trace: dict) -> set[tuple[float, float, float]]:
    """(start_m, end_m, limit) of each drawn segment of a limit trace (x0, x1, null, ...)."""
    x, y = trace["x"], trace["y"]
    return {
        (round(x[i], 6), round(x[i + 1], 6), round(y[i], 6))
        for i in range(0, len(x) - 1, 3)
        if x[i] is not None and y[i] == y[i + 1]
    }


def _expected(checks: list[dict], quantity: str, level: str, sections: dict) -> set:
    """(start_m, end_m, limit) of each section's check row of ``quantity`` at ``level``."""
    out = set()
    for c in checks:
        lim = c["limits"].get(level)
        if c["quantity"] == quantity and isinstance(lim, int | float):
            s = sections[c["section_id"]]
            out.add((round(s["start_m"], 6), round(s["end_m"], 6), round(lim, 6)))
    return out


def test_the_wheel_force_envelope_draws_the_limits_of_its_quantities(page, server, artifacts):
    job_id = ensure_weak_job(server)
    outputs = {o["key"]: o for o in server.api.get("/outputs").json()["items"] if o["key"]}
    peak, low = outputs["max_wheel_rail_force_kN"], outputs["min_wheel_rail_force_kN"]
    quantities = server.api.get("/quantities").json()["items"]
    peak_q = next(q["name"] for q in quantities if q["source"] == peak["key"])
    low_q = next(q["name"] for q in quantities if q["source"] == low["key"])
    result = server.api.get(f"/jobs/{job_id}/result").json()
    sections = {s["id"]: s for s in result["sections"]}
    envelopes = server.api.get(f"/jobs/{job_id}/envelopes").json()
    envelopes = envelopes.get("envelopes", envelopes)
    want_peak = {lv: _expected(result["checks"], peak_q, lv, sections) for lv in LIMIT_SHORT}
    assert any(want_peak.values()), "the default set checks the peak force: limits expected"

    page.goto(server.url + f"/#/jobs/{job_id}")
    page.wait_for_function(
        "() => { const d = document.getElementById('envelope-plot');"
        " return d && d.data && d.data.length > 0; }"
    )
    page.select_option("#envelope-quantity", peak["envelope"])
    page.wait_for_function(
        "() => document.getElementById('envelope-plot').data[0].name"
        ".startsWith('Peak wheel-rail force')"
    )
    traces = page.evaluate(
        "() => document.getElementById('envelope-plot')"
        ".data.map(t => ({name: t.name, x: t.x, y: t.y}))"
    )
    by_name = {t["name"]: t for t in traces}
    for lv, short in LIMIT_SHORT.items():
        drawn = _segments(by_name[f"{short} limit"]) if f"{short} limit" in by_name else set()
        assert drawn == want_peak[lv], (lv, drawn, want_peak[lv])
        want_low = _expected(result["checks"], low_q, lv, sections)
        name = f"min. {short} limit"
        drawn_low = _segments(by_name[name]) if name in by_name else set()
        assert drawn_low == want_low, (lv, drawn_low, want_low)
    assert any(_expected(result["checks"], low_q, lv, sections) for lv in LIMIT_SHORT)
    # the maximum and, drawn with it, the minimum of the same channel: the served envelopes
    assert traces[0]["y"] == envelopes[peak["envelope"]]
    low_trace = next(t for t in traces if t["name"].endswith("(min over run)"))
    assert low_trace["name"].startswith("Minimum wheel-rail force")
    assert low_trace["y"] == envelopes[low["envelope"]]
    page.locator("#envelope-plot").scroll_into_view_if_needed()
    page.screenshot(path=str(artifacts / "envelope-wheel-force-limits.png"))
