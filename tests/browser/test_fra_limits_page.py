"""The limit editor shows a set defined in inches with the inches beside the stored mm (issue 25
item 2): fra-213-class-4, 49 CFR 213.63, 2 in at the mid-ordinate of a 62 ft chord."""

from __future__ import annotations

import math

import pytest

MM_PER_IN = 25.4  # exact
CLASS_4_IN = 2.0  # 49 CFR 213.63, table of track surface, 62 ft chord profile row, class 4


def test_fra_class_4_shows_mm_and_inches(page, server, artifacts):
    page.goto(server.url + "/#/limits/fra-213-class-4")
    page.wait_for_selector("[data-testid=ls-row-profile_mco_62ft_mm]")
    sel = "[data-testid=ls-profile_mco_62ft_mm-immediate_action]"
    assert float(page.input_value(sel)) == CLASS_4_IN * MM_PER_IN
    unit = page.inner_text("[data-testid=ls-profile_mco_62ft_mm-immediate_action-unit]")
    assert unit == f"mm ({CLASS_4_IN:g} in)"
    # the levels the regulation does not give are left unset: empty, "not checked"
    for lv in ("alert", "intervention"):
        s = f"[data-testid=ls-profile_mco_62ft_mm-{lv}]"
        assert page.input_value(s) == ""
        assert page.get_attribute(s, "placeholder") == "not checked"
        assert page.inner_text(f"[data-testid=ls-profile_mco_62ft_mm-{lv}-unit]") == "mm"
    row = page.inner_text("[data-testid=ls-row-profile_mco_62ft_mm]")
    assert "62 ft" in row
    page.locator("[data-testid=ls-row-profile_mco_62ft_mm]").screenshot(
        path=str(artifacts / "limits-fra-213-class-4.png")
    )


def test_recording_checked_against_fra_class_4_shows_its_offset_and_level(page, server, artifacts):
    """A 60 mm cosine dip over 10 m, checked against fra-213-class-4: the line page shows the
    section's 62 ft chord offset (analytic: the depth, the chord ends on level rail) and the
    immediate-action level (60 mm > 2 in = 50.8 mm)."""
    line = {
        "id": "FRAB",
        "name": "fra page line",
        "track": "zhai-2004",
        "sections": [{"id": "A", "start_m": 0, "end_m": 200}],
    }
    r = server.api.post("/lines", json=line)
    assert r.status_code == 201, r.text
    depth, at, lam = 60.0, 100.0, 10.0
    x = [i * 0.1 for i in range(2001)]
    z = [
        -0.5 * depth * (1 + math.cos(2 * math.pi * (xi - at) / lam))
        if abs(xi - at) < lam / 2
        else 0.0
        for xi in x
    ]
    body = {
        "name": "fra dip",
        "recorded_on": "2026-11-02",
        "limit_set": "fra-213-class-4",
        "chainage_m": x,
        "longitudinal_level_mm": z,
    }
    r = server.api.post("/lines/FRAB/recordings", json=body)
    assert r.status_code == 201, r.text
    rec = r.json()
    expected_level = "immediate_action" if depth > CLASS_4_IN * MM_PER_IN else None
    assert expected_level == "immediate_action"
    page.goto(server.url + f"/#/lines?line=FRAB&recording={rec['id']}")
    page.wait_for_selector("[data-testid=quality-section-A-mco]")
    shown = float(page.inner_text("[data-testid=quality-section-A-mco]"))
    assert shown == pytest.approx(depth, rel=1e-3)
    assert page.get_attribute("[data-testid=quality-section-A]", "data-level") == expected_level
    # the SD and D1 quantities are off in this set: shown as not checked, never as OK
    assert [w["checked"] for w in rec["quality"]["sd"]] == [False]
    assert page.get_attribute("[data-testid=quality-row-0]", "data-level") == "none"
    assert page.inner_text("[data-testid=quality-row-0] .badge") == "not checked"
    assert "not checked" in page.inner_text("[data-testid=isolated-defects-none]")
    page.locator("[data-testid=quality-panel]").screenshot(
        path=str(artifacts / "lines-quality-fra.png")
    )
