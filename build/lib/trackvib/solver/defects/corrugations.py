"""Corrugation: a sinusoidal rail profile over a stretch of rail."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import numpy.typing as npt
from pydantic import Field, model_validator

from ..fields import NonNegative, Positive, Strict
from .base import (
    DefectKind,
    FloatArray,
    check_stretch,
    finite,
    non_negative,
    positive,
    stretch_extent,
)


class Corrugation(Strict):
    """Sinusoidal rail corrugation over a stretch of rail."""

    type: Literal["corrugation"]
    start_m: NonNegative = Field(
        title="Start", description="start of the corrugated stretch (chainage), m"
    )
    end_m: Positive = Field(title="End", description="end of the corrugated stretch (chainage), m")
    wavelength_m: Positive = Field(title="Wavelength", description="corrugation wavelength, m")
    amplitude_mm: Positive = Field(
        title="Amplitude", description="amplitude (half the peak-to-peak height), mm"
    )

    @model_validator(mode="after")
    def _order(self):
        if not self.end_m > self.start_m:
            raise ValueError("end_m must be greater than start_m")
        return self


def corrugation(
    x_m: npt.ArrayLike,
    start_m: float,
    end_m: float,
    wavelength_m: float,
    amplitude_m: float,
    taper_m: float | None = None,
) -> FloatArray:
    """Corrugation [m]: ``A sin(2 pi (x - start) / lambda)`` on ``[start_m, end_m]``, else 0.

    ``amplitude_m`` [m] is half the peak-to-peak height. A raised-cosine taper of length
    ``taper_m`` [m] at each end (default one wavelength, at most half the stretch) brings the
    profile and its slope smoothly to zero, so it adds no step. ``taper_m=0`` gives a
    hard-edged sinusoid and then needs a whole number of half wavelengths in the stretch.
    """
    x = np.asarray(x_m, dtype=float)
    start = finite("start_m", start_m)
    end = finite("end_m", end_m)
    if end <= start:
        raise ValueError(
            f"corrugation end_m ({end_m!r}) must be greater than start_m ({start_m!r})"
        )
    wavelength = positive("wavelength_m", wavelength_m)
    amplitude = non_negative("amplitude_m", amplitude_m)
    span = end - start
    taper = wavelength if taper_m is None else non_negative("taper_m", taper_m)
    taper = min(taper, 0.5 * span)
    if taper == 0:
        half_waves = 2.0 * span / wavelength
        if abs(half_waves - round(half_waves)) > 1e-6 * max(1.0, half_waves):
            raise ValueError(
                "an untapered corrugation (taper_m=0) needs a whole number of half "
                f"wavelengths in end_m - start_m; got {span:g} m for wavelength {wavelength:g} m"
            )
    inside = (x >= start) & (x <= end)
    if taper > 0:
        d = np.clip(np.minimum(x - start, end - x) / taper, 0.0, 1.0)
        window = 0.5 * (1.0 - np.cos(math.pi * d))
    else:
        window = np.ones_like(x)
    z = amplitude * np.sin(2.0 * math.pi * (x - start) / wavelength) * window
    return np.where(inside, z, 0.0)


KIND = DefectKind(
    model=Corrugation,
    label="Corrugation",
    check=check_stretch,
    rail_profile=lambda d, grid: corrugation(
        grid, d.start_m, d.end_m, d.wavelength_m, d.amplitude_mm / 1e3
    ),
    rail_grid_step_m=lambda d: d.wavelength_m / 24,
    time_step_length=lambda d: (d.wavelength_m, "corrugation wavelength"),
    extent_m=stretch_extent,
)
