"""The rail mesh's nodes, computed a bay at a time with numpy (issue 19 item 7: the study
estimate's cost checks spent most of their time in a per-bay Python loop), are exactly the
nodes of the per-bay definition written out here."""

from __future__ import annotations

import numpy as np
import pytest

from trackvib.solver.mesh import props_at, rail_nodes, sleeper_positions, track_start_m
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import parse_scenario


def _reference(length_m: float, sleepers: np.ndarray, regions) -> tuple[np.ndarray, np.ndarray]:
    """Per bay: elements_per_bay x (bay / spacing) equal elements (at least one), with the
    properties at the bay's middle; every sleeper is a node."""
    x0 = track_start_m(regions)
    cuts = np.concatenate([[x0], sleepers, [x0 + length_m]])
    xs, sleeper_node = [x0], []
    for i in range(len(cuts) - 1):
        a, b = cuts[i], cuts[i + 1]
        props = props_at(regions, 0.5 * (a + b))
        n_el = max(1, round(props.elements_per_bay * (b - a) / props.sleeper_spacing_m))
        xs.extend(a + (b - a) * np.arange(1, n_el + 1) / n_el)
        if i < len(sleepers):
            sleeper_node.append(len(xs) - 1)
    return np.array(xs), np.array(sleeper_node, dtype=int)


@pytest.mark.parametrize(
    "start_m, sections",
    [
        (0.0, []),
        (
            118_803.6,
            [
                {"id": "a", "start_m": 118_803.6, "end_m": 118_850.3},
                {
                    "id": "b",
                    "start_m": 118_850.3,
                    "end_m": 118_900,
                    "track": {"rail": {"elements_per_bay": 2}, "sleeper": {"spacing_m": 0.65}},
                },
                {"id": "c", "start_m": 118_900, "end_m": 118_953.6},
            ],
        ),
    ],
)
def test_rail_nodes_are_the_per_bay_definition(start_m, sections):
    scenario = {
        "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
        "track": "zhai-2004",
        "track_start_m": start_m,
        "track_length_m": 150,
        "sections": sections,
        "speed_kmh": 50,
        "duration_s": 0.2,
        "time_step_s": 2e-4,
    }
    res = resolve(parse_scenario(scenario))
    regions = list(res.regions)
    sleepers = sleeper_positions(150, regions)
    nodes, sleeper_node = rail_nodes(150, sleepers, regions)
    ref_nodes, ref_sleeper_node = _reference(150, sleepers, regions)
    assert np.array_equal(nodes, ref_nodes)
    assert np.array_equal(sleeper_node, ref_sleeper_node)
    assert np.array_equal(nodes[sleeper_node], sleepers)
