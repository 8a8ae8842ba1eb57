"""Resolving a scenario, in four stages, each a function of the previous stage's output:

1. parse (``scenario.parse_scenario``): data (dict, JSON text, path) -> ``Scenario``;
2. merge presets (``merge.merge_presets``): ``Scenario`` -> ``Merged``;
3. validate (``resolve.validate``): ``Merged`` -> ``Validated``;
4. resolve (``resolve.resolve_model``): ``Validated`` -> ``Resolved``.

``resolve.resolve`` is stages 2 to 4; ``check_scenario`` all four."""

from __future__ import annotations

from .resolve import resolve
from .scenario import Scenario, parse_scenario


def check_scenario(data) -> Scenario:
    """Parse and fully check a scenario (dict, JSON text, path or Scenario); raise
    ScenarioError with every problem. Returns the scenario as given (automatic values not
    filled in); ``resolve`` gives the model inputs."""
    scenario = parse_scenario(data)
    resolve(scenario)
    return scenario
