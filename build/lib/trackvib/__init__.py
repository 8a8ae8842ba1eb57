"""trackvib: train-track vibration simulator for maintenance engineers."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = [
    "ScenarioError",
    "SolverError",
    "__version__",
    "check_scenario",
    "load_scenario",
    "simulate",
]

if TYPE_CHECKING:
    from .solver import ScenarioError, SolverError, check_scenario, load_scenario, simulate


def __getattr__(name: str) -> Any:
    """The solver's names, imported on first use (the CLI and service start without it)."""
    if name in __all__ and name != "__version__":
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module 'trackvib' has no attribute {name!r}")
