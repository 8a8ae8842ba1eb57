"""A study's per-section table (issue 18 item 13): for each line section the worst value over
the runs of every result quantity the service checks (the ``checks.QUANTITIES`` registry that
``GET /quantities`` serves, those with ``applies_to == "response"``), and a coverage note; as
fields of ``GET /studies/{id}/sections`` and as the CSV of ``GET /studies/{id}/sections.csv``."""

from __future__ import annotations

import csv
import io
from typing import Any

from trackvib.service.core.csv_cells import text_cell
from trackvib.service.limits import checks
from trackvib.service.studies.report import km
from trackvib.solver.outputs import MAX_WHEEL_FORCE

CSV_HEAD = ["section_id", "label", "from", "to", "start_m", "end_m"]
CSV_TAIL = ["worst_level", "assessed", "coverage_note"]


def columns() -> list[checks.QuantitySpec]:
    """The table's quantity columns, in the registry's order."""
    return list(checks.quantities_for("response").values())


def worst_values(runs: list[dict[str, Any]]) -> dict[str, float | None]:
    """Quantity name -> the worst of the runs' values (largest for a limit from above,
    smallest for one from below); None when no run has one."""
    out: dict[str, float | None] = {}
    for q in columns():
        vals = [r[q.source] for r in runs if r.get(q.source) is not None]
        out[q.name] = (max if q.direction == "above" else min)(vals) if vals else None
    return out


def coverage_note(item: dict[str, Any]) -> str:
    """ "assessed" (every run's wheels passed the whole section), else "not assessed: " and per
    run not assessed whether no wheel reached the section or it was partly covered."""
    if item["assessed"]:
        return "assessed"
    parts = []
    for run in item["runs"]:
        if run.get("assessed"):
            continue
        reached = bool(run.get("pieces")) and run.get(MAX_WHEEL_FORCE.key) is not None
        parts.append(f"run {run['run'] + 1} {'partly covered' if reached else 'not reached'}")
    return "not assessed: " + ("; ".join(parts) if parts else "no run")


def with_table_fields(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The sections of ``views.section_rows`` with ``values`` and ``coverage_note`` added."""
    return [
        {**item, "values": worst_values(item["runs"]), "coverage_note": coverage_note(item)}
        for item in items
    ]


def to_csv(items: list[dict[str, Any]]) -> str:
    """The table as CSV (items from ``with_table_fields``): chainage in km+m and in metres,
    values in the quantities' units (their names carry them), blank where there is none; the
    text cells (id, label, km+m, level, note) through ``csv_cells.text_cell``."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = [q.name for q in columns()]
    w.writerow([*CSV_HEAD, *names, *CSV_TAIL])
    for it in items:
        w.writerow(
            [
                text_cell(it["section_id"]),
                text_cell(it["label"]),
                text_cell(km(it["start_m"])),
                text_cell(km(it["end_m"])),
                repr(float(it["start_m"])),
                repr(float(it["end_m"])),
                *("" if it["values"][n] is None else repr(float(it["values"][n])) for n in names),
                text_cell(it["worst_level"] or ""),
                "true" if it["assessed"] else "false",
                text_cell(it["coverage_note"]),
            ]
        )
    return buf.getvalue()
