"""The default limit set: read from ``trackvib/data/default_limits.json`` and kept in step with
it. A quantity added to the registry (checks.QUANTITIES) and to the JSON file reaches an
installed database on the next start; the admin's edits to the default set are kept."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service import audit
from trackvib.service.models import LimitSetRow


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
