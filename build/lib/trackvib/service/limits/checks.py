"""Threshold checks: pure functions from a result's summary and sections plus a limit set to
check rows. No database, no web."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

from trackvib.solver.outputs import MAX_WHEEL_FORCE, SECTION_OUTPUTS, OutputSpec

LEVELS = ("alert", "intervention", "immediate_action")  # EN 13848-5 level names, mildest first
DIRECTIONS = ("above", "below")
# A probabilistic study raises a level for a section when the share of its Monte Carlo samples
# reaching that level's limit (p_exceed) is at or above the limit set's
# exceedance_probability; a set that names none takes this (chosen, assumed: a 1-in-20
# chance, the usual 95 % one-sided confidence of a characteristic value; no standard fixes it)
DEFAULT_EXCEEDANCE_PROBABILITY = 0.05
MODES = ("fixed", "en14363", "fraction_of_static")  # how a rule's level numbers are read
# what a quantity is checked on: a job's result (the dynamic response of the track) or a
# geometry recording of a line (EN 13848 quantities, checked on upload)
APPLIES_TO = ("response", "geometry")


@dataclass(frozen=True)
class QuantitySpec:
    """One threshold quantity: the single place it is declared. The limit-set schema
    (schemas.LimitQuantities), the result section models, ``GET /api/v1/quantities`` and the
    checks are all derived from the entries of ``QUANTITIES``.

    A response quantity names a solver output (``source``, a key of ``solver/outputs.py``'s
    ``OUTPUTS``) and takes its envelope and chainage key from it; one whose output is not in
    the table, has no envelope (no limit line along the track) or no history channel without
    saying so, or disagrees with it on the unit or the direction fails here, at import."""

    name: str  # key in a limit set's ``quantities``
    source: str  # response: the output's key in each result section; geometry: a quality key
    unit: str
    direction: str  # "above": worse when larger; "below": worse when smaller
    label: str
    modes: tuple[str, ...] = ("fixed",)  # allowed comparison modes, see MODES
    contact_loss: bool = False  # a section's contact loss (Q = 0) raises the level
    applies_to: str = "response"  # see APPLIES_TO; geometry: ``source`` is a quality key
    # the run records no time history of the output (its limits are drawn on no channel)
    no_channel: bool = False
    # from the output (response): its per-sleeper envelope, the section key of the chainage
    # where ``source`` was reached (None: not reported) and its history channel
    envelope: str | None = field(default=None, init=False)
    at: str | None = field(default=None, init=False)
    channel: str | None = field(default=None, init=False)

    def __post_init__(self) -> None:
        if self.applies_to not in APPLIES_TO:
            raise ValueError(f"{self.name}: applies_to {self.applies_to!r} not in {APPLIES_TO}")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"{self.name}: direction {self.direction!r} not in {DIRECTIONS}")
        unknown = set(self.modes) - set(MODES)
        if unknown or not self.modes:
            raise ValueError(f"{self.name}: modes {self.modes!r} not all in {MODES}")
        if self.applies_to == "response":
            out = _output_of(self)
            object.__setattr__(self, "envelope", out.envelope)
            object.__setattr__(self, "at", out.at)
            object.__setattr__(self, "channel", out.channel)

    def to_dict(self) -> dict[str, Any]:
        """The entry as served by ``GET /api/v1/quantities``."""
        return {
            "name": self.name,
            "label": self.label,
            "unit": self.unit,
            "direction": self.direction,
            "source": self.source,
            "modes": list(self.modes),
            "contact_loss": self.contact_loss,
            "applies_to": self.applies_to,
            "envelope": self.envelope,
            "channel": self.channel,
        }


def _output_of(spec: QuantitySpec) -> OutputSpec:
    """The solver output a response quantity names, checked against the quantity."""
    out = SECTION_OUTPUTS.get(spec.source)
    if out is None:
        raise ValueError(f"{spec.name}: source {spec.source!r} is no output in solver/outputs.py")
    if out.envelope is None:
        raise ValueError(f"{spec.name}: output {out.key} has no envelope to draw its limits on")
    if (out.channel is None) != spec.no_channel:
        said = "says no_channel but" if spec.no_channel else "does not say no_channel and"
        raise ValueError(f"{spec.name}: {said} output {out.key} has channel {out.channel!r}")
    if out.unit != spec.unit:
        raise ValueError(f"{spec.name}: unit {spec.unit!r} is not its output's {out.unit!r}")
    if (out.extreme == "max") != (spec.direction == "above"):
        raise ValueError(f"{spec.name}: direction {spec.direction!r} on a {out.extreme}imum")
    return out


QUANTITIES: dict[str, QuantitySpec] = {
    q.name: q
    for q in (
        QuantitySpec(
            "rail_deflection_mm",
            "max_rail_deflection_mm",
            "mm",
            "above",
            "rail deflection",
        ),
        QuantitySpec(
            "sleeper_displacement_mm",
            "max_sleeper_displacement_mm",
            "mm",
            "above",
            "sleeper displacement",
        ),
        QuantitySpec(
            "ballast_displacement_mm",
            "max_ballast_displacement_mm",
            "mm",
            "above",
            "ballast displacement",
        ),
        QuantitySpec(
            "wheel_rail_force_kN",
            "max_wheel_rail_force_kN",
            "kN",
            "above",
            "peak wheel-rail force",
            ("fixed", "en14363"),
        ),
        QuantitySpec(
            "min_wheel_rail_force_kN",
            "min_wheel_rail_force_kN",
            "kN",
            "below",
            "minimum wheel-rail force",
            ("fixed", "fraction_of_static"),
            contact_loss=True,
        ),
        QuantitySpec(
            "ballast_pressure_kPa",
            "max_ballast_pressure_kPa",
            "kPa",
            "above",
            "ballast pressure",
            no_channel=True,
        ),
        QuantitySpec(
            "subgrade_pressure_kPa",
            "max_subgrade_pressure_kPa",
            "kPa",
            "above",
            "subgrade pressure",
            no_channel=True,
        ),
        # EN 13848 track geometry, checked on a recording's D1 longitudinal level
        # (trackvib.geometry); source = the key in each section of the recording's quality
        QuantitySpec(
            "longitudinal_level_d1_mm",
            "max_isolated_mm",
            "mm",
            "above",
            "longitudinal level D1, isolated defect (mean to peak)",
            applies_to="geometry",
        ),
        QuantitySpec(
            "longitudinal_level_sd_mm",
            "max_sd_mm",
            "mm",
            "above",
            "longitudinal level D1, standard deviation per 200 m",
            applies_to="geometry",
        ),
        # 49 CFR 213.63: deviation from uniform profile on either rail at the mid-ordinate of
        # a 62 ft chord (trackvib.geometry.mid_chord_offset), its largest magnitude
        QuantitySpec(
            "profile_mco_62ft_mm",
            "max_mco_62ft_mm",
            "mm",
            "above",
            "profile, mid-chord offset of a 62 ft (18.9 m) chord",
            applies_to="geometry",
        ),
    )
}


def quantities_for(applies_to: str) -> dict[str, QuantitySpec]:
    """The registered quantities checked on ``applies_to`` ("response" or "geometry")."""
    if applies_to not in APPLIES_TO:
        raise ValueError(f"applies_to {applies_to!r} not in {APPLIES_TO}")
    return {k: q for k, q in QUANTITIES.items() if q.applies_to == applies_to}


def level_of(value: float | None, rule: dict[str, Any] | None, direction: str) -> str | None:
    """The worst level a value reaches under a fixed-mode rule (None: none, or no rule)."""
    if value is None or not rule or not rule.get("enabled", True):
        return None
    level = None
    for lv in LEVELS:
        limit = rule.get(lv)
        if limit is not None and _reached(value, float(limit), direction):
            level = lv
    return level


def worst_level(levels: Iterable[str | None]) -> str | None:
    """The worst of some level names (None and unknown names ignored; None if none)."""
    ranked = [LEVELS.index(lv) for lv in levels if lv in LEVELS]
    return LEVELS[max(ranked)] if ranked else None


def quantities_catalogue() -> dict[str, Any]:
    """The body of ``GET /api/v1/quantities``: every quantity and the level names."""
    return {"items": [q.to_dict() for q in QUANTITIES.values()], "levels": list(LEVELS)}


def rule_problems(name: str, rule: dict[str, Any]) -> list[str]:
    """What is wrong with one limit-set rule against its quantity's spec (empty: fine)."""
    spec = QUANTITIES[name]
    mode = rule.get("mode", "fixed")
    if mode not in spec.modes:
        return [f"{name}: mode {mode!r} not allowed (allowed: {spec.modes})"]
    values = [rule[lv] for lv in LEVELS if rule.get(lv) is not None]
    if values != sorted(values, reverse=spec.direction == "below"):
        word = "increase" if spec.direction == "above" else "decrease"
        return [f"{name}: levels must {word} from alert to intervention to immediate_action"]
    return []


@dataclass
class Check:
    section_id: str
    quantity: str
    unit: str
    direction: str
    value: float | None
    limits: dict[str, float | None]
    level: str | None
    note: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    # False: not every wheel passed the whole section. Its level is then only what was exceeded
    # where a wheel passed (``seen_where_loaded``), never an "OK"
    assessed: bool = True
    covered_from_m: float | None = None
    covered_to_m: float | None = None

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def en14363_limit(q0_kN: float, speed_kmh: float, rule: dict[str, Any]) -> float:
    """Q_lim = base + Q0, capped by the speed band (EN 14363 / UIC 518, as recalled)."""
    base = float(rule.get("base_kN", 90.0))
    caps = rule.get("speed_caps_kN") or []
    cap = None
    for band in sorted(caps, key=lambda b: (b.get("up_to_kmh") is None, b.get("up_to_kmh") or 0)):
        up_to = band.get("up_to_kmh")
        if up_to is None or speed_kmh <= float(up_to):
            cap = float(band["cap_kN"])
            break
    q = base + q0_kN
    return min(q, cap) if cap is not None else q


def _reached(value: float, limit: float | None, direction: str) -> bool:
    if limit is None:
        return False
    return value >= limit if direction == "above" else value <= limit


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None


def section_assessed(section: dict[str, Any]) -> bool:
    """A section counts only when the solver says every wheel passed all of it. Results from
    before coverage was reported (no ``assessed`` key) are taken as assessed, as they were."""
    return section.get("assessed", True) is not False


def coverage_text(section: dict[str, Any]) -> str:
    """The covered stretch in words, e.g. "covered up to 76.7 m" (from the solver's note, or
    from covered_from_m / covered_to_m)."""
    note = section.get("coverage_note")
    if isinstance(note, str) and note:
        return note
    a, b = _num(section.get("covered_from_m")), _num(section.get("covered_to_m"))
    if a is None or b is None:
        return "not covered by every wheel"
    return f"covered {a:.1f} to {b:.1f} m"


NOT_ASSESSED_PREFIX = "not assessed: "
NOT_ASSESSED_SUFFIX = " by every wheel"


def coverage_from_note(note: str) -> str | None:
    """The coverage words a not-assessed check's note starts with (None if it has none)."""
    head = (note or "").split(";")[0]
    if not head.startswith(NOT_ASSESSED_PREFIX):
        return None
    return head.removeprefix(NOT_ASSESSED_PREFIX).removesuffix(NOT_ASSESSED_SUFFIX) or None


def not_assessed_text(section_id: str, coverage: str) -> str:
    """One not-assessed section for a job's text: "S9 (covered up to 76.7 m)"."""
    return f"{section_id} ({coverage})"


PARTLY_COVERED = "partly covered: the rest was not checked"
WHEEL_FORCE_ENVELOPE = MAX_WHEEL_FORCE.envelope  # null at a sleeper no wheel passed over


def loaded_sleepers(section: dict[str, Any], envelopes: dict[str, Any] | None) -> list[int]:
    """Indices of the envelope's sleepers in ``section`` (start_m <= x < end_m, as the solver
    bins them) that a wheel passed over during the run: those where the wheel-rail force
    envelope (any wheel's force binned by its nearest sleeper) has a value."""
    if not envelopes:
        return []
    xs, force = envelopes.get("x_m") or [], envelopes.get(WHEEL_FORCE_ENVELOPE) or []
    a, b = _num(section.get("start_m")), _num(section.get("end_m"))
    if a is None or b is None or len(force) != len(xs):
        return []
    return [i for i, x in enumerate(xs) if a <= x < b and _num(force[i]) is not None]


def seen_where_loaded(
    section: dict[str, Any], spec: QuantitySpec, envelopes: dict[str, Any] | None
) -> float | None:
    """The worst value of ``spec`` on the part of a not-assessed section that a wheel passed
    over (None: no wheel passed over any of it, or nothing to read it from).

    With the envelopes: the worst envelope value over the loaded sleepers
    (``loaded_sleepers``), or the section's own value when its chainage (``spec.at``, e.g.
    ``max_rail_deflection_at_m``: the true peak between sleepers) is nearest to a loaded
    sleeper. Without them (a stored result from before): the section's value when its chainage
    lies in the stretch every wheel passed (covered_from_m to covered_to_m)."""
    value = _num(section.get(spec.source))
    if spec.applies_to == "geometry":
        return value  # a recording's figures are computed from its samples only: all were seen
    at = _num(section.get(spec.at)) if spec.at else None
    pick = max if spec.direction == "above" else min
    loaded = loaded_sleepers(section, envelopes)
    if not loaded or envelopes is None:
        a, b = _num(section.get("covered_from_m")), _num(section.get("covered_to_m"))
        if value is None or at is None or a is None or b is None:
            return None
        return value if a - 1e-6 <= at <= b + 1e-6 else None
    xs = envelopes["x_m"]
    column = envelopes.get(spec.envelope or "") or []
    seen = [v for i in loaded if i < len(column) and (v := _num(column[i])) is not None]
    if value is not None and at is not None and xs:
        nearest = min(range(len(xs)), key=lambda i: abs(xs[i] - at))
        if nearest in loaded:
            seen.append(value)
    return pick(seen) if seen else None


def _section_limits(
    section: dict[str, Any],
    summary: dict[str, Any],
    rule: dict[str, Any],
    notes: list[str],
    extra: dict[str, Any],
) -> dict[str, float | None]:
    """The limit of each level for one section under ``rule``: fixed values, or factors on
    the EN 14363 Q_lim or on the static wheel load Q0 (the section's, else the run's
    largest), with the figures used in ``extra`` and why a limit is missing in ``notes``."""
    mode = rule.get("mode", "fixed")
    q0 = section.get("max_static_wheel_load_kN")
    if not isinstance(q0, int | float) or isinstance(q0, bool):
        static = summary.get("static_wheel_loads_kN") or []
        q0 = max(static) if static else None
    factors = {lv: rule.get(lv) for lv in LEVELS}
    if mode == "en14363":
        speed = float(summary.get("max_speed_kmh") or 0.0)
        if q0 is None:
            notes.append("no static wheel load known: EN 14363 limit not evaluated")
            return {lv: None for lv in LEVELS}
        q_lim = en14363_limit(float(q0), speed, rule)
        extra.update({"q_lim_kN": q_lim, "q0_kN": float(q0), "speed_kmh": speed})
        notes.append(f"Q_lim = min(90 kN + Q0, speed cap) = {q_lim:.1f} kN at {speed:.0f} km/h")
        return {lv: (None if f is None else float(f) * q_lim) for lv, f in factors.items()}
    if mode == "fraction_of_static":
        if q0 is None:
            notes.append("no static wheel load known: fractions not evaluated")
            return {lv: None for lv in LEVELS}
        extra["q0_kN"] = float(q0)
        return {lv: (None if f is None else float(f) * float(q0)) for lv, f in factors.items()}
    return {lv: (None if f is None else float(f)) for lv, f in factors.items()}


def check_section(
    section: dict[str, Any],
    summary: dict[str, Any],
    quantity: str,
    rule: dict[str, Any],
    envelopes: dict[str, Any] | None = None,
) -> Check:
    """One check of one section. A section not assessed reaches only the levels exceeded where
    a wheel passed over it (``seen_where_loaded``, read from ``envelopes``: the result's
    per-sleeper envelopes), with the note ``PARTLY_COVERED``; it is never OK."""
    spec = QUANTITIES[quantity]
    sid = str(section.get("id", ""))
    raw = section.get(spec.source)
    value = float(raw) if isinstance(raw, int | float) and not isinstance(raw, bool) else None
    mode = rule.get("mode", "fixed")
    notes: list[str] = []
    extra: dict[str, Any] = {"mode": mode}
    limits = _section_limits(section, summary, rule, notes, extra)

    level: str | None = None
    assessed = section_assessed(section)
    seen = None if assessed else seen_where_loaded(section, spec, envelopes)
    if not assessed:
        head = f"{NOT_ASSESSED_PREFIX}{coverage_text(section)}{NOT_ASSESSED_SUFFIX}"
        if seen is None:
            notes.insert(0, f"{head}; the value is the unchecked maximum of the run")
        else:
            value = seen
            notes.insert(0, f"{head}; {PARTLY_COVERED} (value: the worst where a wheel passed)")
    elif value is None:
        notes.append("no value in this section (no wheel entered it)")
    if value is not None and (assessed or seen is not None):
        for lv in LEVELS:
            if _reached(value, limits[lv], spec.direction):
                level = lv
    contact_loss = assessed or (seen is not None and seen <= 0.0)
    if contact_loss and spec.contact_loss and section.get("contact_loss"):
        cl_level = rule.get("contact_loss_level", "immediate_action")
        if cl_level in LEVELS and (level is None or LEVELS.index(cl_level) > LEVELS.index(level)):
            level = cl_level
        notes.append("contact loss (Q = 0) in this section")
        extra["contact_loss"] = True
    return Check(
        section_id=sid,
        quantity=quantity,
        unit=spec.unit,
        direction=spec.direction,
        value=value,
        limits={k: (None if v is None else round(v, 6)) for k, v in limits.items()},
        level=level,
        note="; ".join(notes),
        extra=extra,
        assessed=assessed,
        covered_from_m=_num(section.get("covered_from_m")),
        covered_to_m=_num(section.get("covered_to_m")),
    )


def evaluate(
    summary: dict[str, Any],
    sections: list[dict[str, Any]],
    quantities: dict[str, Any],
    envelopes: dict[str, Any] | None = None,
    applies_to: str = "response",
) -> list[Check]:
    """One check per section and configured quantity of ``applies_to`` (quantities set to
    null are skipped): "response" for a job's result sections, "geometry" for the sections
    of a recording's quality (the values under each QuantitySpec's ``source``).
    ``envelopes``: the result's per-sleeper envelopes, from which a section not assessed is
    checked where a wheel passed over it (see ``check_section``)."""
    out: list[Check] = []
    for section in sections:
        for name in quantities_for(applies_to):
            rule = quantities.get(name)
            if rule is None or not rule.get("enabled", True):
                continue
            out.append(check_section(section, summary, name, rule, envelopes))
    return out


def alert_message(check: Check) -> str:
    spec = QUANTITIES[check.quantity]
    limit = check.limits.get(check.level or "")
    rel = "at or above" if spec.direction == "above" else "at or below"
    value = "n/a" if check.value is None else f"{check.value:.3g} {check.unit}"
    lim = "n/a" if limit is None else f"{limit:.3g} {check.unit}"
    text = (
        f"Section {check.section_id}: {spec.label} {value} is {rel} the "
        f"{(check.level or '').replace('_', ' ')} limit {lim}"
    )
    if check.extra.get("contact_loss"):
        text += " (contact loss)"
    if not check.assessed:
        text += f" ({PARTLY_COVERED})"
    return text
