"""Database access of a line's sections across jobs and studies (scopes, the overview, the
checks, the calibration a version came from). Every function takes a Session; callers own the
transaction."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.service.alerts.lifecycle import AlertStatus
from trackvib.service.core.models import (
    AlertRow,
    CheckRow,
    JobRow,
    JobSectionRow,
    LineVersionRow,
    ScenarioRow,
)
from trackvib.service.jobs.store import not_assessed_entry
from trackvib.service.limits import checks

# ---- sections and alerts -----------------------------------------------------------------


@dataclass(frozen=True)
class SectionScope:
    """What the alerts review groups by: a line section ``(line_id, section_id)``, or an
    ad-hoc job's own section ``(job_id, section_id)``, never merged with another job's."""

    section_id: str
    line_id: str | None = None
    job_id: int | None = None

    def checks_clause(self):
        if self.line_id is not None:
            return (CheckRow.line_id == self.line_id, CheckRow.section_id == self.section_id)
        return (
            CheckRow.job_id == self.job_id,
            CheckRow.section_id == self.section_id,
            CheckRow.study_id.is_(None),
        )

    def alerts_clause(self):
        if self.line_id is not None:
            return (AlertRow.line_id == self.line_id, AlertRow.section_id == self.section_id)
        return (
            AlertRow.job_id == self.job_id,
            AlertRow.section_id == self.section_id,
            AlertRow.study_id.is_(None),
        )


def latest_line_version(session: Session, line_id: str) -> LineVersionRow | None:
    """The newest version of a line (None: no such line)."""
    return session.scalars(
        select(LineVersionRow)
        .where(LineVersionRow.line_id == line_id)
        .order_by(LineVersionRow.version.desc())
        .limit(1)
    ).first()


def calibration_of(session: Session, line_id: str, version: int) -> int | None:
    """The calibration version ``version`` of line ``line_id`` was written from (None: it was
    not calibrated, or there is no such version)."""
    return session.scalar(
        select(LineVersionRow.calibration_id).where(
            LineVersionRow.line_id == line_id, LineVersionRow.version == version
        )
    )


def _start_of(sections: Any, section_id: str) -> float:
    """The start chainage of ``section_id`` in a list of section dicts (inf: not listed)."""
    for sec in sections or []:
        if isinstance(sec, dict) and sec.get("id") == section_id:
            start = sec.get("start_m")
            if isinstance(start, int | float) and not isinstance(start, bool):
                return float(start)
    return float("inf")


def list_section_scopes(session: Session, section_id: str | None = None) -> list[SectionScope]:
    """Every line section a study checked (by line, then chainage: the section's start in the
    line's newest version), then every ad-hoc job's section (newest job first, then the
    section's start in the job's scenario). Ties, and sections not found, go by id."""
    lq = select(CheckRow.line_id, CheckRow.section_id).where(CheckRow.line_id.is_not(None))
    jq = (
        select(JobSectionRow.job_id, JobSectionRow.section_id)
        .join(JobRow, JobRow.id == JobSectionRow.job_id)
        .where(JobRow.study_id.is_(None))
    )
    if section_id is not None:
        lq = lq.where(CheckRow.section_id == section_id)
        jq = jq.where(JobSectionRow.section_id == section_id)
    lines = session.execute(lq.distinct().order_by(CheckRow.line_id, CheckRow.section_id)).all()
    jobs = session.execute(jq.order_by(JobSectionRow.job_id.desc(), JobSectionRow.section_id)).all()
    line_sections: dict[str, Any] = {}
    for lid in {lid for lid, _ in lines}:
        row = latest_line_version(session, lid)
        line_sections[lid] = row.sections if row is not None else []
    # one query for the scenarios of every listed job, not one job and scenario load each
    job_ids = {jid for jid, _ in jobs}
    scenarios = (
        session.execute(
            select(JobRow.id, ScenarioRow.data)
            .join(ScenarioRow, ScenarioRow.id == JobRow.scenario_id)
            .where(JobRow.id.in_(job_ids))
        ).all()
        if job_ids
        else []
    )
    job_sections: dict[int, Any] = {jid: (data or {}).get("sections") for jid, data in scenarios}
    lines = sorted(lines, key=lambda r: (r[0], _start_of(line_sections[r[0]], r[1]), r[1]))
    jobs = sorted(jobs, key=lambda r: (-r[0], _start_of(job_sections.get(r[0]), r[1]), r[1]))
    return [SectionScope(sid, line_id=lid) for lid, sid in lines] + [
        SectionScope(sid, job_id=jid) for jid, sid in jobs
    ]


def find_section_scope(
    session: Session, section_id: str, line_id: str | None, job_id: int | None
) -> SectionScope | None:
    """The scope asked for; without one, the newest scope that has this section id."""
    scopes = list_section_scopes(session, section_id)
    if line_id is not None:
        scopes = [s for s in scopes if s.line_id == line_id]
    if job_id is not None:
        scopes = [s for s in scopes if s.job_id == job_id]
    if not scopes:
        return None
    if line_id is None and job_id is None:

        def newest(scope: SectionScope) -> int:
            return session.scalar(select(func.max(CheckRow.id)).where(*scope.checks_clause())) or 0

        return max(scopes, key=newest)
    return scopes[0]


def section_overview(session: Session, scope: SectionScope) -> dict[str, Any]:
    """One group of the alerts review: its worst unresolved level, its newest job, and whether
    its newest check was assessed."""
    sid = scope.section_id
    open_levels = session.scalars(
        select(AlertRow.level).where(
            *scope.alerts_clause(), AlertRow.status != AlertStatus.RESOLVED
        )
    ).all()
    worst = checks.worst_level(open_levels)
    last_check = session.scalars(
        select(CheckRow)
        .where(*scope.checks_clause())
        .order_by(CheckRow.created_at.desc(), CheckRow.id.desc())
        .limit(1)
    ).first()
    last_job_id = (
        scope.job_id
        if scope.job_id is not None
        else (None if last_check is None else last_check.job_id)
    )
    last = None if last_job_id is None else session.get(JobRow, last_job_id)
    not_assessed_by_last = None
    if last_check is not None and not last_check.assessed:
        not_assessed_by_last = {
            "job_id": last_check.job_id,
            "recording_id": last_check.recording_id,
            **not_assessed_entry(
                sid, last_check.covered_from_m, last_check.covered_to_m, last_check.note
            ),
        }
    label, start_m, end_m = _section_place(session, scope, last)
    return {
        "id": sid,
        "label": label,
        "line_id": scope.line_id,
        "job_id": scope.job_id,
        "study_id": None if last_check is None else last_check.study_id,
        "start_m": start_m,
        "end_m": end_m,
        "worst_open_level": worst,
        "open_alerts": len(open_levels),
        "not_assessed": not_assessed_by_last,
        "last_job": None
        if last is None
        else {
            "id": last.id,
            "status": last.status,
            "label": last.label,
            "created_at": last.created_at,
        },
    }


def _section_place(
    session: Session, scope: SectionScope, last: JobRow | None
) -> tuple[str, float | None, float | None]:
    """(label, start_m, end_m) of a scope's section: from the line's newest version, or from
    the ad-hoc job's scenario."""
    if scope.line_id is not None:
        row = latest_line_version(session, scope.line_id)
        for sec in (row.sections if row is not None else None) or []:
            if sec.get("id") == scope.section_id:
                return str(sec.get("label") or ""), sec.get("start_m"), sec.get("end_m")
        return "", None, None
    label = session.scalars(
        select(JobSectionRow.label).where(
            JobSectionRow.job_id == scope.job_id, JobSectionRow.section_id == scope.section_id
        )
    ).first()
    start = end = None
    if last is not None:
        for sec in (last.scenario.data or {}).get("sections") or []:
            if isinstance(sec, dict) and sec.get("id") == scope.section_id:
                start, end = sec.get("start_m"), sec.get("end_m")
                break
    return label or "", start, end


def list_checks(
    session: Session,
    *,
    section: str | None = None,
    job_id: int | None = None,
    scope: SectionScope | None = None,
    limit: int | None = None,
    offset: int = 0,
) -> tuple[list[CheckRow], int]:
    q = select(CheckRow)
    if scope is not None:
        q = q.where(*scope.checks_clause())
    if section is not None:
        q = q.where(CheckRow.section_id == section)
    if job_id is not None:
        q = q.where(CheckRow.job_id == job_id)
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    q = (
        q.order_by(CheckRow.created_at.desc(), CheckRow.id.desc())
        if job_id is None
        else q.order_by(CheckRow.id)
    )
    if limit is not None:
        q = q.limit(limit).offset(offset)
    return list(session.scalars(q).all()), total
