"""The solver's per-section outputs: the one table of them.

Each ``OutputSpec`` is one value a result reports per section (``sections[i][key]``, and in
``summary`` over the whole run when ``summary`` is true): its unit, the per-sleeper envelope
row it is the extreme of (``envelopes[envelope]``, None: no envelope), whether it is a maximum
or a minimum, its label, the time-history quantity it is the extreme of (flat channels
``<channel>.<object>``, see ``flatten_histories``; None: the run records no history of it) and
the section key of the chainage where it was reached. One row has no per-section value
(``key`` None): the rail's uplift envelope, the minimum of the rail deflection.

``simulate``, ``study.stitch``, the service's result models, the threshold quantities
(``service/limits/checks.py``) and the dashboard (``GET /api/v1/outputs``) read this table.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

EXTREMES = ("max", "min")


@dataclass(frozen=True)
class OutputSpec:
    """One per-section output of a run (or, with ``key`` None, one envelope row only)."""

    key: str | None  # key in each result section (None: an envelope row with no section value)
    unit: str  # the unit the key's suffix names
    envelope: str | None  # key of its per-sleeper envelope in the result's ``envelopes``
    extreme: str  # "max" or "min": the largest or the smallest over the run
    label: str
    channel: str | None  # the history quantity it is the extreme of (None: no history)
    at: str | None = None  # section key of the chainage where it was reached (None: not given)
    summary: bool = True  # also reported over the whole run in the result's ``summary``

    def __post_init__(self) -> None:
        name = self.key or self.envelope
        if self.extreme not in EXTREMES:
            raise ValueError(f"{name}: extreme {self.extreme!r} not in {EXTREMES}")
        if self.key is None and self.envelope is None:
            raise ValueError("an output with no section key needs an envelope")
        if self.key is not None and not self.key.startswith(f"{self.extreme}_"):
            raise ValueError(f"{self.key}: a {self.extreme}imum's key starts with {self.extreme}_")

    def to_dict(self) -> dict[str, Any]:
        """The entry as served by ``GET /api/v1/outputs``."""
        return asdict(self)


MAX_WHEEL_FORCE = OutputSpec(
    "max_wheel_rail_force_kN",
    "kN",
    "wheel_rail_force_max_kN",
    "max",
    "peak wheel-rail force",
    "wheel_rail_force_kN",
    at="max_wheel_rail_force_at_m",
)
MIN_WHEEL_FORCE = OutputSpec(
    "min_wheel_rail_force_kN",
    "kN",
    "wheel_rail_force_min_kN",
    "min",
    "minimum wheel-rail force",
    "wheel_rail_force_kN",
    at="min_wheel_rail_force_at_m",
)
MAX_STATIC_LOAD = OutputSpec(
    "max_static_wheel_load_kN",
    "kN",
    None,
    "max",
    "largest static wheel load",
    None,
    summary=False,  # the summary lists every wheel's (static_wheel_loads_kN)
)
MAX_SPEED = OutputSpec("max_speed_kmh", "km/h", None, "max", "highest speed", None)
MAX_RAIL_DEFLECTION = OutputSpec(
    "max_rail_deflection_mm",
    "mm",
    "rail_deflection_mm",
    "max",
    "rail deflection",
    "rail_displacement_mm",
    at="max_rail_deflection_at_m",
)
# the rail's uplift: an envelope row only (no section reports a smallest rail deflection)
MIN_RAIL_DEFLECTION = OutputSpec(
    None,
    "mm",
    "rail_deflection_min_mm",
    "min",
    "rail deflection (min, uplift)",
    "rail_displacement_mm",
)
MAX_SLEEPER_DISPLACEMENT = OutputSpec(
    "max_sleeper_displacement_mm",
    "mm",
    "sleeper_displacement_mm",
    "max",
    "sleeper displacement",
    "sleeper_displacement_mm",
)
MAX_BALLAST_DISPLACEMENT = OutputSpec(
    "max_ballast_displacement_mm",
    "mm",
    "ballast_displacement_mm",
    "max",
    "ballast displacement",
    "ballast_displacement_mm",
)
MAX_PAD_FORCE = OutputSpec("max_pad_force_kN", "kN", "pad_force_kN", "max", "rail pad force", None)
MAX_BALLAST_PRESSURE = OutputSpec(
    "max_ballast_pressure_kPa", "kPa", "ballast_pressure_kPa", "max", "ballast pressure", None
)
MAX_SUBGRADE_PRESSURE = OutputSpec(
    "max_subgrade_pressure_kPa", "kPa", "subgrade_pressure_kPa", "max", "subgrade pressure", None
)

OUTPUTS: tuple[OutputSpec, ...] = (
    MAX_WHEEL_FORCE,
    MIN_WHEEL_FORCE,
    MAX_STATIC_LOAD,
    MAX_SPEED,
    MAX_RAIL_DEFLECTION,
    MIN_RAIL_DEFLECTION,
    MAX_SLEEPER_DISPLACEMENT,
    MAX_BALLAST_DISPLACEMENT,
    MAX_PAD_FORCE,
    MAX_BALLAST_PRESSURE,
    MAX_SUBGRADE_PRESSURE,
)

# per-section outputs by key (the rows with a section value)
SECTION_OUTPUTS: dict[str, OutputSpec] = {o.key: o for o in OUTPUTS if o.key is not None}
# the envelope keys (besides x_m and section_id), in the order of ``envelopes``
ENVELOPE_KEYS: tuple[str, ...] = tuple(o.envelope for o in OUTPUTS if o.envelope is not None)


def outputs_catalogue() -> dict[str, Any]:
    """The body of ``GET /api/v1/outputs``: every output of the table, in its order."""
    return {"items": [o.to_dict() for o in OUTPUTS]}
