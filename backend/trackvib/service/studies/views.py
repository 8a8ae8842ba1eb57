"""Read models of a study: its status and progress, its sections, its stitched envelopes and
a line section's history across studies."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, defer

from trackvib.service.core import arrays
from trackvib.service.core.models import JobRow, StudyRow, utcnow
from trackvib.service.jobs.lifecycle import FINAL, JobStatus, shown_status
from trackvib.service.limits import checks
from trackvib.service.lines.sections import calibration_of

# the quantities a study's envelope endpoint serves: name -> (envelope channel, unit), every
# response quantity whose output has a per-sleeper envelope (checks.QUANTITIES, in its order)
ENVELOPES: dict[str, tuple[str, str]] = {
    q.name: (q.envelope, q.unit) for q in checks.quantities_for("response").values() if q.envelope
}


def _jobs(session: Session, study_id: int) -> list[JobRow]:
    """A study's window jobs sample by sample, run by run, window by window (the queue holds
    them window by window: create.job_order)."""
    order = (JobRow.sample_index, JobRow.run_index, JobRow.window_index, JobRow.id)
    query = select(JobRow).where(JobRow.study_id == study_id).order_by(*order)
    # each job's snapshot of the limit set is not read here (the study holds its own): a
    # 400-window study decoded 400 copies at every poll
    return list(session.scalars(query.options(defer(JobRow.limits))).all())


def _run_entry(r: int, run: dict[str, Any]) -> dict[str, Any]:
    return {
        "run": r,
        "vehicle": run["vehicle"],
        "speed_kmh": run["speed_kmh"],
        "label": run.get("label") or "",
    }


def worst_level(study: StudyRow) -> str | None:
    return checks.worst_level(s.get("level") for s in study.sections or [])


def section_rows(study: StudyRow) -> list[dict[str, Any]]:
    """The study's line sections, each with its runs (the body of GET /studies/{id}/sections)."""
    by_id: dict[str, dict[str, Any]] = {}
    for entry in study.sections or []:
        sid = entry["id"]
        item = by_id.setdefault(
            sid,
            {
                "section_id": sid,
                "label": entry.get("label") or "",
                "start_m": entry["start_m"],
                "end_m": entry["end_m"],
                "assessed": True,
                "worst_level": None,
                "runs": [],
            },
        )
        r = entry["run"]
        run = study.runs[r]
        item["runs"].append(
            {
                **{k: v for k, v in entry.items() if k not in ("id", "label", "run")},
                "run": r,
                "vehicle": run["vehicle"],
                "speed_kmh": run["speed_kmh"],
                "assessed": bool(entry.get("assessed", False)),
                "level": entry.get("level"),
            }
        )
        item["assessed"] = item["assessed"] and bool(entry.get("assessed", False))
        item["worst_level"] = checks.worst_level([item["worst_level"], entry.get("level")])
        item["probabilistic_level"] = checks.worst_level(
            [item.get("probabilistic_level"), entry.get("probabilistic_level")]
        )
    return sorted(by_id.values(), key=lambda s: s["start_m"])


def study_out(session: Session, study: StudyRow, windows: bool = False) -> dict[str, Any]:
    jobs = _jobs(session, study.id)
    done = sum(1 for j in jobs if j.status in FINAL)
    failed = [j for j in jobs if j.status == JobStatus.FAILED]
    running = [j for j in jobs if j.status == JobStatus.RUNNING]
    fraction = (done + sum(j.progress or 0.0 for j in running)) / max(len(jobs), 1)
    start, elapsed, remaining = timing(study, jobs, done)
    plan_windows = {w["index"]: w for w in study.windows}
    out = {
        "id": study.id,
        "line_id": study.line_id,
        "line_version": study.line_version,
        "calibration_id": calibration_of(session, study.line_id, study.line_version),
        "from_m": study.from_m,
        "to_m": study.to_m,
        "requested_from_m": study.margins.get("requested_from_m", study.from_m),
        "requested_to_m": study.margins.get("requested_to_m", study.to_m),
        "recording_id": study.recording_id,
        "recorded_on": study.recorded_on,
        "run_in_profile": study.margins.get("run_in_profile"),
        "unmeasured_stretches": study.margins.get("unmeasured_stretches") or [],
        "irregularity": study.irregularity,
        "runs": [_run_entry(r, run) for r, run in enumerate(study.runs)],
        "traffic": study.traffic,
        "label": study.label,
        "limit_set": study.limit_set_name,
        "limit_set_version": study.limit_set_version,
        "window_m": study.window_m,
        "margins": {k: study.margins[k] for k in ("run_in_m", "run_out_m", "basis")},
        "samples": study.samples or 1,
        "variability": study.variability,
        "status": study.status,
        "error": study.error,
        "progress": {
            "done": done,
            "total": len(jobs),
            "failed": len(failed),
            "fraction": round(min(fraction, 1.0), 4),
        },
        "failed_windows": [
            {"window": j.window_index, "run": j.run_index, "job_id": j.id, "error": j.error}
            for j in failed
        ],
        "worst_level": worst_level(study),
        "not_assessed": sorted({s["section_id"] for s in section_rows(study) if not s["assessed"]})
        if study.status in FINAL
        else [],
        "timing": {
            "created_at": study.created_at,
            "started_at": start,
            "finished_at": study.finished_at,
            "elapsed_s": elapsed,
            "remaining_s": remaining,
            "solver_s": round(_solver_seconds(session, jobs), 3),
        },
        "model_version": study.model_version,
        "submitted_by": study.submitted_by,
    }
    if windows:
        out["windows"] = [
            {
                "window": j.window_index,
                "run": j.run_index,
                "sample": j.sample_index or 0,
                **{
                    k: plan_windows.get(j.window_index, {}).get(k)
                    for k in ("from_m", "to_m", "model_from_m", "model_to_m")
                },
                "job_id": j.id,
                "status": shown_status(j),
                "progress": j.progress or 0.0,
                "error": j.error,
                "unmeasured_stretches": plan_windows.get(j.window_index, {}).get(
                    "unmeasured_stretches"
                )
                or [],
            }
            for j in jobs
        ]
    return out


def timing(
    study: StudyRow, jobs: list[JobRow], done: int
) -> tuple[datetime | None, float | None, float | None]:
    """(started_at, elapsed_s, remaining_s): from the first window's start to the end (or to
    now while the study runs), and the time left at the rate measured so far (elapsed per
    window done, times the windows not done; None before the first window has finished)."""
    started = [j.started_at for j in jobs if j.started_at is not None]
    if not started:
        return None, None, None
    start = min(started)
    if study.status in FINAL:
        ends = [j.finished_at or j.updated_at for j in jobs]
        end = study.finished_at or max(ends)
        return start, round(max((end - start).total_seconds(), 0.0), 3), 0.0
    elapsed = round(max((utcnow() - start).total_seconds(), 0.0), 3)
    remaining = round(elapsed * (len(jobs) - done) / done, 3) if done else None
    return start, elapsed, remaining


def _solver_seconds(session: Session, jobs: list[JobRow]) -> float:
    from trackvib.service.core.models import ResultRow

    ids = [j.id for j in jobs if j.status == JobStatus.SUCCEEDED]
    if not ids:
        return 0.0
    runs = session.scalars(select(ResultRow.run).where(ResultRow.job_id.in_(ids))).all()
    return float(sum((r or {}).get("solve_wall_s") or 0.0 for r in runs))


def envelope(study: StudyRow, quantity: str) -> dict[str, Any]:
    """One stitched envelope along the chainage per run."""
    channel, unit = ENVELOPES[quantity]
    runs = []
    packed = (
        arrays.Unpacked(study.envelopes, study.envelopes_index)
        if study.envelopes is not None
        else None
    )
    for r, run in enumerate(study.runs):
        x_key, v_key = f"run{r}.x_m", f"run{r}.{channel}"
        if packed is None or x_key not in packed or v_key not in packed:
            x, v = [], []
        else:
            x = [float(f"{c:.3f}") for c in packed.array(x_key).astype(float).tolist()]
            v = packed.value(v_key)
        runs.append(
            {
                "run": r,
                "vehicle": run["vehicle"],
                "speed_kmh": run["speed_kmh"],
                "chainage_m": x,
                "values": v,
            }
        )
    return {"study_id": study.id, "quantity": quantity, "unit": unit, "runs": runs}


def section_history(session: Session, line_id: str, section_id: str) -> list[dict[str, Any]]:
    """Every finished study's result for one line section, by recording date then age."""
    studies = session.scalars(
        select(StudyRow).where(StudyRow.line_id == line_id).order_by(StudyRow.id)
    ).all()
    items = []
    for st in studies:
        if st.status not in FINAL or not st.sections:
            continue
        match = [s for s in section_rows(st) if s["section_id"] == section_id]
        if not match:
            continue
        sec = match[0]
        items.append(
            {
                "study_id": st.id,
                "label": st.label,
                "status": st.status,
                "recording_id": st.recording_id,
                "recorded_on": st.recorded_on,
                "line_version": st.line_version,
                "created_at": st.created_at,
                "assessed": sec["assessed"],
                "worst_level": sec["worst_level"],
                "runs": sec["runs"],
            }
        )
    items.sort(key=lambda i: (i["recorded_on"] or "", i["created_at"]))
    return items
