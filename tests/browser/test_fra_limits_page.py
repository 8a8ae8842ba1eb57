"""The limit editor shows a set defined in inches with the inches beside the stored mm (issue 25
item 2): fra-213-class-4, 49 CFR 213.63, 2 in at the mid-ordinate of a 62 ft chord."""

from __future__ import annotations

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
