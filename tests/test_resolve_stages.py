"""Resolving runs in stages (issue 20 item 5): parse -> merge presets -> validate -> resolve,
each a function of the previous stage's output; ``resolve.py`` imports only types from
``scenario.py`` and holds no function over 80 lines."""

from __future__ import annotations

import ast
import inspect
import typing
from pathlib import Path

import numpy as np
import pytest

from trackvib import ScenarioError, check_scenario
from trackvib.solver import merge, resolve, scenario, stages
from trackvib.solver.merge import Merged, merge_presets
from trackvib.solver.presets import track_preset, vehicle_preset
from trackvib.solver.resolve import Resolved, Validated, resolve_model, validate
from trackvib.solver.scenario import Scenario, parse_scenario

RESOLVE_PY = Path(resolve.__file__)
MAX_LINES = 80
REQUIRED = "required (not given and no preset supplies it)"

SCENARIO = {
    "vehicle": {"type": "consist", "cars": ["manchester-coach", {"preset": "cc2600"}]},
    "track": {"preset": "zhai-2004", "pad": {"stiffness_N_per_m": 1.5e8}},
    "sections": [
        {"id": "b", "start_m": 60.0, "end_m": 70.0, "track": {"sleeper": {"mass_kg": 200.0}}},
        {"id": "a", "start_m": 40.0, "end_m": 50.0},
    ],
    "speed_kmh": 80.0,
}


def _scenario_imports(tree: ast.Module) -> list[tuple[str, int]]:
    """(name, line) of every name resolve.py takes from scenario.py, and the module itself
    when imported whole (then any of its functions could be called)."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if (node.level == 1 and mod == "scenario") or mod == "trackvib.solver.scenario":
                out += [(a.name, node.lineno) for a in node.names]
            elif (node.level == 1 and mod == "") or mod == "trackvib.solver":
                out += [("<module>", node.lineno) for a in node.names if a.name == "scenario"]
        elif isinstance(node, ast.Import):
            out += [
                ("<module>", node.lineno)
                for a in node.names
                if a.name == "trackvib.solver.scenario"
            ]
    return out


def _is_type(obj: object) -> bool:
    """A class, or a typing alias such as ``Annotated[Union[...], ...]``."""
    return isinstance(obj, type) or typing.get_origin(obj) is not None


def test_resolve_imports_only_types_from_scenario():
    names = _scenario_imports(ast.parse(RESOLVE_PY.read_text()))
    assert names, "resolve.py takes its types from scenario.py"
    bad = [(n, line) for n, line in names if n == "<module>" or not _is_type(getattr(scenario, n))]
    assert not bad, f"resolve.py imports these non-types from scenario.py: {bad}"


def test_the_type_check_tells_a_function_from_a_type():
    """The rule above could fail: scenario.py's functions are not types, its models are."""
    assert not _is_type(scenario.parse_scenario) and not _is_type(scenario.scenario_to_dict)
    assert _is_type(scenario.Scenario) and _is_type(scenario.VehicleSpec)


def test_no_function_in_resolve_is_over_80_lines():
    tree = ast.parse(RESOLVE_PY.read_text())
    long = [
        (n.name, n.end_lineno - n.lineno + 1)
        for n in ast.walk(tree)
        if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)
        and n.end_lineno - n.lineno + 1 > MAX_LINES
    ]
    assert not long, f"functions over {MAX_LINES} lines in resolve.py: {long}"


@pytest.mark.parametrize(
    ("stage", "takes", "gives"),
    [
        (merge_presets, Scenario, Merged),
        (validate, Merged, Validated),
        (resolve_model, Validated, Resolved),
        (resolve.resolve, Scenario, Resolved),
    ],
)
def test_each_stage_takes_the_previous_stages_output(stage, takes, gives):
    params = list(inspect.signature(stage).parameters)
    hints = typing.get_type_hints(stage, vars(inspect.getmodule(stage)))
    assert len(params) == 1
    assert hints[params[0]] is takes and hints["return"] is gives


def _given(level: merge.TrackLevel) -> dict:
    """The groups of a level's given fields that hold any."""
    return {group: fields for group, fields in level.given.items() if fields}


def test_merge_presets_merges_every_level_onto_its_preset():
    m = merge_presets(parse_scenario(SCENARIO))
    want = track_preset("zhai-2004")
    want["pad"]["stiffness_N_per_m"] = 1.5e8
    assert m.track.track.merged == want
    assert m.track.from_preset
    assert _given(m.track.track) == {"pad": {"stiffness_N_per_m": 1.5e8}}
    # sections in the order given: the first overrides the sleeper mass, the second nothing
    assert m.track.sections[0].merged["sleeper"]["mass_kg"] == 200.0
    assert m.track.sections[0].merged["pad"]["stiffness_N_per_m"] == 1.5e8
    assert m.track.sections[1].merged == want and _given(m.track.sections[1]) == {}
    assert m.cars == (vehicle_preset("manchester-coach"), vehicle_preset("cc2600"))


def test_the_stages_compose_to_resolve():
    data = SCENARIO
    parsed = parse_scenario(data)
    v = validate(merge_presets(parsed))
    assert [idx for idx, _ in v.sections] == [1, 0]  # sorted by chainage
    assert v.base.pad_stiffness_N_per_m == 1.5e8
    assert [r.props.sleeper_mass_kg for r in v.section_regions] == [
        v.base.sleeper_mass_kg,
        200.0,
    ]
    staged = resolve_model(v)
    direct = resolve.resolve(parse_scenario(data))
    assert staged.scenario == direct.scenario
    assert staged.scenario.duration_s is not None and staged.scenario.track_length_m is not None
    assert staged.regions == direct.regions and staged.sections == direct.sections
    assert [s.id for s in staged.sections] == ["a", "b"]
    for name in ("start_position_m", "n_steps", "time_step_s", "output_every", "warnings"):
        assert getattr(staged, name) == getattr(direct, name)
    assert np.array_equal(staged.vehicle.mass, direct.vehicle.mass)
    assert np.array_equal(staged.wheel_positions_m(), direct.wheel_positions_m())
    assert check_scenario(data) == parsed and stages.check_scenario is check_scenario


def test_validate_refuses_what_the_merged_parameters_lack():
    """A track with no preset and no ballast figures fails in validate, naming the field."""
    bare = {**SCENARIO, "track": {"rail": {"E_Pa": 2.1e11}}}
    m = merge_presets(parse_scenario(bare))  # merging checks nothing
    assert _given(m.track.track) == {"rail": {"E_Pa": 2.1e11}} and not m.track.from_preset
    assert m.track.track.merged == m.track.track.given
    with pytest.raises(ScenarioError) as info:
        validate(m)
    want = {"loc": ["track", "ballast", "depth_m"], "msg": REQUIRED}
    assert want in info.value.errors


def test_resolve_model_refuses_a_section_off_the_track():
    """Placing is stage 4's: a section beyond the given track passes validate, not resolve."""
    data = {**SCENARIO, "track_length_m": 65.0, "duration_s": 0.5}
    v = validate(merge_presets(parse_scenario(data)))
    with pytest.raises(ScenarioError) as info:
        resolve_model(v)
    locs = [e["loc"] for e in info.value.errors]
    assert ["sections", 0, "end_m"] in locs


def test_merge_module_takes_no_function_from_resolve():
    """Merging comes before resolving: merge.py does not import resolve.py."""
    tree = ast.parse(Path(merge.__file__).read_text())
    mods = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
    assert "resolve" not in mods and "trackvib.solver.resolve" not in mods


def test_a_time_step_that_divides_the_duration_is_kept_to_the_last_bit():
    """A duration that is a whole number of the automatic (or given) step keeps that step
    exactly, although ``duration / n_steps`` differs from it in the last bit for some such
    durations (whole milliseconds, as a study's windows last); otherwise the step is
    shortened to divide the duration."""
    base = {"vehicle": "manchester-coach", "track": "zhai-2004", "speed_kmh": 120.0}
    base["track_length_m"] = 400.0  # room for the 8 s run below
    auto = resolve.resolve(parse_scenario({**base, "duration_s": 0.1})).time_step_s
    for given, step in ((None, auto), (2e-4, 2e-4)):
        ms = (m * 1e-3 for m in range(1, 20000))
        duration = next(d for d in ms if d / round(d / step) != step)  # the last bit differs
        extra = {} if given is None else {"time_step_s": given}
        res = resolve.resolve(parse_scenario({**base, **extra, "duration_s": duration}))
        assert res.n_steps == round(duration / step) and res.time_step_s == step
    odd = resolve.resolve(parse_scenario({**base, "duration_s": 0.1 + auto / 3}))
    assert odd.time_step_s < auto
    assert odd.n_steps * odd.time_step_s == pytest.approx(0.1 + auto / 3)
