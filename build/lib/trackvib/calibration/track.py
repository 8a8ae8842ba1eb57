"""The line's track as the solver's regions: its base track and section overrides merged and
checked by the solver's own resolve stages (parse, merge presets, validate)."""

from __future__ import annotations

import copy

from trackvib.solver.merge import merge_presets
from trackvib.solver.properties import Region
from trackvib.solver.resolve import validate
from trackvib.solver.scenario import parse_scenario

# A placeholder vehicle and run that let the solver's stages check the track alone.
_NO_RUN = {"vehicle": {"type": "moving_load", "loads_kN": [1.0]}, "speed_kmh": 0, "duration_s": 1}


def line_regions(track, sections: list[dict], start_m: float, end_m: float) -> list[Region]:
    """Regions of the track from ``start_m`` to ``end_m`` (m): the base track first, then one
    per section (dicts ``id``, ``start_m``, ``end_m``, optional ``track`` overrides). Raises
    ScenarioError naming the field of a track the solver refuses."""
    secs = [
        {k: copy.deepcopy(s[k]) for k in ("id", "start_m", "end_m", "track") if k in s}
        for s in sections
    ]
    scenario = parse_scenario({**_NO_RUN, "track": copy.deepcopy(track), "sections": secs})
    v = validate(merge_presets(scenario))
    return [Region(float(start_m), float(end_m), v.base), *v.section_regions]
