"""Run a resolved scenario: assemble once, find the initial state, integrate in chunks.

The work lives in one module per concept: ``model`` (track and wheel path), ``statics``
(static track solutions), ``start`` (the state at t = 0), ``compliance`` (inverse columns of
the effective matrix), ``integration`` (Newmark constants, kernel inputs, the run loop) and
``kernel`` (the compiled steps). This module keeps the names its users import.
"""

from __future__ import annotations

from .compliance import COLUMN_CUTOFF, inverse_columns
from .excitation import Excitation
from .integration import RawRun, kernel_inputs, newmark_constants, run, setup_share
from .kernel import State
from .model import Model, build_model
from .start import initial_state
from .statics import static_track

__all__ = [
    "COLUMN_CUTOFF",
    "Excitation",
    "Model",
    "RawRun",
    "State",
    "build_model",
    "initial_state",
    "inverse_columns",
    "kernel_inputs",
    "newmark_constants",
    "run",
    "setup_share",
    "static_track",
]
