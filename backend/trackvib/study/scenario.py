"""The solver scenario of one window x run: the model stretch, the line's track and sections
clipped to it, the vehicle and speed, and the rail profile at its true chainage."""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import numpy as np

from .windows import Margins, Window, margins_for

TOL_M = 1e-6  # pieces shorter than this are dropped, m (as solver/coverage.py's TOL_M)

# What a window meets where its model reaches beyond the recording (docs/study.md, "Outside
# the recording"): "flat" = zero at the model end, a raised-cosine taper to the recording's
# edge value; "mirrored" = the recording reflected about its edge sample. One list, served to
# the API (the study request's ``run_in_profile``).
RUN_IN_PROFILES = ("flat", "mirrored")
DEFAULT_RUN_IN_PROFILE = "flat"
# How a page and the report name each (served with the names by GET /presets)
RUN_IN_PROFILE_LABELS = {"flat": "flat taper", "mirrored": "mirrored recording"}
# Sample spacing of the flat taper, m (chosen, assumed): the solver interpolates linearly; over
# a taper of L metres the chord error is below edge * (pi / L)^2 * h^2 / 16, under 1e-4 of the
# edge value for L >= 10 m.
TAPER_SPACING_M = 0.25


# A window's run lasts a whole number of these (rounded up: the leading wheel runs at most
# 1 ms further, into the boundary margin ahead): every automatic time step, a plain value of
# at most 2.5e-4 s (1, 2, 2.5 or 5 times a power of ten), divides it, so the windows of a run
# get the same step, not each one shortened to divide its own duration, and the same
# effective matrices: their segments share factors (solver/share.py). Chosen.
DURATION_GRID_S = 1e-3


def _whole_grid_steps(duration_s: float) -> float:
    """``duration_s`` rounded up to a whole number of DURATION_GRID_S, s."""
    return math.ceil(duration_s / DURATION_GRID_S * (1 - 1e-12)) * DURATION_GRID_S


@dataclass(frozen=True)
class RecordedProfile:
    """A recorded longitudinal level along the line: chainage (m, increasing) and level (mm,
    positive = dip, as the solver's measured profiles).

    ``run_in_profile`` says what a model stretch meets beyond the recording's ends: None (the
    recording must cover it), ``"flat"`` or ``"mirrored"`` (RUN_IN_PROFILES)."""

    chainage_m: np.ndarray
    level_mm: np.ndarray
    run_in_profile: str | None = None

    def __post_init__(self) -> None:
        x = np.asarray(self.chainage_m, dtype=float)
        z = np.asarray(self.level_mm, dtype=float)
        if x.ndim != 1 or x.shape != z.shape or x.size < 2:
            raise ValueError("a recorded profile needs two equal 1-D arrays of 2 or more samples")
        if not np.all(np.diff(x) > 0):
            raise ValueError("a recorded profile's chainages must be strictly increasing")
        if self.run_in_profile is not None and self.run_in_profile not in RUN_IN_PROFILES:
            raise ValueError(
                f"run_in_profile must be one of {', '.join(RUN_IN_PROFILES)}, "
                f"got {self.run_in_profile!r}"
            )
        object.__setattr__(self, "chainage_m", x)
        object.__setattr__(self, "level_mm", z)

    @property
    def start_m(self) -> float:
        return float(self.chainage_m[0])

    @property
    def end_m(self) -> float:
        return float(self.chainage_m[-1])

    def covers(self, from_m: float, to_m: float) -> bool:
        """Whether measured geometry exists over all of [from_m, to_m]."""
        return self.start_m <= from_m + TOL_M and self.end_m >= to_m - TOL_M

    def unmeasured(self, from_m: float, to_m: float) -> list[tuple[float, float]]:
        """The parts of [from_m, to_m] beyond the recording's ends, m (at most two)."""
        out = []
        if from_m < self.start_m - 1e-9:
            out.append((from_m, min(self.start_m, to_m)))
        if to_m > self.end_m + 1e-9:
            out.append((max(self.end_m, from_m), to_m))
        return out

    def cut(self, from_m: float, to_m: float) -> list[list[float]]:
        """The samples covering [from_m, to_m] (one sample beyond each end where there is one,
        so interpolation covers the ends), as the solver's ``profile`` pairs at their true
        chainage; beyond the recording's ends, the ``run_in_profile``'s samples. Raises
        ValueError if the recording does not cover the stretch and no run_in_profile is set."""
        x, z = self.chainage_m, self.level_mm
        if not self.covers(from_m, to_m) and self.run_in_profile is None:
            raise ValueError(
                f"the window models {from_m:g} to {to_m:g} m but the recording covers only "
                f"{x[0]:g} to {x[-1]:g} m"
            )
        i0 = max(0, int(np.searchsorted(x, from_m, side="right")) - 1)
        i1 = min(x.size, int(np.searchsorted(x, to_m, side="left")) + 1)
        xs, zs = [x[i0:i1]], [z[i0:i1]]
        if from_m < x[0] - 1e-9:
            d, v = self._outside(x[0] - from_m, front=True)
            xs.insert(0, x[0] - d[::-1])
            zs.insert(0, v[::-1])
        if to_m > x[-1] + 1e-9:
            d, v = self._outside(to_m - x[-1], front=False)
            xs.append(x[-1] + d)
            zs.append(v)
        return np.column_stack([np.concatenate(xs), np.concatenate(zs)]).tolist()

    def _outside(self, length_m: float, front: bool) -> tuple[np.ndarray, np.ndarray]:
        """Samples beyond one end of the recording: distances d from its edge sample (0 < d,
        increasing, the last at or beyond ``length_m``) and their levels, mm."""
        x, z = self.chainage_m, self.level_mm
        if not front:  # the far end seen from its edge: distances into the recording
            x, z = x[-1] - x[::-1], z[::-1]
        else:
            x = x - x[0]
        if self.run_in_profile == "flat":
            # zero at length_m (the model end), the edge value at d = 0, a raised cosine
            # between: continuous in value at the edge, in value and slope at the model end
            n = max(1, math.ceil(length_m / TAPER_SPACING_M - 1e-9))
            d = length_m * np.arange(1, n + 1) / n
            return d, z[0] * 0.5 * (1.0 + np.cos(np.pi * d / length_m))
        # mirrored: the even periodic extension (period 2 L), sample by sample, so the
        # reflected profile interpolates exactly as the recording does
        span = float(x[-1])
        reps = math.ceil(length_m / (2 * span)) + 1
        folds = [2 * k * span + s * x for k in range(reps) for s in (1.0, -1.0)]
        d = np.unique(np.round(np.concatenate(folds), 9))  # a fold's edge sample once
        d = d[d > 1e-9]
        d = d[: int(np.searchsorted(d, length_m - 1e-9)) + 1]
        t = np.mod(d, 2 * span)
        t = np.where(t > span, 2 * span - t, t)
        return d, np.interp(t, x, z)


def unmeasured_stretches(
    profile: RecordedProfile, windows: tuple[Window, ...] | list[Window]
) -> list[tuple[float, float]]:
    """The union of the windows' model stretches beyond the recording, m, merged and sorted:
    where a study met no measured geometry (its run-in and run-out only: window_scenario
    refuses an own stretch the recording does not cover)."""
    pieces = sorted(p for w in windows for p in profile.unmeasured(w.model_from_m, w.model_to_m))
    merged: list[tuple[float, float]] = []
    for a, b in pieces:
        if merged and a <= merged[-1][1] + 1e-9:
            merged[-1] = (merged[-1][0], max(merged[-1][1], b))
        else:
            merged.append((a, b))
    return merged


def _clip(sections: list[dict], lo: float, hi: float, assess: bool) -> list[dict]:
    out = []
    for sec in sections:
        a, b = max(float(sec["start_m"]), lo), min(float(sec["end_m"]), hi)
        if b - a > TOL_M:
            piece = {"id": sec["id"], "label": sec.get("label", ""), "start_m": a, "end_m": b}
            if sec.get("track"):
                piece["track"] = copy.deepcopy(sec["track"])
            if not assess:
                piece["assess"] = False
            out.append(piece)
    return out


def window_scenario(
    window: Window,
    *,
    track,
    sections: list[dict],
    vehicle,
    speed_kmh: float,
    irregularity: RecordedProfile | dict | None = None,
    extra: dict | None = None,
    margins: Margins | None = None,
) -> dict:
    """The scenario dict of one window x run.

    - ``track_start_m`` / ``track_length_m``: the window's model stretch;
    - ``sections``: the line's sections (dicts ``id``, ``label``, ``start_m``, ``end_m``,
      ``track``) clipped to the own stretch (assessed, id = the line section's id) and to the
      margins (``assess: false``: their properties only);
    - this run's own margins (``margins_for`` of its vehicle and speed; the window may have
      longer ones, from ``combined``): the leading wheel starts with the last wheel
      ``boundary_m`` from the rail start, and the run lasts until the last wheel is
      ``tail_m`` past the own stretch;
    - ``irregularity``: a RecordedProfile (cut to the model stretch at its true chainage; it
      must cover the own stretch, and its ``run_in_profile`` fills the margins beyond it), a
      random-irregularity spec (``{"spectrum", "seed", ...}``: passed on as it is; the solver
      evaluates the PSD components at the true chainage, so every window meets the same rail),
      or None (smooth rail);
    - ``extra``: further scenario keys (``time_step_s``, ``output_interval_s``, ``solver``...);
    - ``margins``: this run's ``margins_for`` when the caller has it (one per run, not one per
      window).
    """
    if not speed_kmh > 0:
        raise ValueError(f"a line study needs a speed above 0 km/h, got {speed_kmh!r}")
    v = speed_kmh / 3.6
    own = margins if margins is not None else margins_for(track, sections, vehicle, speed_kmh)
    x0, x1 = window.model_from_m, window.model_to_m
    if window.from_m - x0 < own.run_in_m - 1e-6 or x1 - window.to_m < own.run_out_m - 1e-6:
        raise ValueError(
            f"window {window.index} models {window.from_m - x0:.2f} m before and "
            f"{x1 - window.to_m:.2f} m after its stretch; this run needs {own.run_in_m:.2f} m "
            f"and {own.run_out_m:.2f} m (plan the windows with margins that suit every run)"
        )
    start = x0 + own.boundary_m + own.vehicle_extent_m
    end = window.to_m + own.tail_m + own.vehicle_extent_m  # the leading wheel at the end
    scenario = {
        "vehicle": copy.deepcopy(vehicle),
        "track": copy.deepcopy(track),
        "track_start_m": x0,
        "track_length_m": round(x1 - x0, 9),
        "sections": [
            *_clip(sections, x0, window.from_m, assess=False),
            *_clip(sections, window.from_m, window.to_m, assess=True),
            *_clip(sections, window.to_m, x1, assess=False),
        ],
        "speed_kmh": speed_kmh,
        "start_position_m": start,
        "duration_s": _whole_grid_steps((end - start) / v),
    }
    if isinstance(irregularity, RecordedProfile):
        if not irregularity.covers(window.from_m, window.to_m):
            raise ValueError(
                f"window {window.index} reports {window.from_m:g} to {window.to_m:g} m but the "
                f"recording covers only {irregularity.start_m:g} to {irregularity.end_m:g} m: "
                "no measured geometry would be assessed there"
            )
        scenario["irregularity"] = {"profile": irregularity.cut(x0, x1)}
    elif irregularity is not None:
        scenario["irregularity"] = copy.deepcopy(irregularity)
    if extra:
        scenario |= copy.deepcopy(extra)
    return scenario
