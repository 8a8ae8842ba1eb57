"""Every track override takes effect or is refused naming the field (issue 18, item 7).

The sweep runs over every track preset (``list_presets()``) and every numeric leaf of the
track model (``TrackOverrides``, nested groups and the items of tuple fields, read from the
pydantic model): the changed value is given once as a track override and once as a section
override. Either the assembled track (mesh, M, C, K, self-weight, pressure areas) differs
from the one without the override, or the scenario is refused with a ScenarioError whose loc
names the field.
"""

from __future__ import annotations

import functools
import math
import types
import typing
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from pydantic import BaseModel, ValidationError

from trackvib import ScenarioError
from trackvib.solver.presets import list_presets
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import TrackOverrides, parse_scenario
from trackvib.solver.track import assemble_track

PRESETS = list_presets()["tracks"]
# Plausible values of the fields no preset gives (assumed, as in test_track_parameters.py);
# test_every_leaf_has_a_value fails when a new field has neither.
PLAUSIBLE = {("ballast", "density_kg_per_m3"): 1900.0, ("ballast", "elastic_modulus_Pa"): 1.1e8}
TRACK_LENGTH_M = 12.0  # 20 sleepers: enough for a section with its own seats and bays
SECTION = (3.0, 9.0)


def _strip(ann: Any) -> Any:
    """The type inside Optional[...] / Annotated[...]."""
    while True:
        origin = typing.get_origin(ann)
        if origin is typing.Annotated:
            ann = typing.get_args(ann)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(ann) if a is not type(None)]
            if len(args) != 1:
                return ann
            ann = args[0]
        else:
            return ann


def numeric_leaves(model: type[BaseModel], prefix: tuple = ()) -> Iterator[tuple]:
    """Paths of every numeric leaf of a pydantic model: (group, field) or (group, field, i)."""
    for name, field in model.model_fields.items():
        ann = _strip(field.annotation)
        path = (*prefix, name)
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            yield from numeric_leaves(ann, path)
        elif typing.get_origin(ann) is tuple:
            for i, item in enumerate(typing.get_args(ann)):
                if _strip(item) in (int, float):
                    yield (*path, i)
        elif ann in (int, float):
            yield path


LEAVES = list(numeric_leaves(TrackOverrides))


def _get(d: dict, path: tuple) -> Any:
    for p in path:
        if isinstance(d, dict):
            d = d.get(p)
        elif isinstance(d, list | tuple) and isinstance(p, int):
            d = d[p]
        else:
            return None
    return d


def _override(preset: str, path: tuple, value: float) -> dict:
    """The override dict setting ``path`` to ``value`` (a tuple item keeps the other item)."""
    group, name = path[0], path[1]
    if len(path) == 3:
        items = list(_get(PRESETS[preset]["parameters"], (group, name)))
        items[path[2]] = value
        value = items
    return {group: {name: value}}


def changed_value(preset: str, path: tuple) -> float:
    """The preset's value changed by a quarter (or one, for an integer), else a value another
    preset gives, else PLAUSIBLE's: the first of these the model accepts."""
    own = _get(PRESETS[preset]["parameters"], path)
    others = [_get(p["parameters"], path) for p in PRESETS.values()]
    others = [v for v in others if v not in (None, 0, own)]
    if isinstance(own, int) and not isinstance(own, bool):
        candidates = [own + 1, own - 1]
    elif own:
        candidates = [own * 1.25, own * 0.8]
    else:
        candidates = [*others, PLAUSIBLE.get(path[:2])]
    for v in candidates:
        if v is None:
            continue
        try:
            TrackOverrides.model_validate(_override(preset, path, v))
        except ValidationError:
            continue
        return v
    raise AssertionError(f"no acceptable value for {path} on {preset}")


def _scenario(track: Any, section_track: dict | None = None) -> dict:
    sc = {
        "vehicle": {"type": "moving_load", "loads_kN": [100.0]},
        "track": track,
        "track_length_m": TRACK_LENGTH_M,
        "speed_kmh": 0.0,
        "duration_s": 0.01,
    }
    if section_track is not None:
        sc["sections"] = [
            {"id": "S", "start_m": SECTION[0], "end_m": SECTION[1], "track": section_track}
        ]
    return sc


def assembled(scenario: dict) -> dict[str, np.ndarray]:
    """The assembled track of a scenario as arrays (mesh, matrices, self-weight, areas)."""
    res = resolve(parse_scenario(scenario))
    tr = assemble_track(res.track_length_m, list(res.regions), gravity=True)
    out = {
        "node_x_m": tr.node_x_m,
        "sleeper_x_m": tr.sleeper_x_m,
        "gravity_N": tr.gravity_N,
        "bearing_area_m2": tr.bearing_area_m2,
        "subgrade_area_m2": tr.subgrade_area_m2,
    }
    for name in ("mass", "damping", "stiffness"):
        out[name] = getattr(tr, name).toarray()
    return out


def differs(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> list[str]:
    """Names of the arrays that differ (shape or values beyond round-off)."""
    return [
        k for k in a if a[k].shape != b[k].shape or not np.allclose(a[k], b[k], rtol=1e-9, atol=0.0)
    ]


@functools.cache
def _assembled_preset(preset: str, with_section: bool) -> dict[str, np.ndarray]:
    return assembled(_scenario(preset, {} if with_section else None))


def _effect_or_refusal(base: dict[str, np.ndarray], changed: dict, loc: list) -> str:
    """'changed' or 'refused'; fails when the override was accepted without an effect."""
    try:
        after = assembled(changed)
    except ScenarioError as err:
        locs = [e["loc"] for e in err.errors]
        assert loc in locs, f"refused, but not naming {loc}: {err.errors}"
        return "refused"
    assert differs(base, after), f"override {loc} accepted without any effect"
    return "changed"


def test_every_leaf_has_a_value():
    assert len(LEAVES) >= 25  # the sweep really reads the nested model
    assert ("rail", "damping_frequencies_Hz", 1) in LEAVES
    for preset in PRESETS:
        for path in LEAVES:
            changed_value(preset, path)


@pytest.mark.parametrize("path", LEAVES, ids=lambda p: ".".join(map(str, p)))
@pytest.mark.parametrize("preset", list(PRESETS))
def test_track_override_changes_the_model_or_is_refused(preset, path):
    over = _override(preset, path, changed_value(preset, path))
    _effect_or_refusal(
        _assembled_preset(preset, False),
        _scenario({"preset": preset, **over}),
        ["track", *path[:2]],
    )


@pytest.mark.parametrize("path", LEAVES, ids=lambda p: ".".join(map(str, p)))
@pytest.mark.parametrize("preset", list(PRESETS))
def test_section_override_changes_the_model_or_is_refused(preset, path):
    over = _override(preset, path, changed_value(preset, path))
    _effect_or_refusal(
        _assembled_preset(preset, True),
        _scenario(preset, over),
        ["sections", 0, "track", *path[:2]],
    )


def test_subgrade_stiffness_on_a_rigid_subgrade_is_refused_with_the_way_out():
    """The issue's case: uic60-b90 stands on rigid ground; a subgrade stiffness has no effect."""
    with pytest.raises(ScenarioError) as info:
        resolve(
            parse_scenario(
                _scenario({"preset": "uic60-b90", "subgrade": {"stiffness_N_per_m": 5e7}})
            )
        )
    (err,) = [
        e for e in info.value.errors if e["loc"] == ["track", "subgrade", "stiffness_N_per_m"]
    ]
    assert '"rigid": false' in err["msg"] and "no effect" in err["msg"]


def test_the_way_out_takes_effect():
    """With ``"rigid": false`` (and the ballast mass and subgrade damping the flexible model
    needs) the same subgrade stiffness is in the model: the seat's static stiffness is the
    pad, ballast and subgrade springs in series."""
    track = {
        "preset": "uic60-b90",
        "ballast": {"mass_kg": 300.0},
        "subgrade": {"rigid": False, "stiffness_N_per_m": 5e7, "damping_Ns_per_m": 3e4},
    }
    res = resolve(parse_scenario(_scenario(track)))
    p = res.regions[0].props
    expected = 1.0 / (1.0 / 2.0e8 + 1.0 / 4.0e7 + 1.0 / 5e7)
    assert p.support_stiffness_N_per_m == pytest.approx(expected, rel=1e-12)
    tr = assemble_track(res.track_length_m, list(res.regions))
    assert np.all(tr.subgrade_k == 5e7) and np.all(tr.ballast_dof >= 0)


@pytest.mark.parametrize(
    ("track", "loc", "words"),
    [
        # a derivation input given with the value it derives: one of them would be ignored
        (
            {"preset": "zhai-2004", "ballast": {"mass_kg": 500.0, "density_kg_per_m3": 1900.0}},
            ["track", "ballast", "density_kg_per_m3"],
            "mass_kg",
        ),
        (
            {
                "preset": "zhai-2004",
                "subgrade": {"stiffness_N_per_m": 8e7, "modulus_Pa_per_m": 9e7},
            },
            ["track", "subgrade", "modulus_Pa_per_m"],
            "stiffness_N_per_m",
        ),
        # Timoshenko-only figures on an Euler-Bernoulli rail
        (
            {"preset": "zhai-2004", "rail": {"shear_coefficient": 0.5}},
            ["track", "rail", "shear_coefficient"],
            '"beam": "timoshenko"',
        ),
    ],
)
def test_ignored_combinations_are_refused_naming_the_field(track, loc, words):
    with pytest.raises(ScenarioError) as info:
        resolve(parse_scenario(_scenario(track)))
    hits = [e for e in info.value.errors if e["loc"] == loc]
    assert hits, info.value.errors
    assert words in hits[0]["msg"]


def test_a_derivation_input_replaces_the_presets_value():
    """A density given on a preset that states a ballast mass derives the mass (eq. 17):
    the explicit input wins over the preset's value, as every explicit field does."""
    plain = resolve(parse_scenario(_scenario("zhai-2004"))).regions[0].props
    dens = (
        resolve(
            parse_scenario(
                _scenario({"preset": "zhai-2004", "ballast": {"density_kg_per_m3": 1900.0}})
            )
        )
        .regions[0]
        .props
    )
    h, t = 0.45, math.tan(math.radians(35.0))
    le, lb = 0.95, 0.275
    mass = 1900.0 * h * (le * lb + (le + lb) * h * t + 4 / 3 * h * h * t * t)
    assert plain.ballast_mass_kg == 531.4
    assert dens.ballast_mass_kg == pytest.approx(mass, rel=1e-12)


def test_rail_damping_frequencies_without_damping_are_refused():
    track = {
        "preset": "zhai-2004",
        "rail": {"damping_ratio": 0.0, "damping_frequencies_Hz": [5, 50]},
    }
    with pytest.raises(ScenarioError) as info:
        resolve(parse_scenario(_scenario(track)))
    assert [e["loc"] for e in info.value.errors] == [["track", "rail", "damping_frequencies_Hz"]]


def test_a_track_given_in_full_warns_of_the_figures_without_effect():
    """A track without a preset (e.g. a copy of a preset's figures, as the physics tests'
    undamped tracks are) is not refused for the figures it cannot use, since refusing would
    break such scenarios: the run names each one in its warnings instead."""
    full = list_presets()["tracks"]["seed-ballasted"]["parameters"]
    res = resolve(parse_scenario(_scenario(full)))
    named = {w.split(" ")[0] for w in res.warnings if "has no effect" in w}
    # Euler-Bernoulli rail: no shear figures, no area; the subgrade stiffness is given, so
    # the K30 modulus beside it only documents eq. 21
    assert named == {
        "track.rail.shear_modulus_Pa",
        "track.rail.shear_coefficient",
        "track.rail.area_m2",
        "track.subgrade.modulus_Pa_per_m",
    }
    assert (
        res.regions[0].props
        == resolve(parse_scenario(_scenario("seed-ballasted"))).regions[0].props
    )
