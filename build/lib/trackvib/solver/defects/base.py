"""What every defect module provides (a ``DefectKind``) and the small helpers they share.

A defect module holds one defect type: its pydantic model (the scenario's JSON), its check
against the resolved model, and what it does to the run: a rail profile, a wheel profile, or a
track change (voided sleepers, support-stiffness factors per sleeper). Every profile is in
metres and positive where the running surface is lower than nominal, so each adds to the
wheel-rail gap like a rail dip of the same size.
"""

from __future__ import annotations

import inspect
import itertools
import math
import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from pydantic import BaseModel

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class TrackContext:
    """What a defect check needs from the resolved model: the rail runs from chainage
    ``x0_m`` to ``x1_m``; sleepers are numbered 1..n_sleepers; ``vehicle`` is the
    VehicleModel (``kind``, ``n_wheels``, ``wheel_radius_m`` per wheel)."""

    x0_m: float
    x1_m: float
    n_sleepers: int
    vehicle: Any


@dataclass(frozen=True)
class DefectKind:
    """One defect type and its hooks (each optional except ``check``).

    * ``check(d, ctx, loc, errors)``: add ``errors.add(loc + [...], msg)`` for positions off the
      track, wheels or sleepers that do not exist.
    * ``rail_profile(d, grid_m) -> z_m``: added to the rail profile (same rail under every wheel);
      ``rail_grid_step_m(d)``: the finest grid step [m] that profile needs.
    * ``time_step_length(d) -> (length_m, what)``: a length the time step must resolve
      (20 steps across it; a warning, not an error).
    * ``wheel_profile(d, x_wheels_m, vehicle) -> (wheel index, z_m per step, report)``: a
      profile carried by one wheel (``x_wheels_m``: (steps + 1, wheels) positions).
    * ``sleeper_void(d, sleepers_x_m) -> (sleeper index, gap_m, report)``: a voided sleeper.
    * ``support_factor(d, sleepers_x_m) -> factor per sleeper``: multiplies the ballast and
      subgrade stiffness.
    * ``extent_m(report) -> (from_m, to_m)``: the stretch of track the defect lies on;
      ``reached(report, x_wheels_m, tol_m) -> bool`` instead for a defect carried by a wheel.
    * ``drawing(d, report, track) -> dict``: what the result page draws (see
      ``defects.drawing_for``); without it the registry derives it from the hooks above.

    Rail and support defects are reported as their model's ``model_dump()``.
    """

    model: type[BaseModel]
    label: str
    check: Callable[..., None]
    rail_profile: Callable[..., FloatArray] | None = None
    rail_grid_step_m: Callable[..., float] | None = None
    time_step_length: Callable[..., tuple[float, str]] | None = None
    wheel_profile: Callable[..., tuple[int, FloatArray, dict]] | None = None
    sleeper_void: Callable[..., tuple[int, float, dict]] | None = None
    support_factor: Callable[..., FloatArray] | None = None
    extent_m: Callable[[dict], tuple[float, float] | None] | None = None
    reached: Callable[..., bool] | None = None
    drawing: Callable[..., dict] | None = None

    @property
    def type(self) -> str:
        """The JSON ``type`` tag (the model's ``type: Literal[...]`` field)."""
        return typing.get_args(self.model.model_fields["type"].annotation)[0]

    @property
    def description(self) -> str:
        return inspect.cleandoc(self.model.__doc__ or "")


@dataclass(frozen=True)
class DrawTrack:
    """What a drawing needs of the track: chainage ``x0_m`` to ``x1_m``, the sleepers' chainage
    ``sleepers_x_m`` [m]."""

    x0_m: float
    x1_m: float
    sleepers_x_m: FloatArray


def decimate(x: np.ndarray, z: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """At most ~n points, keeping each bucket's largest and smallest z so dips survive."""
    if x.size <= n:
        return x, z
    edges = np.linspace(0, x.size, n // 2 + 1).astype(int)
    keep = []
    for a, b in itertools.pairwise(edges):
        seg = z[a:b]
        keep.extend(sorted({a + int(np.argmin(seg)), a + int(np.argmax(seg))}))
    idx = np.array(keep)
    return x[idx], z[idx]


def check_stretch(d, ctx, loc, errors) -> None:
    """``start_m`` and ``end_m`` of a stretch defect inside the track (also soft spots)."""
    x0, x1 = ctx.x0_m, ctx.x1_m
    if d.start_m < x0:
        errors.add([*loc, "start_m"], f"{d.start_m} m is before the track start ({x0:g} m)")
    if d.end_m > x1:
        errors.add([*loc, "end_m"], f"{d.end_m} m is outside the track (ends at {x1:g} m)")


def stretch_extent(report: dict) -> tuple[float, float]:
    return float(report["start_m"]), float(report["end_m"])


def finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return v


def positive(name: str, value: float) -> float:
    v = finite(name, value)
    if v <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return v


def non_negative(name: str, value: float) -> float:
    v = finite(name, value)
    if v < 0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return v
