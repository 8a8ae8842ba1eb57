"""Measurements and calibrations on the line view (issue 22 item 4) in real headless Chromium.

A 300 m line of three sections (the last with its own subgrade) is measured: loaded deflections
computed here with the solver over a soft 30 m stretch (40 % of the base subgrade stiffness)
from 0+020 to 0+280, 2 % noise (seeded). The engineer uploads the CSV on the line view, starts
a calibration of the subgrade stiffness at 10 m (the parameter chosen among those the service
says a loaded deflection can fit), and the page polls it to the end. The drawn traces are
checked against the service's numbers (the curves, the 95 % band, the fitted steps) and the
sections' value before the fit against the line's track; the confirmation's old → new values
against a length weighting of the segments computed here (the part of a section the
measurement misses counted at its current value); then the apply writes version 2, which the
page shows and the API holds. Screenshot: tests/artifacts/lines-calibration.png."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from trackvib.calibration import line_regions
from trackvib.calibration.parameters import KINDS
from trackvib.solver.deflection import LoadedDeflection

from .test_dashboard import shot

pytestmark = pytest.mark.browser

LINE_ID = "BCAL"
SUB = "subgrade.stiffness_N_per_m"
BASE_SUBGRADE = 7.68e7  # the seed-ballasted preset's subgrade stiffness, N/m per rail seat
C_SUBGRADE = 6.0e7  # section C's own subgrade, N/m per rail seat
SOFT = (140.0, 170.0)
FROM_M, TO_M = 20.0, 280.0
AXLE_KN = 180.0
SECTIONS = [
    {"id": "A", "start_m": 0, "end_m": 100},
    {"id": "B", "start_m": 100, "end_m": 200},
    {
        "id": "C",
        "start_m": 200,
        "end_m": 300,
        "track": {"subgrade": {"stiffness_N_per_m": C_SUBGRADE}},
    },
]
CURRENT = {"A": BASE_SUBGRADE, "B": BASE_SUBGRADE, "C": C_SUBGRADE}


def _measured() -> tuple[np.ndarray, np.ndarray]:
    """Deflections (mm, down +) from the solver every 0.5 m over the soft stretch, 2 % noise."""
    soft = {"id": "soft", "start_m": SOFT[0], "end_m": SOFT[1]}
    soft["track"] = {"subgrade": {"stiffness_N_per_m": 0.4 * BASE_SUBGRADE}}
    regions = line_regions("seed-ballasted", [soft, SECTIONS[2]], -15.0, 315.0)
    x = np.arange(FROM_M, TO_M + 1e-9, 0.5)
    fwd = LoadedDeflection(regions, 330.0, x, 0.5 * AXLE_KN * 1e3, SUB)
    w_mm = fwd.solve(fwd.base_k, False)[0] * 1e3
    rng = np.random.default_rng(2022)
    return x, w_mm * (1.0 + 0.02 * rng.standard_normal(x.size))


def _steps(pieces: list[tuple[float, float, float]]) -> tuple[list[float], list[float]]:
    """A step line of contiguous pieces (start, end, value), as the page should draw it."""
    x, y = [], []
    for a, b, v in pieces:
        x += [a, b]
        y += [v, v]
    return x, y


def _weighted(segs: list[tuple[float, float, float]], start: float, end: float, now: float):
    """A section's length-weighted value of the segments, the rest of it at ``now``."""
    total = covered = 0.0
    for a, b, v in segs:
        overlap = max(0.0, min(end, b) - max(start, a))
        total += overlap * v
        covered += overlap
    return (total + now * (end - start - covered)) / (end - start)


def _mn(text: str) -> float:
    return float(text) * 1e6


def _upload_and_start(page, server, csv) -> None:
    """On the line view: upload the CSV as a loaded deflection, start the calibration."""
    page.goto(server.url + f"/#/lines/{LINE_ID}")
    page.wait_for_selector("[data-testid=measurement-upload]")
    page.select_option("[data-testid=meas-kind]", "loaded_deflection")
    page.fill("[data-testid=meas-name]", "rsmv run")
    page.fill("[data-testid=meas-field-axle_load_kN]", "180")
    page.set_input_files("[data-testid=meas-file]", str(csv))
    page.click("[data-testid=meas-upload]")
    page.wait_for_selector("[data-testid^=measurement-row-]")
    row = page.inner_text("[data-testid=measurements-table] tbody tr")
    assert "rsmv run" in row and "loaded_deflection" in row and "0+020 – 0+280" in row, row
    # the parameters offered are what the service says a loaded deflection can fit
    offered = page.eval_on_selector_all(
        "[data-testid=cal-parameter] option", "os => os.map(o => o.value)"
    )
    assert offered == list(KINDS["loaded_deflection"]), offered
    page.select_option("[data-testid=cal-parameter]", SUB)
    page.fill("[data-testid=cal-resolution]", "10")
    # every status line the page shows, from the first poll on (a MutationObserver: no sleeps)
    page.evaluate("""() => { window.__calStatus = [];
        new MutationObserver(() => { const s = document.querySelector('[data-testid=cal-status]');
          if (s && s.textContent && window.__calStatus.at(-1) !== s.textContent)
            window.__calStatus.push(s.textContent); })
        .observe(document.querySelector('[data-testid=calibrations-panel]'),
                 {subtree: true, childList: true, characterData: true}); }""")
    page.click("[data-testid=cal-start]")


def _check_traces(page, cal) -> None:
    traces = page.evaluate("""() => document.getElementById('calibration-chart').data
        .map(t => ({name: t.name, x: t.x, y: t.y, fill: t.fill || null}))""")
    names = [t["name"] for t in traces]
    assert names == [
        "measured deflection",
        "modelled deflection",
        "95 % interval (low)",
        "95 % interval",
        f"fitted {SUB}",
        "sections before the fit",
    ], names
    curves = cal["curves"]
    for t, key in ((traces[0], "measured_deflection_mm"), (traces[1], "modelled_deflection_mm")):
        assert t["x"] == pytest.approx(curves["chainage_m"])
        assert t["y"] == pytest.approx(curves[key])
    segs = cal["segments"]
    for t, key in ((traces[2], "low_95"), (traces[3], "high_95"), (traces[4], "value")):
        x, y = _steps([(s["start_m"], s["end_m"], s["parameters"][SUB][key]) for s in segs])
        assert t["x"] == pytest.approx(x) and t["y"] == pytest.approx(y), t["name"]
    assert traces[3]["fill"] == "tonexty"  # the band: filled from the low steps to the high
    x, y = _steps([(s["start_m"], s["end_m"], CURRENT[s["id"]]) for s in SECTIONS])
    assert traces[5]["x"] == pytest.approx(x) and traces[5]["y"] == pytest.approx(y)


def _check_view_after_apply(page, line: dict) -> None:
    """The line view's head and its sections show the version GET /lines/{id} now holds (the
    view is drawn again after the apply; the calibration's result box stays)."""
    page.wait_for_function(
        "v => document.querySelector('[data-testid=line-view-sub]')"
        "?.innerText.startsWith(`version ${v} · `)",
        arg=line["version"],
    )
    sub = page.inner_text("[data-testid=line-view-sub]")
    n = len(line["sections"])
    assert sub == f"version {line['version']} · 0+000 – 0+300 · {n} sections", sub
    assert page.is_visible("[data-testid=cal-applied]")
    page.wait_for_selector("[data-testid=band-B]")
    page.click("[data-testid=band-B]")
    shown = json.loads(page.inner_text("[data-testid=section-panel-track]"))
    held = next(s for s in line["sections"] if s["id"] == "B")["track"]
    assert shown == held, (shown, held)


def test_upload_calibrate_draw_and_apply_on_the_line_view(page, server, artifacts, tmp_path):
    r = server.api.post(
        "/lines",
        json={"id": LINE_ID, "name": "calibrated", "track": "seed-ballasted", "sections": SECTIONS},
    )
    assert r.status_code == 201, r.text
    x, w = _measured()
    csv = tmp_path / "rsmv.csv"
    rows = "".join(f"{a:.2f},{b:.6f}\n" for a, b in zip(x, w, strict=True))
    csv.write_text("chainage_m,deflection_mm\n" + rows)
    page.console_log.expect(404, "/api/v1/studies")  # a branch without the study service
    _upload_and_start(page, server, csv)
    page.wait_for_function(
        "() => document.querySelector('[data-testid=calibration-view][data-drawn]') && "
        "(document.getElementById('calibration-chart').data || []).length === 6",
        timeout=1_500_000,  # a loaded 2-core box: the workers warm up, then a few s of CPU
    )
    cals = server.api.get(f"/lines/{LINE_ID}/calibrations").json()["items"]
    assert len(cals) == 1
    cal = server.api.get(f"/calibrations/{cals[0]['id']}").json()
    assert cal["status"] == "succeeded" and cal["fitted"] == [SUB]
    shown = page.evaluate("() => window.__calStatus")
    done = f"Calibration {cal['id']} of measurement {cal['measurement_id']}: succeeded, 100 %"
    assert shown and shown[-1] == done, shown
    assert page.get_attribute("[data-testid=cal-progress]", "data-progress") == "1"
    picked = page.eval_on_selector("[data-testid=cal-pick]", "s => s.selectedOptions[0].text")
    assert picked == f"{cal['id']}: measurement {cal['measurement_id']}, {SUB} (succeeded)", picked
    _check_traces(page, cal)
    segs = [(s["start_m"], s["end_m"], s["parameters"][SUB]["value"]) for s in cal["segments"]]
    soft = [v for a, b, v in segs if a >= SOFT[0] and b <= SOFT[1]]
    assert soft and max(soft) < 0.7 * BASE_SUBGRADE  # the fit found the soft stretch

    # the confirmation: per section, the value now -> the length-weighted value
    page.click("[data-testid=cal-apply]")
    page.wait_for_selector("[data-testid=cal-confirm]")
    lines = page.eval_on_selector_all(
        "[data-testid=cal-changes] li", "ls => ls.map(l => l.innerText)"
    )
    pattern = re.compile(r"^(\w+) \((\S+) – (\S+)\): ([\d.]+) MN/m → ([\d.]+) MN/m$")
    want = {s["id"]: _weighted(segs, s["start_m"], s["end_m"], CURRENT[s["id"]]) for s in SECTIONS}
    seen = {}
    for text in lines:
        m = pattern.match(text)
        assert m, lines
        sid, old, new = m.group(1), _mn(m.group(4)), _mn(m.group(5))
        assert old == pytest.approx(CURRENT[sid], rel=1e-3), text
        assert new == pytest.approx(want[sid], rel=1e-3), text
        seen[sid] = (m.group(2), m.group(3))
    assert seen == {"A": ("0+000", "0+100"), "B": ("0+100", "0+200"), "C": ("0+200", "0+300")}
    assert want["B"] < 0.95 * BASE_SUBGRADE  # the soft stretch pulls B down: a change shown
    assert server.api.get(f"/lines/{LINE_ID}").json()["version"] == 1  # the preview wrote nothing
    page.locator("[data-testid=calibrations-panel]").screenshot(
        path=str(artifacts / "lines-calibration.png"),
        style=".topbar { position: static !important; }",  # not stitched over the panel
    )

    # confirmed: version 2 written, shown with its sections' values
    assert page.inner_text("[data-testid=line-view-sub]").startswith("version 1 · ")
    page.click("[data-testid=cal-apply-confirm]")
    page.wait_for_selector("[data-testid=cal-applied]")
    head = page.inner_text("[data-testid=cal-applied] strong")
    assert head == f"Line {LINE_ID} is now at version 2 (from calibration {cal['id']}).", head
    line = server.api.get(f"/lines/{LINE_ID}").json()
    assert line["version"] == 2
    got = {s["id"]: s["track"]["subgrade"]["stiffness_N_per_m"] for s in line["sections"]}
    assert got == pytest.approx(want, rel=1e-6)
    items = page.eval_on_selector_all(
        "[data-testid=cal-applied-sections] li", "ls => ls.map(l => l.innerText)"
    )
    for text, sid in zip(items, ("A", "B", "C"), strict=True):
        m = re.match(rf"^{sid}: {re.escape(SUB)} ([\d.]+) MN/m$", text)
        assert m and _mn(m.group(1)) == pytest.approx(want[sid], rel=1e-3), items
    href = page.get_attribute("[data-testid=cal-applied-open]", "href")
    assert href == f"#/lines/{LINE_ID}?version=2"
    _check_view_after_apply(page, line)
    shot(page, "/tmp/shots/lines-calibration-page.png", full_page=True)
