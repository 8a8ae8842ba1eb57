"""Which parts of the track a run really loaded: pure functions of the wheels' path.

A section is *assessed* only when every wheel of the vehicle passed over the whole of it
during the run; otherwise its maxima are still reported but must never be read as a pass.
Each wheel passes the stretch [its smallest, its largest position over the run]; the stretch
that every wheel passed is the intersection of those, i.e. from the leading wheel's first
position to the last wheel's last position for a train moving forward."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .defects import BY_TYPE

TOL_M = 1e-6  # positions closer than this are the same point (m, assumed)


@dataclass(frozen=True)
class Stretch:
    from_m: float
    to_m: float


@dataclass(frozen=True)
class SectionCoverage:
    start_m: float
    end_m: float
    assessed: bool
    covered: Stretch | None  # the part of [start_m, end_m] that every wheel passed


def run_stretch(wheel_positions_m: np.ndarray) -> Stretch | None:
    """Stretch of track passed by every wheel (None when there is none).

    wheel_positions_m: (time levels, wheels) positions, m."""
    x = np.asarray(wheel_positions_m, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    lo = float(x.min(axis=0).max())
    hi = float(x.max(axis=0).min())
    return Stretch(lo, hi) if hi > lo + TOL_M else None


def covers(run: Stretch | None, start_m: float, end_m: float) -> bool:
    """True when the stretch every wheel passed contains [start_m, end_m]."""
    return run is not None and run.from_m <= start_m + TOL_M and run.to_m >= end_m - TOL_M


def section_coverage(run: Stretch | None, start_m: float, end_m: float) -> SectionCoverage:
    """Assessed when the whole of [start_m, end_m] lies in the stretch every wheel passed."""
    covered = None
    if run is not None:
        lo, hi = max(run.from_m, start_m), min(run.to_m, end_m)
        covered = Stretch(lo, hi) if hi > lo + TOL_M else None
    return SectionCoverage(start_m, end_m, covers(run, start_m, end_m), covered)


def coverage_note(cov: SectionCoverage, run: Stretch | None) -> str:
    """What was covered, in words: "covered up to 80.6 m", "covered 12.0 to 40.0 m", or "not
    reached" for a section that lies wholly beyond (or behind) the stretch every wheel passed
    (a chainage outside the section would read as if part of it were covered)."""
    if cov.assessed:
        return "covered"
    c = cov.covered
    if c is None:
        if run is None:
            return "no stretch of track was covered"
        return "not reached"
    late = c.from_m > cov.start_m + TOL_M
    early = c.to_m < cov.end_m - TOL_M
    if late and early:
        return f"covered {c.from_m:.1f} to {c.to_m:.1f} m"
    if late:
        return f"covered from {c.from_m:.1f} m"
    return f"covered up to {c.to_m:.1f} m"


def defect_extent_m(defect: dict) -> tuple[float, float] | None:
    """Track stretch [from, to] a reported defect (an entry of ``inputs.defects``) lies on, m;
    None for a defect carried by a wheel (wheel flat) or of an unknown type."""
    kind = BY_TYPE.get(defect.get("type"))
    if kind is None or kind.extent_m is None:
        return None
    return kind.extent_m(defect)


def defect_reached(defect: dict, run: Stretch | None, wheel_positions_m: np.ndarray) -> bool:
    """A track defect is reached when every wheel passed its whole extent. A defect carried by
    a wheel (a wheel flat) says itself when it is reached (its module's ``reached`` hook: once
    that wheel rolled the flat's whole chord past ``first_impact_position_m``), since it moves
    with the wheel and the other wheels never meet it.

    wheel_positions_m: (time levels, wheels); each wheel's first and last positions suffice,
    since every wheel moves forward."""
    extent = defect_extent_m(defect)
    if extent is not None:
        return covers(run, *extent)
    kind = BY_TYPE.get(defect.get("type"))
    if kind is not None and kind.reached is not None:
        return kind.reached(defect, wheel_positions_m, TOL_M)
    return False
