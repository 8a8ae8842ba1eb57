"""The one owner of a study's status.

While its windows run, a study's status follows its window jobs (queued while none has
started, running after). When every window job has finished, :func:`settle` stitches the
windows of each run into one result per line section, checks it against the study's limit
set, raises the alerts per ``(line_id, section_id)`` and moves the study to its final status:

- succeeded: every window succeeded;
- cancelled: a cancel was asked (some windows were cancelled);
- failed: some window failed (its sections are then not assessed; the others are).

Settling is a compare-and-set on the study row, so two workers finishing the last two windows
at once settle it once. It is called after each window's outcome is stored and, as a repair
path, whenever a study is read.

Waves: a study's window jobs are stored *held*; :func:`release_waves` moves the oldest held
windows (of every study, in submission order) to the queue while studies' windows take less
than :data:`STUDY_QUEUE_SHARE` of TRACKVIB_MAX_QUEUED_JOBS and the queue has room. It is called
when a study is submitted and by the queue backend on each of its periodic passes (the embedded
supervisor, the Celery sweeper), which then notify the queue of the released ids."""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from sqlalchemy import func, select, update
from sqlalchemy.orm import Session, defer

from trackvib.service.alerts import lifecycle as alerts
from trackvib.service.core import arrays, solver_adapter
from trackvib.service.core.models import CheckRow, JobRow, ResultRow, StudyRow, utcnow
from trackvib.service.jobs import lifecycle
from trackvib.service.jobs.lifecycle import FINAL, JobStatus
from trackvib.service.jobs.store import check_row, queued_count
from trackvib.service.limits import checks
from trackvib.service.studies import inputs, statistics

log = logging.getLogger("trackvib.studies")

SETTLING = "settling"  # held only inside the settling transaction, never committed
# The part of the queue cap (TRACKVIB_MAX_QUEUED_JOBS) that studies' windows may fill at a time
# (chosen, assumed): half, so single jobs can still be submitted while a long study runs.
STUDY_QUEUE_SHARE = 0.5
WAITING = (JobStatus.HELD, JobStatus.QUEUED)


def wave_jobs(settings) -> int:
    """Most window jobs of studies waiting in the queue at a time (at least one)."""
    return max(1, int(settings.max_queued_jobs * STUDY_QUEUE_SHARE))


def release_waves(session: Session, settings) -> list[int]:
    """Release held study windows into the queue, oldest first, up to the wave size and the
    room under the queue cap. Returns the released job ids (the caller commits, then calls
    ``queue.notify_submitted`` for each)."""
    held = select(JobRow.id).where(JobRow.status == JobStatus.HELD)
    if session.scalar(held.limit(1)) is None:  # the usual pass: one indexed look
        return []
    windows = (
        session.scalar(
            select(func.count()).where(
                JobRow.status == JobStatus.QUEUED, JobRow.study_id.is_not(None)
            )
        )
        or 0
    )
    room = min(wave_jobs(settings) - windows, settings.max_queued_jobs - queued_count(session))
    if room <= 0:
        return []
    ids = session.scalars(held.order_by(JobRow.id).limit(room)).all()
    return lifecycle.release(session, list(ids))


def live_status(statuses: Sequence[str]) -> str:
    """The status of a study whose windows have not all finished, from their statuses."""
    started = any(s not in WAITING for s in statuses)
    return JobStatus.RUNNING.value if started else JobStatus.QUEUED.value


def final_status(jobs: list[JobRow]) -> str:
    statuses = {j.status for j in jobs}
    if statuses == {JobStatus.SUCCEEDED}:
        return JobStatus.SUCCEEDED.value
    if JobStatus.CANCELLED in statuses:
        return JobStatus.CANCELLED.value
    return JobStatus.FAILED.value


def settle(session: Session, study_id: int) -> str | None:
    """Bring the study's status up to date with its jobs (the caller commits). Returns the
    status, or None if the study does not exist."""
    study = session.get(StudyRow, study_id)
    if study is None:
        return None
    if study.status in FINAL:
        return study.status
    # the statuses alone until every window has finished: settling runs after each window's
    # outcome and at each poll, and loading every job row each time made a study's settling
    # grow with the square of its windows
    statuses = session.scalars(select(JobRow.status).where(JobRow.study_id == study_id)).all()
    if not statuses or any(s not in FINAL for s in statuses):
        status = live_status(statuses)
        if status != study.status:
            session.execute(
                update(StudyRow)
                .where(StudyRow.id == study_id, StudyRow.status.not_in(list(FINAL)))
                .values(status=status)
                .execution_options(synchronize_session=False)
            )
            session.refresh(study)
        return study.status
    # compare-and-set: only one caller settles
    won = session.execute(
        update(StudyRow)
        .where(StudyRow.id == study_id, StudyRow.status.not_in(list(FINAL)))
        .values(status=SETTLING)
        .execution_options(synchronize_session=False)
    ).rowcount
    session.refresh(study)
    if won != 1:
        return study.status
    query = select(JobRow).where(JobRow.study_id == study_id).options(defer(JobRow.limits))
    _finish(session, study, list(session.scalars(query).all()))
    return study.status


def _window_results(session: Session, jobs: list[JobRow]) -> dict[int, dict[str, Any]]:
    """Window index -> {"sections", "summary", "envelopes", "run"} of the succeeded jobs."""
    out = {}
    for job in jobs:
        if job.status != JobStatus.SUCCEEDED:
            continue
        row = session.get(ResultRow, job.id)
        if row is None:
            continue
        env = arrays.Unpacked(row.envelopes, row.envelopes_index)
        out[job.window_index] = {
            "job_id": job.id,
            "sections": row.sections,
            "summary": row.summary,
            "run": row.run,
            "envelopes": {name: env.value(name) for name in env.names},
        }
    return out


# the chainage of a check's worst value: the section's own *_at_m key, else the envelope's
# largest value inside the section (a limit from above); both from the quantity's output
AT_KEYS = {q.name: q.at for q in checks.quantities_for("response").values() if q.at}
ENVELOPE_OF = {
    q.name: q.envelope
    for q in checks.quantities_for("response").values()
    if q.envelope and q.direction == "above"
}


def _chainage_of(quantity: str, sec: dict[str, Any], env: dict[str, np.ndarray]) -> float | None:
    """Where a check's worst value lies, m: the section's own *_at_m key, else the first
    largest value of the quantity's envelope inside ``[start_m, end_m)`` of the section
    (``env``: ``numeric_envelopes``, x_m ascending)."""
    at = sec.get(AT_KEYS.get(quantity, ""))
    if isinstance(at, int | float):
        return float(at)
    x = env.get("x_m")
    values = env.get(ENVELOPE_OF.get(quantity, ""))
    if x is None or values is None or not x.size:
        return None
    lo, hi = np.searchsorted(x, [sec["start_m"], sec["end_m"]], side="left")
    part = values[lo:hi]
    if not part.size or np.isnan(part).all():
        return None
    return float(x[lo + int(np.nanargmax(part))])


def numeric_envelopes(env: dict[str, Any]) -> dict[str, np.ndarray]:
    """A run's stitched envelopes as float arrays (a missing value: NaN), read once per run
    instead of walking the lists for every check (100 km: 2,800 checks of 166,000 sleepers)."""
    return {
        name: np.array([np.nan if v is None else v for v in values], dtype=float)
        for name, values in env.items()
        if isinstance(values, list)
    }


def _window_job(windows, jobs: list[JobRow], chainage: float | None, sec: dict) -> int:
    """The window job whose own stretch holds ``chainage`` (else the section's start)."""
    x = sec["start_m"] if chainage is None else chainage
    for w in windows:
        if w.from_m <= x < w.to_m or (x == w.to_m and w is windows[-1]):
            for j in jobs:
                if j.window_index == w.index:
                    return j.id
    return jobs[0].id


def _finish(session: Session, study: StudyRow, jobs: list[JobRow]) -> None:
    windows = solver_adapter.study_windows(study.windows)
    line_sections = study_sections(session, study)
    stitched_sections: list[dict[str, Any]] = []
    envelopes: dict[str, Any] = {}
    primary, drawn, by_run, by_sample = _group_jobs(jobs)
    rows: list[tuple[CheckRow, checks.Check, int]] = []
    run_stats: dict[int, dict[str, dict[str, Any]]] = {}
    for r, run in enumerate(study.runs):
        run_jobs = by_run.get(r, [])
        results = _window_results(session, run_jobs)
        sections, env = solver_adapter.stitch_study_run(windows, line_sections, results)
        summary = _run_summary(results, run)
        stats = run_stats[r] = (
            _sample_statistics(session, study, windows, line_sections, by_sample, r, drawn)
            if primary == 0 and drawn
            else {}
        )
        for name, values in env.items():
            envelopes[f"run{r}.{name}"] = values
        run_of = _RunChecks(study, windows, run_jobs, r, summary, env, stats, primary)
        stitched_sections += [run_of.entry(session, sec, rows) for sec in sections]
    session.flush()
    _raise_alerts(session, study, rows, run_stats)
    blob, index = arrays.pack(envelopes)
    study.sections = stitched_sections
    study.envelopes, study.envelopes_index = blob, index
    study.status = final_status(jobs)
    failed = [j for j in jobs if j.status == JobStatus.FAILED]
    study.error = (
        None
        if not failed
        else f"{len(failed)} of {len(jobs)} windows failed; their sections are not assessed"
    )
    study.finished_at = utcnow()
    session.flush()


def _group_jobs(
    jobs: list[JobRow],
) -> tuple[int, list[int], dict[int, list[JobRow]], dict[tuple[int, int], list[JobRow]]]:
    """The sample shown and checked (the deterministic sample 0, or the one sample re-run),
    the drawn samples (1..N give the statistics, studies/statistics.py), the primary sample's
    jobs per run and the jobs per (run, sample)."""
    samples = sorted({j.sample_index or 0 for j in jobs})
    primary, drawn = samples[0], [k for k in samples if k != 0]
    by_run: dict[int, list[JobRow]] = {}
    by_sample: dict[tuple[int, int], list[JobRow]] = {}
    for job in jobs:
        k = job.sample_index or 0
        by_sample.setdefault((job.run_index or 0, k), []).append(job)
        if k == primary:
            by_run.setdefault(job.run_index or 0, []).append(job)
    return primary, drawn, by_run, by_sample


@dataclass(frozen=True)
class _RunChecks:
    """One run of a settling study: its stitched summary and envelopes, the sample
    statistics per section and the window jobs the check rows point to."""

    study: StudyRow
    windows: Any
    run_jobs: list[JobRow]
    r: int
    summary: dict[str, Any]
    env: dict[str, Any]
    stats: dict[str, dict[str, Any]]
    primary: int

    @cached_property
    def env_numeric(self) -> dict[str, np.ndarray]:
        return numeric_envelopes(self.env)

    def entry(
        self, session: Session, sec: dict[str, Any], rows: list[tuple[CheckRow, checks.Check, int]]
    ) -> dict[str, Any]:
        """The study's entry of stitched section ``sec``: its level, checks (a check row added
        for each, also appended to ``rows``) and, with samples, its statistics."""
        study, r, env = self.study, self.r, self.env
        as_result = {**sec, "id": sec["section_id"]}
        chks = checks.evaluate(self.summary, [as_result], study.limits or {}, env)
        entry = {k: v for k, v in as_result.items() if k != "section_id"}
        entry |= {"run": r, "level": checks.worst_level(c.level for c in chks), "checks": []}
        if study.variability is not None:
            entry["sample"] = self.primary
        if self.stats:
            entry["statistics"] = self.stats.get(sec["section_id"], {})
            threshold = float((study.variability or {}).get("exceedance_probability") or 1)
            entry["probabilistic_level"] = checks.worst_level(
                statistics.probabilistic_level(s, threshold) for s in entry["statistics"].values()
            )
        for chk in chks:
            at = _chainage_of(chk.quantity, sec, self.env_numeric)
            crow = check_row(
                chk,
                _window_job(self.windows, self.run_jobs, at, sec),
                study_id=study.id,
                line_id=study.line_id,
                run_index=r,
                chainage_m=at,
            )
            session.add(crow)
            rows.append((crow, chk, r))
            entry["checks"].append(_check_entry(chk, at))
        return entry


def _check_entry(chk: checks.Check, at: float | None) -> dict[str, Any]:
    """A check as a section entry of the study lists it (``at``: its chainage, m)."""
    return {
        "quantity": chk.quantity,
        "value": chk.value,
        "unit": chk.unit,
        "level": chk.level,
        "limits": chk.limits,
        "assessed": chk.assessed,
        "chainage_m": at,
        "note": chk.note,
    }


def _raise_alerts(
    session: Session,
    study: StudyRow,
    rows: list[tuple[CheckRow, checks.Check, int]],
    run_stats: dict[int, dict[str, dict[str, Any]]],
) -> None:
    """Raise the alerts of the study's check rows and of its sample statistics, each naming
    the line, the study, the run and (a check's) the chainage."""
    for crow, chk, r in rows:
        for alert in alerts.raise_alerts(session, crow.job_id, [(crow, chk)]):
            alert.study_id, alert.line_id = study.id, study.line_id
            alert.run_index, alert.chainage_m = r, crow.chainage_m
            where = "" if crow.chainage_m is None else f" at {crow.chainage_m:.1f} m"
            alert.message = (
                f"{alert.message}{where} (line {study.line_id}, study {study.id}, "
                f"{study.runs[r].get('label') or ''})"
            )
    for r, stats in run_stats.items():
        for alert in statistics.raise_alerts(session, study, r, stats, rows):
            alert.message = (
                f"{alert.message} (line {study.line_id}, study {study.id}, "
                f"{study.runs[r].get('label') or ''})"
            )


def _sample_statistics(
    session: Session,
    study: StudyRow,
    windows,
    line_sections: list[dict[str, Any]],
    by_sample: dict[tuple[int, int], list[JobRow]],
    run: int,
    drawn: list[int],
) -> dict[str, dict[str, Any]]:
    """{section id: {quantity: statistics}} of run ``run`` over the drawn samples: each
    sample's windows stitched and checked as the deterministic ones are."""
    per_sample = []
    for k in drawn:
        results = _window_results(session, by_sample.get((run, k), []))
        sections, env = solver_adapter.stitch_study_run(windows, line_sections, results)
        summary = _run_summary(results, study.runs[run])
        as_results = [{**sec, "id": sec["section_id"]} for sec in sections]
        per_sample.append(checks.evaluate(summary, as_results, study.limits or {}, env))
    return statistics.section_statistics(per_sample)


def sample_envelopes(session: Session, study: StudyRow) -> list[dict[int, dict[str, Any]]]:
    """A probabilistic study's drawn samples 1..N in order, each ``{run: stitched envelopes}``
    (``{"x_m": [...], channel: [...]}``, as sample 0's are stored) stitched again from the
    sample's window results; empty for a deterministic study or a sample re-run alone."""
    jobs = list(
        session.scalars(select(JobRow).where(JobRow.study_id == study.id).order_by(JobRow.id))
    )
    primary, drawn, _, by_sample = _group_jobs(jobs)
    if primary != 0 or not drawn:
        return []
    windows = solver_adapter.study_windows(study.windows)
    line_sections = study_sections(session, study)
    out = []
    for k in drawn:
        runs = {}
        for r in range(len(study.runs)):
            results = _window_results(session, by_sample.get((r, k), []))
            runs[r] = solver_adapter.stitch_study_run(windows, line_sections, results)[1]
        out.append(runs)
    return out


def _run_summary(results: dict[int, dict[str, Any]], run: dict[str, Any]) -> dict[str, Any]:
    """What the EN 14363 check needs of a run: its speed and static wheel loads."""
    static: list[float] = []
    for res in results.values():
        static = list((res.get("summary") or {}).get("static_wheel_loads_kN") or [])
        if static:
            break
    return {"max_speed_kmh": float(run["speed_kmh"]), "static_wheel_loads_kN": static}


def study_sections(session: Session, study: StudyRow) -> list[dict[str, Any]]:
    """The line sections the study reports: those of its line version in its range."""
    line = inputs.line_version(session, study.line_id, study.line_version)
    return [s for s in line.sections if s["end_m"] > study.from_m and s["start_m"] < study.to_m]


def settle_quietly(factory, study_id: int) -> None:
    """settle() in its own transaction, for the worker after a window's outcome: a failure is
    logged, not raised (reading the study settles it later)."""
    from trackvib.service.core.db import session_scope

    try:
        with session_scope(factory) as s:
            settle(s, study_id)
    except Exception:
        log.exception("settling study %s failed (it is settled when next read)", study_id)
