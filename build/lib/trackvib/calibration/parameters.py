"""What a calibration may fit, and what each measurement kind can tell apart (one list).

A loaded deflection (quasi-static, one load) measures how far the rail sinks under it: the
rail's bending over the seats' series stiffness pad -> ballast -> subgrade. Any of the three
springs, changed, changes the deflection the same way (the series sum), so one deflection
curve fixes one support stiffness per segment and cannot tell the three apart (docs/
calibration.md). A calibration of a loaded deflection fits the first of the requested
springs and holds the others at the line's values, and says so. An axle-box acceleration
feels the same series stiffness (in its measured band, well below the pad's own resonance),
so it too fits one spring, with its own reason.
"""

from __future__ import annotations

from dataclasses import dataclass

from trackvib.solver.deflection import SEAT_SPRINGS

# Every parameter a calibration may name (the seat springs, per rail seat, N/m).
PARAMETERS: tuple[str, ...] = tuple(SEAT_SPRINGS)
# Measurement kinds: their columns (the chainage first; every column required).
COLUMNS: dict[str, tuple[str, ...]] = {
    "loaded_deflection": ("chainage_m", "deflection_mm"),
    "axle_box_acceleration": ("chainage_m", "acceleration_m_per_s2"),
}
# Measurement kinds, and the parameters each can fit (None: no fit implemented yet).
KINDS: dict[str, tuple[str, ...] | None] = {
    "loaded_deflection": PARAMETERS,
    "axle_box_acceleration": PARAMETERS,
}
# Measurement kinds a calibration of which runs over a recording of the line (the rail
# profile the wheel rolls on: an axle-box acceleration is the wheel's response to it). The
# calibrations request requires recording_id for these and refuses it for the others.
NEEDS_RECORDING: dict[str, bool] = {
    "loaded_deflection": False,
    "axle_box_acceleration": True,
}
# The measured quantity of each kind as the page labels it (its unit is its column's), and
# its sign convention where the kind declares one.
QUANTITIES: dict[str, str] = {
    "loaded_deflection": "deflection",
    "axle_box_acceleration": "axle-box acceleration",
}
SIGNS: dict[str, str | None] = {"loaded_deflection": "down +", "axle_box_acceleration": None}
UNIT_LABELS: dict[str, str] = {"mm": "mm", "m_per_s2": "m/s²"}
SERIES_NOTE = (
    "not identifiable from a loaded deflection: it measures the series stiffness of pad, "
    "ballast and subgrade together, so only one of them is fitted ({fitted}); this one is "
    "held at the line's values"
)
# Why the other springs are not fitted, per kind
NOTES: dict[str, str] = {
    "loaded_deflection": SERIES_NOTE,
    "axle_box_acceleration": (
        "not identifiable from axle-box accelerations: below a few hundred Hz the wheel "
        "feels the series stiffness of pad, ballast and subgrade together, so only one of "
        "them is fitted ({fitted}); this one is held at the line's values"
    ),
}


@dataclass(frozen=True)
class Choice:
    """The parameter fitted and the requested ones left out, each with the reason."""

    fitted: str
    not_identified: tuple[dict, ...]


def choose(kind: str, requested: list[str]) -> Choice:
    """Which of ``requested`` a measurement of ``kind`` can fit. Raises ValueError naming an
    unknown kind or parameter, or a kind no fit exists for."""
    if kind not in KINDS:
        raise ValueError(f"unknown measurement kind {kind!r}; known: {', '.join(KINDS)}")
    if not requested:
        raise ValueError("name at least one parameter to fit")
    for name in requested:
        if name not in PARAMETERS:
            raise ValueError(f"unknown parameter {name!r}; known: {', '.join(PARAMETERS)}")
    if len(set(requested)) != len(requested):
        raise ValueError("a parameter is named twice")
    fits = KINDS[kind]
    if fits is None:
        raise ValueError(f"no calibration from {kind} measurements is implemented yet")
    fitted = requested[0]
    left = tuple(
        {"parameter": p, "reason": NOTES[kind].format(fitted=fitted)} for p in requested[1:]
    )
    return Choice(fitted, left)


def unit_suffix(kind: str) -> str:
    """The unit in the name of ``kind``'s measured column: ``mm`` of ``deflection_mm``."""
    return COLUMNS[kind][1].split("_", 1)[1]


def curve_key(kind: str, which: str) -> str:
    """The key of a calibration's curve ``which`` (measured, modelled or initial) of a
    ``kind`` measurement: ``which`` and the kind's measured column (``measured_deflection_mm``)."""
    return f"{which}_{COLUMNS[kind][1]}"


def residual_key(kind: str) -> str:
    """The key of a calibration's residual RMS in its ``fit``: ``residual_rms_<unit>``."""
    return f"residual_rms_{unit_suffix(kind)}"


def view(kind: str) -> dict:
    """What a page needs to start and draw a calibration of ``kind``: whether it needs a
    recording, the keys of the measured and modelled curves and of the residual, the
    quantity, its sign convention and its unit label."""
    return {
        "needs_recording": NEEDS_RECORDING[kind],
        "measured_curve": curve_key(kind, "measured"),
        "modelled_curve": curve_key(kind, "modelled"),
        "residual": residual_key(kind),
        "quantity": QUANTITIES[kind],
        "sign": SIGNS[kind],
        "unit": UNIT_LABELS[unit_suffix(kind)],
    }
