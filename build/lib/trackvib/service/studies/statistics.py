"""Monte Carlo statistics of a probabilistic study's sections, and its probabilistic alerts.

A study of ``samples: N`` (N > 1) runs the deterministic sample 0 and samples 1..N. Each
sample's windows are stitched and checked as sample 0's are; per section, run and quantity the
values of samples 1..N give mean, std, p50, p95, p99 and, per level of the limit set,
``p_exceed`` (the share of samples reaching the level's limit) with its Monte Carlo standard
error (``study.variability.statistics``). A level is raised probabilistically when p_exceed
is at or above the study's ``exceedance_probability`` (the limit set's; default
``checks.DEFAULT_EXCEEDANCE_PROBABILITY``, assumed), unless the deterministic check already
reached that level or a worse one."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from trackvib.service.alerts.lifecycle import AlertStatus
from trackvib.service.core import solver_adapter
from trackvib.service.core.models import AlertRow, CheckRow, StudyRow
from trackvib.service.limits import checks


def section_statistics(
    per_sample: list[list[checks.Check]],
) -> dict[str, dict[str, dict[str, Any]]]:
    """{section id: {quantity: statistics}} from each sample's checks (one list per sample):
    the values the checks read (a section not assessed: the worst where a wheel passed, or
    none) and the limits of each level."""
    values: dict[tuple[str, str], list[float | None]] = {}
    limits: dict[tuple[str, str], dict[str, float]] = {}
    for chks in per_sample:
        for chk in chks:
            key = (chk.section_id, chk.quantity)
            counted = chk.assessed or chk.level is not None
            values.setdefault(key, []).append(chk.value if counted else None)
            lims = {lv: float(v) for lv, v in chk.limits.items() if v is not None}
            limits.setdefault(key, lims)
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for (sid, quantity), vals in values.items():
        spec = checks.QUANTITIES[quantity]
        stats = solver_adapter.sample_statistics(vals, limits[(sid, quantity)], spec.direction)
        stats["values"] = vals
        out.setdefault(sid, {})[quantity] = stats
    return out


def probabilistic_level(stats: dict[str, Any], threshold: float) -> str | None:
    """The worst level whose p_exceed is at or above ``threshold`` (None: none)."""
    reached = [lv for lv, e in (stats.get("p_exceed") or {}).items() if e["p"] >= threshold - 1e-12]
    return checks.worst_level(reached)


def alert_text(section_id: str, quantity: str, level: str, e: dict, n: int, p: float) -> str:
    """The probabilistic alert in words, with the probability."""
    spec = checks.QUANTITIES[quantity]
    rel = "at or above" if spec.direction == "above" else "at or below"
    return (
        f"Section {section_id}: {spec.label} is {rel} the {level.replace('_', ' ')} limit "
        f"{e['limit']:.3g} {spec.unit} in {100 * e['p']:.1f} % of {n} samples "
        f"(standard error {100 * e['std_error']:.1f} %), at or above the exceedance "
        f"probability {100 * p:g} %"
    )


def raise_alerts(
    session: Session,
    study: StudyRow,
    run: int,
    stats: dict[str, dict[str, dict[str, Any]]],
    rows: list[tuple[CheckRow, checks.Check, int]],
) -> list[AlertRow]:
    """One open alert per section, quantity and level of run ``run`` whose p_exceed reaches
    the study's exceedance probability, worse than its deterministic check's level; tied to
    that check's row. ``value`` is p_exceed, ``limit`` the exceedance probability."""
    threshold = float((study.variability or {}).get("exceedance_probability") or 0.0)
    if threshold <= 0:
        return []
    out = []
    for crow, chk, r in rows:
        if r != run:
            continue
        s = stats.get(chk.section_id, {}).get(chk.quantity)
        if not s:
            continue
        det = checks.LEVELS.index(chk.level) if chk.level in checks.LEVELS else -1
        for level, e in s["p_exceed"].items():
            if e["p"] < threshold - 1e-12 or checks.LEVELS.index(level) <= det:
                continue
            row = AlertRow(
                job_id=crow.job_id,
                check_id=crow.id,
                section_id=chk.section_id,
                quantity=chk.quantity,
                level=level,
                value=e["p"],
                limit=threshold,
                unit="-",
                message=alert_text(chk.section_id, chk.quantity, level, e, s["n"], threshold),
                status=AlertStatus.OPEN.value,
                study_id=study.id,
                line_id=study.line_id,
                run_index=run,
                chainage_m=crow.chainage_m,
            )
            session.add(row)
            out.append(row)
    return out
