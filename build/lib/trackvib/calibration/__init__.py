"""Calibration of the track model to measurements along a line (solver level: no web, no
database, no queue). docs/calibration.md describes the models, the smoothing and sources."""

from .acceleration import AccelerationFit, calibrate_acceleration
from .deflection import (
    DEFAULT_SMOOTHING,
    DeflectionFit,
    calibrate_deflection,
    grid_edges,
    section_edges,
)
from .parameters import KINDS, PARAMETERS, choose
from .track import line_regions

__all__ = [
    "DEFAULT_SMOOTHING",
    "KINDS",
    "PARAMETERS",
    "AccelerationFit",
    "DeflectionFit",
    "calibrate_acceleration",
    "calibrate_deflection",
    "choose",
    "grid_edges",
    "line_regions",
    "section_edges",
]
