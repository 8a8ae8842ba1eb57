"""Geometry recordings in the service: the EN 13848 quality computed on upload (checked
against the geometry quantities of a limit set) and the compressed storage of the arrays."""

from __future__ import annotations

import zlib
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.geometry import (
    Profile,
    d1_filter,
    isolated_defects,
    mid_chord_offset,
    sd_per_window,
    window_grid,
)
from trackvib.geometry.recording import LEVEL, LEVEL_RIGHT
from trackvib.service.alerts import lifecycle as alerts
from trackvib.service.core.models import AlertRow, RecordingProfileRow, RecordingRow
from trackvib.service.jobs.store import check_row
from trackvib.service.limits import checks
from trackvib.service.limits.checks import LEVELS, QUANTITIES, level_of, quantities_for, worst_level
from trackvib.service.limits.defaults import load_default_limit_set

WINDOW_M = 200.0  # the SD window of the contract (EN 13848-6 style fixed lengths)
ISOLATED = "longitudinal_level_d1_mm"
SD = "longitudinal_level_sd_mm"
MCO = "profile_mco_62ft_mm"
RAILS = {LEVEL: "left", LEVEL_RIGHT: "right"}


def geometry_rules(quantities: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    """The geometry rules of a limit set's ``quantities``; a set saved before the geometry
    quantities existed lacks them, and gets the shipped defaults (``from`` says which)."""
    shipped = load_default_limit_set()["quantities"]
    rules: dict[str, Any] = {}
    origin: dict[str, str] = {}
    for name in quantities_for("geometry"):
        if name in quantities:
            rules[name], origin[name] = quantities[name], "limit set"
        else:
            rules[name], origin[name] = shipped.get(name), "default_limits.json"
    return rules, origin


def _threshold_mm(rule: dict[str, Any] | None) -> float | None:
    """The mildest level of the isolated-defect rule: defects are listed from there up."""
    if not rule or not rule.get("enabled", True):
        return None
    values = [float(rule[lv]) for lv in LEVELS if rule.get(lv) is not None]
    return min(values) if values else None


def quality(
    profile: Profile,
    sections: list[dict[str, Any]],
    quantities: dict[str, Any],
    limit_set: str,
    limit_set_version: int | None,
    window_m: float = WINDOW_M,
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The recording's quality block and its D1 arrays (mm, per level column). The SD
    windows are the line's fixed grid (``window_grid``: every ``window_m`` from each
    section's start; outside the sections, multiples of ``window_m`` from chainage 0), the
    same for every recording of the line."""
    rules, origin = geometry_rules(quantities)
    x = profile.chainage_m
    grid = window_grid(
        [(float(s["start_m"]), float(s["end_m"])) for s in sections],
        window_m,
        data_from_m=float(x[0]),
        data_to_m=float(x[-1]),
    )
    threshold = _threshold_mm(rules[ISOLATED])
    sd_checked = _threshold_mm(rules[SD]) is not None  # off or no level: "not checked"
    sd_items: list[dict[str, Any]] = []
    defects: list[dict[str, Any]] = []
    d1: dict[str, np.ndarray] = {}
    mco: dict[str, np.ndarray] = {}  # |mid-chord offset of a 62 ft chord| per rail, mm
    for col in profile.columns[1:]:
        mco[col] = np.abs(mid_chord_offset(x, getattr(profile, col)))
        y_m = d1_filter(x, getattr(profile, col) / 1000.0)  # m, as trackvib.geometry works
        d1[col] = y_m * 1000.0
        sd_items += _sd_items(x, y_m, grid, rules, sd_checked, RAILS[col])
        if threshold is not None:
            defects += _defect_items(x, y_m, threshold, rules, RAILS[col])
    defects.sort(key=lambda d: (d["chainage_m"], d["rail"]))
    peak = np.max(np.abs(np.vstack(list(d1.values()))), axis=0)
    sec_items = [_section_item(sec, x, peak, mco, sd_items, rules) for sec in sections]
    block = {
        "window_m": window_m,
        "window_grid": "every window_m from each section's start (a remainder shorter than "
        "half a window joins the window before); outside the sections, multiples of window_m "
        "from chainage 0",
        "limit_set": limit_set,
        "limit_set_version": limit_set_version,
        "worst_level": worst_level([i["level"] for i in sd_items + defects + sec_items]),
        "sd": sd_items,
        "isolated_defects": defects,
        "isolated_checked": threshold is not None,
        "sections": sec_items,
        "rules": {n: {"rule": rules[n], "from": origin[n]} for n in rules},
        "chord": "mid-chord offset of a 62 ft (18.8976 m) chord on the recorded level of "
        "either rail, z(x) - (z(x - L/2) + z(x + L/2)) / 2, its magnitude (49 CFR 213.63; "
        "trackvib.geometry.mid_chord_offset)",
        "filter": "EN 13848-1 D1 band 3-25 m: zero-phase 4th-order Butterworth band-pass, "
        "forward and backward (trackvib.geometry.d1_filter)",
    }
    return block, d1


def _level(value: float | None, rules: dict[str, Any], name: str) -> str | None:
    """The level of ``value`` under the geometry rule of quantity ``name``."""
    return level_of(value, rules[name], QUANTITIES[name].direction)


def _sd_items(
    x: np.ndarray, y_m: np.ndarray, grid, rules: dict[str, Any], checked: bool, rail: str
) -> list[dict[str, Any]]:
    """The D1 SD (mm) of one rail's level ``y_m`` (m) in each window of ``grid``."""
    out = []
    for w in sd_per_window(x, y_m, windows=grid):
        sd_mm = w.sd_m * 1000.0
        out.append(
            {
                "from_m": w.from_m,
                "to_m": w.to_m,
                "sd_mm": round(sd_mm, 4),
                "level": _level(sd_mm, rules, SD),
                "checked": checked,
                "rail": rail,
            }
        )
    return out


def _defect_items(
    x: np.ndarray, y_m: np.ndarray, threshold_mm: float, rules: dict[str, Any], rail: str
) -> list[dict[str, Any]]:
    """The isolated defects of one rail's D1 level ``y_m`` (m) from ``threshold_mm`` up."""
    out = []
    for d in isolated_defects(x, y_m, threshold_mm / 1000.0):
        value_mm = d.magnitude_m * 1000.0
        out.append(
            {
                "chainage_m": d.chainage_m,
                "from_m": d.from_m,
                "to_m": d.to_m,
                "value_mm": round(value_mm, 4),
                "signed_mm": round(d.value_m * 1000.0, 4),
                "level": _level(value_mm, rules, ISOLATED),
                "rail": rail,
            }
        )
    return out


def _section_item(
    sec: dict[str, Any],
    x: np.ndarray,
    peak: np.ndarray,
    mco: dict[str, np.ndarray],
    sd_items: list[dict[str, Any]],
    rules: dict[str, Any],
) -> dict[str, Any]:
    """A section's worst SD, isolated D1 peak (``peak``, mm, either rail) and MCO over the
    recorded part of it, and their worst level (not assessed if not recorded whole)."""
    a, b = max(sec["start_m"], float(x[0])), min(sec["end_m"], float(x[-1]))
    inside = (x >= a) & (x <= b)
    if b <= a or not inside.any():
        return {
            "section_id": sec["id"],
            "from_m": sec["start_m"],
            "to_m": sec["end_m"],
            "max_sd_mm": None,
            "max_isolated_mm": None,
            "max_mco_62ft_mm": None,
            "max_mco_62ft_at_m": None,
            "level": None,
            "assessed": False,
        }
    sds = [w["sd_mm"] for w in sd_items if w["from_m"] < b and w["to_m"] > a]
    max_sd = max(sds) if sds else None
    max_iso = round(float(peak[inside].max()), 4)
    max_mco, mco_at = _peak_mco(x, mco, inside)
    level = worst_level(
        [_level(max_sd, rules, SD), _level(max_iso, rules, ISOLATED), _level(max_mco, rules, MCO)]
    )
    return {
        "section_id": sec["id"],
        "from_m": a,
        "to_m": b,
        "max_sd_mm": max_sd,
        "max_isolated_mm": max_iso,
        "max_mco_62ft_mm": max_mco,
        "max_mco_62ft_at_m": mco_at,
        "level": level,
        "assessed": a <= sec["start_m"] and b >= sec["end_m"],
    }


def _peak_mco(
    x: np.ndarray, mco: dict[str, np.ndarray], inside: np.ndarray
) -> tuple[float | None, float | None]:
    """The largest |MCO| (mm) of either rail at the chainages ``inside`` and where (m); None
    where no chord fits in the recording there."""
    both = np.vstack([m[inside] for m in mco.values()])
    if np.isnan(both).all():
        return None, None
    per_x = np.where(np.isnan(both), -1.0, both).max(axis=0)  # |MCO| >= 0; -1: no chord
    k = int(np.argmax(per_x))
    return round(float(per_x[k]), 4), float(x[inside][k])


# ---- checks and alerts ----------------------------------------------------------------


def _worst_at(quality_block: dict[str, Any], quantity: str, a: float, b: float) -> float | None:
    """The chainage of the worst value of ``quantity`` in a..b (m): the largest isolated
    defect's peak, or the middle of the window of the largest SD."""
    if quantity == ISOLATED:
        inside = [d for d in quality_block["isolated_defects"] if a <= d["chainage_m"] <= b]
        return max(inside, key=lambda d: d["value_mm"])["chainage_m"] if inside else None
    inside = [w for w in quality_block["sd"] if w["from_m"] < b and w["to_m"] > a]
    if not inside:
        return None
    w = max(inside, key=lambda w: w["sd_mm"])
    return 0.5 * (w["from_m"] + w["to_m"])


def raise_recording_alerts(session: Session, row: RecordingRow) -> list[AlertRow]:
    """Check each line section of a stored recording's quality against its geometry rules
    (checks.evaluate on the quality sections, the builders check_row and
    alerts.raise_alerts a study uses) and raise its alerts per ``(line_id, section_id)``,
    with the recording's id (source "recording"). Adds the rows; the caller commits."""
    q = row.quality or {}
    rules = {name: (r or {}).get("rule") for name, r in (q.get("rules") or {}).items()}
    rules = {k: v for k, v in rules.items() if v}
    pairs = []
    for sec in q.get("sections") or []:
        result = {
            "id": sec["section_id"],
            **{q.source: sec.get(q.source) for q in quantities_for("geometry").values()},
            "assessed": sec.get("assessed", False),
            "covered_from_m": sec.get("from_m"),
            "covered_to_m": sec.get("to_m"),
        }
        for chk in checks.evaluate({}, [result], rules, applies_to="geometry"):
            if chk.quantity == MCO:
                at = sec.get("max_mco_62ft_at_m")
            else:
                at = _worst_at(q, chk.quantity, sec["from_m"], sec["to_m"])
            crow = check_row(
                chk, None, line_id=row.line_id, recording_id=row.id, chainage_m=at
            )
            session.add(crow)
            pairs.append((crow, chk))
    session.flush()
    raised = alerts.raise_alerts(session, None, pairs)
    at = {crow.id: crow.chainage_m for crow, _ in pairs}
    on = row.recorded_on.isoformat() if row.recorded_on else "undated"
    for alert in raised:
        alert.line_id, alert.recording_id = row.line_id, row.id
        alert.chainage_m = at[alert.check_id]
        where = "" if alert.chainage_m is None else f" at {alert.chainage_m:.1f} m"
        alert.message = f"{alert.message}{where} (line {row.line_id}, recording {row.id} of {on})"
    return raised


# ---- storage --------------------------------------------------------------------------


def pack_profile(profile: Profile) -> RecordingProfileRow:
    """The arrays as float64 little-endian columns, zlib-compressed (not yet attached)."""
    cols = profile.columns
    stacked = np.stack([np.asarray(getattr(profile, c), dtype="<f8") for c in cols])
    return RecordingProfileRow(
        columns=cols, samples=profile.samples, data=zlib.compress(stacked.tobytes(), 6)
    )


def unpack_profile(row: RecordingProfileRow) -> Profile:
    flat = np.frombuffer(zlib.decompress(row.data), dtype="<f8")
    arrays = dict(zip(row.columns, flat.reshape(len(row.columns), row.samples), strict=True))
    return Profile(**arrays)


def get_profile(session: Session, recording_id: int) -> Profile | None:
    row = session.get(RecordingProfileRow, recording_id)
    return None if row is None else unpack_profile(row)


def list_recordings(session: Session, line_id: str) -> list[RecordingRow]:
    return list(
        session.scalars(
            select(RecordingRow)
            .where(RecordingRow.line_id == line_id)
            .order_by(RecordingRow.recorded_on.desc(), RecordingRow.id.desc())
        )
    )


def recording_in_use(session: Session, recording_id: int) -> str | None:
    """What uses the recording (a text for the 409), None when nothing does. Studies (issue
    11, migration 0009) reference recordings; until their table exists nothing can."""
    from sqlalchemy import inspect, text

    bind = session.get_bind()
    if "studies" not in inspect(bind).get_table_names():
        return None
    cols = {c["name"] for c in inspect(bind).get_columns("studies")}
    if "recording_id" not in cols:
        return None
    n = session.execute(
        text("SELECT COUNT(*) FROM studies WHERE recording_id = :rid"), {"rid": recording_id}
    ).scalar()
    return f"{n} stud{'y uses' if n == 1 else 'ies use'} it" if n else None


def recording_state(row: RecordingRow) -> dict[str, Any]:
    """What an audit event keeps of a recording."""
    return {
        "id": row.id,
        "line_id": row.line_id,
        "line_version": row.line_version,
        "name": row.name,
        "recorded_on": row.recorded_on.isoformat() if row.recorded_on else None,
        "from_m": row.from_m,
        "to_m": row.to_m,
        "samples": row.samples,
        "worst_level": (row.quality or {}).get("worst_level"),
    }
