"""trackvib's numerical core: the coupled vehicle-track model (no web, no database)."""

from pathlib import Path

from .cost import CostEstimate, estimate_cost
from .errors import ScenarioError, SolverError
from .jit_cache import clear_if_stale
from .presets import list_presets
from .resolve import Resolved
from .scenario import Scenario, load_scenario, parse_scenario, scenario_to_dict
from .simulate import SimulationResult, flatten_histories, simulate
from .stages import check_scenario

__all__ = [
    "CostEstimate",
    "Resolved",
    "Scenario",
    "ScenarioError",
    "SimulationResult",
    "SolverError",
    "check_scenario",
    "estimate_cost",
    "flatten_histories",
    "list_presets",
    "load_scenario",
    "parse_scenario",
    "scenario_to_dict",
    "simulate",
]

# before any kernel is compiled or loaded from numba's cache: numba reads a kernel's cache at
# its first call, not at import (``jit_cache``)
clear_if_stale(Path(__file__).parent)
