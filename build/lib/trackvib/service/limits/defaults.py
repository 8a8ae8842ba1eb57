"""The default limit set: read from ``trackvib/data/default_limits.json`` and kept in step with
it. A quantity added to the registry (checks.QUANTITIES) and to the JSON file reaches an
installed database on the next start; the admin's edits to the default set are kept."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.audit import trail as audit
from trackvib.service.core.models import LimitSetRow


def load_default_limit_set() -> dict[str, Any]:
    text = resources.files("trackvib").joinpath("data/default_limits.json").read_text("utf-8")
    return json.loads(text)


def merge_missing(current: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    """``current`` plus every quantity of ``defaults`` it lacks; a quantity already in
    ``current`` is left exactly as it is (to switch a default quantity off for good, set its
    ``enabled`` to false rather than removing it: a removed one comes back)."""
    return {**current, **{k: v for k, v in defaults.items() if k not in current}}


def ensure_default_limit_set(session: Session, name: str = "default") -> LimitSetRow:
    """The default limit set, created from the JSON file when there is none, and completed with
    the quantities the file has and the stored set lacks (a new version, audited as made by
    "system")."""
    data = load_default_limit_set()
    row = session.scalar(select(LimitSetRow).where(LimitSetRow.is_default.is_(True)))
    if row is None:
        row = session.scalar(select(LimitSetRow).where(LimitSetRow.name == name))
    if row is None:
        row = LimitSetRow(
            name=name,
            description=data["description"],
            sources=data["sources"],
            quantities=data["quantities"],
            is_default=True,
            version=1,
        )
        session.add(row)
        audit.save_version(session, row, audit.SYSTEM)
        audit.record(
            session,
            audit.SYSTEM,
            "limit_set.create",
            "limit_set",
            name,
            after=audit.limit_set_state(row),
        )
    else:
        row.is_default = True
        merged = merge_missing(dict(row.quantities or {}), data["quantities"])
        if merged != row.quantities:
            before = audit.limit_set_state(row)
            row.quantities = merged  # a new dict: the JSON column sees the change
            row.version = (row.version or 1) + 1
            audit.save_version(session, row, audit.SYSTEM)
            audit.record(
                session,
                audit.SYSTEM,
                "limit_set.replace",
                "limit_set",
                row.name,
                before=before,
                after=audit.limit_set_state(row),
                comment="quantities added from default_limits.json",
            )
    session.flush()
    return row


# ---- shipped limit sets whose every value has a public source -------------------------

FRA_FILE = "data/fra_213_limits.json"


def load_fra_table() -> dict[str, Any]:
    """The 49 CFR 213.63 table row the ``fra-213-class-N`` sets are built from (inches)."""
    text = resources.files("trackvib").joinpath(FRA_FILE).read_text("utf-8")
    return json.loads(text)


def fra_limit_sets() -> list[dict[str, Any]]:
    """The limit sets ``fra-213-class-1`` .. ``fra-213-class-5``: the regulation's one limit
    per class is the immediate-action level (stored in mm, 1 in = 25.4 mm exactly); the alert
    and intervention levels are left unset (the regulation gives none). The EN 13848 geometry
    quantities are switched off in these sets and no response quantity is checked."""
    t = load_fra_table()
    out = []
    for cls, inches in t["limit_in_by_class"].items():
        mm = round(float(inches) * float(t["mm_per_unit"]), 9)
        rule = {
            "mode": "fixed",
            "immediate_action": mm,
            "defined_in": t["unit"],
            "source": f"{t['citation']}, class {cls}: {inches:g} in ({mm:g} mm)",
            "recalled": False,
            "note": "The regulation gives one limit per class: it is the immediate-action "
            "level. Alert and intervention levels are left unset (no public source for them), "
            "so they are not checked. The value checked is the largest |mid-chord offset| of "
            "either rail (trackvib.geometry.mid_chord_offset, recordings stored dip-negative).",
        }
        off = {
            "enabled": False,
            "note": f"Not part of 49 CFR 213.63: not checked in {t['name_pattern']}".format(
                cls=cls
            ),
        }
        out.append(
            {
                "name": t["name_pattern"].format(cls=cls),
                "description": f"US Track Safety Standards, 49 CFR 213.63, class {cls} track: "
                f"deviation from uniform profile on either rail at the mid-ordinate of a 62 ft "
                f"chord at most {inches:g} in ({mm:g} mm), the immediate-action level. Only "
                "this quantity is checked; every value is the regulation's.",
                "sources": [t["citation"], *t["urls"]],
                "quantities": {
                    t["quantity"]: rule,
                    "longitudinal_level_d1_mm": dict(off),
                    "longitudinal_level_sd_mm": dict(off),
                },
            }
        )
    return out


def ensure_shipped_limit_sets(session: Session) -> list[LimitSetRow]:
    """The shipped sets (``fra_limit_sets``), each created when no set of its name exists
    (audited as made by "system"); an existing one is left as it is (an admin's edits kept)."""
    rows = []
    for data in fra_limit_sets():
        row = session.scalar(select(LimitSetRow).where(LimitSetRow.name == data["name"]))
        if row is None:
            row = LimitSetRow(**data, is_default=False, version=1)
            session.add(row)
            audit.save_version(session, row, audit.SYSTEM)
            audit.record(
                session,
                audit.SYSTEM,
                "limit_set.create",
                "limit_set",
                data["name"],
                after=audit.limit_set_state(row),
                comment="shipped limit set (fra_213_limits.json)",
            )
        rows.append(row)
    session.flush()
    return rows
