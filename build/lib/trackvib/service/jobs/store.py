"""Database access of the jobs: create, list, count, and store a result with its checks. Every
function takes a Session; callers own the transaction."""

from __future__ import annotations

from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.service.core import arrays
from trackvib.service.core.models import (
    CheckRow,
    JobRow,
    JobSectionRow,
    LimitSetRow,
    ResultRow,
    ScenarioRow,
)
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import JOB_STATUSES, JobStatus
from trackvib.service.limits import checks

LEVEL_RANK = {lv: i for i, lv in enumerate(checks.LEVELS)}


# ---- jobs --------------------------------------------------------------------------------


def create_job(
    session: Session,
    *,
    scenario: dict[str, Any],
    cost: dict[str, Any],
    limit_set: LimitSetRow,
    label: str | None,
    max_attempts: int,
    submitted_by: str | None = None,
    study: tuple[int, int, int] | None = None,
    sample: int | None = None,
    held: bool = False,
) -> JobRow:
    """A queued job and its scenario row; ``study`` = (study id, window, run) for a window
    of a line study; ``held``: stored held, not queued (a study's window waits for its wave,
    service/studies/settle.py releases it)."""
    srow = ScenarioRow(
        data=scenario,
        dofs=cost.get("dofs"),
        steps=cost.get("steps"),
        expected_seconds=cost.get("expected_seconds"),
    )
    session.add(srow)
    session.flush()
    job = JobRow(
        scenario_id=srow.id,
        limit_set_name=limit_set.name,
        limits=limit_set.quantities,
        limit_set_version=limit_set.version,
        label=label,
        status=(JobStatus.HELD if held else JobStatus.QUEUED).value,
        progress=0.0,
        attempts=0,
        max_attempts=max_attempts,
        expected_seconds=cost.get("expected_seconds"),
        submitted_by=submitted_by,
    )
    if study is not None:
        job.study_id, job.window_index, job.run_index = study
        job.sample_index = sample
    job.scenario = srow
    seen: set[str] = set()
    for sec in scenario.get("sections") or []:
        sid = str(sec.get("id", "")) if isinstance(sec, dict) else ""
        if sid and sid not in seen:
            seen.add(sid)
            job.sections.append(JobSectionRow(section_id=sid, label=str(sec.get("label") or "")))
    session.add(job)
    session.flush()
    return job


def queued_jobs_of(session: Session, user: str) -> int:
    """How many queued jobs ``user`` submitted."""
    return int(
        session.scalar(
            select(func.count())
            .select_from(JobRow)
            .where(JobRow.submitted_by == user, JobRow.status == JobStatus.QUEUED.value)
        )
        or 0
    )


def list_jobs(
    session: Session,
    *,
    status: str | None,
    section: str | None,
    label: str | None,
    limit: int,
    offset: int,
    study_id: int | None = None,
    kind: str = "simulation",
) -> tuple[list[JobRow], int]:
    """Ad-hoc jobs, or (``study_id``) that study's window jobs, of ``kind``; newest first."""
    q = select(JobRow).where(
        JobRow.study_id.is_(None) if study_id is None else JobRow.study_id == study_id,
        JobRow.kind == kind,
    )
    if status:  # as shown: a running job whose lease ran out is listed as queued
        q = q.where(lifecycle.shown_status_clause(status))
    if label:
        # Case-insensitive substring match; % and _ in the text are literal.
        pattern = label.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")
        q = q.where(JobRow.label.ilike(f"%{pattern}%", escape="\\"))
    if section:
        q = q.where(
            JobRow.id.in_(select(JobSectionRow.job_id).where(JobSectionRow.section_id == section))
        )
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(JobRow.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), total


def worst_levels(session: Session, job_ids: list[int]) -> dict[int, str]:
    """Highest check level per job (jobs without a flagged check are left out)."""
    if not job_ids:
        return {}
    rows = session.execute(
        select(CheckRow.job_id, CheckRow.level)
        .where(CheckRow.job_id.in_(job_ids), CheckRow.level.is_not(None))
        .distinct()
    ).all()
    out: dict[int, str] = {}
    for job_id, level in rows:
        if LEVEL_RANK.get(level, -1) > LEVEL_RANK.get(out.get(job_id, ""), -1):
            out[job_id] = level
    return out


def not_assessed(session: Session, job_ids: list[int]) -> dict[int, list[dict[str, Any]]]:
    """Sections each job did not assess (its run did not load the whole section), with the
    covered stretch: {job_id: [{section_id, covered_from_m, covered_to_m, text}]}."""
    if not job_ids:
        return {}
    rows = session.execute(
        select(
            CheckRow.job_id,
            CheckRow.section_id,
            CheckRow.covered_from_m,
            CheckRow.covered_to_m,
            CheckRow.note,
        )
        .where(CheckRow.job_id.in_(job_ids), CheckRow.assessed.is_(False))
        .order_by(CheckRow.job_id, CheckRow.id)
    ).all()
    out: dict[int, list[dict[str, Any]]] = {}
    for job_id, sid, a, b, note in rows:
        seen = out.setdefault(job_id, [])
        if any(e["section_id"] == sid for e in seen):
            continue
        seen.append(not_assessed_entry(sid, a, b, note))
    return out


def not_assessed_entry(
    section_id: str, covered_from_m: float | None, covered_to_m: float | None, note: str
) -> dict[str, Any]:
    """{section_id, covered_from_m, covered_to_m, text}; text like "S9 (covered up to 76.7 m)"
    (the coverage words are the first part of the check's note)."""
    coverage = checks.coverage_from_note(note) or checks.coverage_text(
        {"covered_from_m": covered_from_m, "covered_to_m": covered_to_m}
    )
    return {
        "section_id": section_id,
        "covered_from_m": covered_from_m,
        "covered_to_m": covered_to_m,
        "text": checks.not_assessed_text(section_id, coverage),
    }


def job_counts(session: Session) -> dict[str, int]:
    """Jobs per status as shown (a running job whose lease ran out counts as queued)."""
    rows = session.execute(select(JobRow.status, func.count()).group_by(JobRow.status)).all()
    out = {s: 0 for s in JOB_STATUSES}
    out.update({s: n for s, n in rows})
    stalled = session.scalar(select(func.count()).where(lifecycle.stalled_clause())) or 0
    out["running"] -= stalled
    out["queued"] += stalled
    return out


def queued_count(session: Session) -> int:
    """Jobs waiting in the queue (status queued)."""
    return session.scalar(select(func.count()).where(JobRow.status == "queued")) or 0


def check_row(chk: checks.Check, job_id: int | None, **scope: Any) -> CheckRow:
    """The row of one check of job ``job_id``; ``scope``: a line study's ``study_id``,
    ``line_id``, ``run_index`` and ``chainage_m``, or a recording's ``recording_id`` (with
    ``job_id`` None), ``line_id`` and ``chainage_m``."""
    return CheckRow(
        job_id=job_id,
        section_id=chk.section_id,
        quantity=chk.quantity,
        unit=chk.unit,
        direction=chk.direction,
        value=chk.value,
        limits={**chk.limits, **chk.extra},
        level=chk.level,
        note=chk.note,
        assessed=chk.assessed,
        covered_from_m=chk.covered_from_m,
        covered_to_m=chk.covered_to_m,
        **scope,
    )


def store_result(
    session: Session,
    job: JobRow,
    result: dict[str, Any],
    flat_histories: dict[str, Any],
    *,
    evaluate: bool = True,
) -> list[tuple[CheckRow, checks.Check]]:
    """Add a job's result and (``evaluate``) its check rows, and the result's section ids to
    the job. Returns (row, check) pairs, from which alerts are raised. Changes no status."""
    summary = result.get("summary") or {}
    sections = result.get("sections") or []
    env_blob, env_index = arrays.pack(result.get("envelopes") or {})
    hist_blob, hist_index = arrays.pack(flat_histories)
    session.add(
        ResultRow(
            job_id=job.id,
            summary=summary,
            sections=sections,
            run=result.get("run") or {},
            inputs=arrays.pack_json(result.get("inputs") or {}),
            envelopes=env_blob,
            envelopes_index=env_index,
            histories=hist_blob,
            histories_index=hist_index,
        )
    )
    known = {s.section_id for s in job.sections}
    for sec in sections:
        sid = str(sec.get("id", ""))
        if sid and sid not in known:
            known.add(sid)
            job.sections.append(JobSectionRow(section_id=sid, label=str(sec.get("label") or "")))
    stored: list[tuple[CheckRow, checks.Check]] = []
    if not evaluate:
        session.flush()
        return stored
    for chk in checks.evaluate(summary, sections, job.limits or {}, result.get("envelopes")):
        crow = check_row(chk, job.id)
        session.add(crow)
        stored.append((crow, chk))
    session.flush()
    return stored
