"""The printable report's section colours (issue 18 leftovers): a level reached shows its colour
on a partly covered (not assessed) section too; a not-assessed section without a level is grey,
never the fine colour; only an assessed section without a level reads fine."""

from __future__ import annotations

import pytest

from trackvib.service.studies.report import (
    LEVEL_COLOURS,
    NOT_ASSESSED_COLOUR,
    section_cell,
    section_colour,
)

LEVELS = ["alert", "intervention", "immediate_action"]


@pytest.mark.parametrize("level", LEVELS)
@pytest.mark.parametrize("assessed", [True, False])
def test_a_level_reached_shows_its_colour_covered_or_not(level, assessed):
    sec = {"worst_level": level, "assessed": assessed}
    assert section_colour(sec) == LEVEL_COLOURS[level] != NOT_ASSESSED_COLOUR
    cell = section_cell(sec)
    assert f'class="lv-{level}"' in cell and level.replace("_", " ") in cell
    assert ("partly covered" in cell) is (not assessed)


def test_not_assessed_without_a_level_is_grey_never_fine():
    sec = {"worst_level": None, "assessed": False}
    assert section_colour(sec) == NOT_ASSESSED_COLOUR != LEVEL_COLOURS[None]
    assert section_cell(sec) == '<td class="na">not assessed</td>'


def test_only_an_assessed_section_without_a_level_reads_fine():
    sec = {"worst_level": None, "assessed": True}
    assert section_colour(sec) == LEVEL_COLOURS[None]
    assert section_cell(sec) == "<td>ok</td>"
