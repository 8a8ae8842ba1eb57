"""Submitting a study: plan its windows, check each window x run scenario with the solver,
then store the study and one held job per window x run, in one transaction (the queue takes
them in waves: studies/settle.py ``release_waves``)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from sqlalchemy.orm import Session

from trackvib.service import crud, lines, solver_adapter
from trackvib.service.errors import RefusalError, detail_item
from trackvib.service.jobs.calibration import calibration
from trackvib.service.models import LimitSetRow, StudyRow
from trackvib.service.request_checks import check_scenario, limit_set_or_422
from trackvib.service.studies import inputs, settle
from trackvib.service.studies.schemas import DEFAULT_RUN_IN_PROFILE, StudyCreate


@dataclass(frozen=True)
class Planned:
    """A checked study, ready to store: its plan, every window x run scenario and costs."""

    line: inputs.LineInput
    recording: inputs.RecordingInput | None
    plan: Any  # solver_adapter.StudyPlan
    scenarios: dict[tuple[int, int], tuple[dict, dict]]  # (window, run) -> (scenario, cost)
    limit_set: LimitSetRow | None
    from_m: float  # the range, widened to whole sections
    to_m: float
    run_in_profile: str | None = None  # beyond the recording (None: no recording)
    # per window index, and merged: where the windows model rail beyond the recording
    unmeasured: dict[int, list[dict[str, float]]] = field(default_factory=dict)
    unmeasured_stretches: list[dict[str, float]] = field(default_factory=list)

    @property
    def solver_seconds(self) -> float:
        return sum(cost["expected_seconds"] for _, cost in self.scenarios.values())


def run_label(run: dict[str, Any]) -> str:
    """A run in words: "manchester-coach at 120 km/h"."""
    vehicle = run["vehicle"] if isinstance(run["vehicle"], str) else "custom vehicle"
    return run.get("label") or f"{vehicle} at {run['speed_kmh']:g} km/h"


def plan(session: Session, body: StudyCreate, settings) -> Planned:
    """Everything a study needs, checked; raises a 404/409/422 naming the field at fault."""
    lines.refuse_archived(session, body.line_id, ["body", "line_id"])
    line = inputs.line_version(session, body.line_id, body.line_version)
    recording = None
    if body.recording_id is not None:
        recording = inputs.recording(session, body.recording_id, line.line_id)
    limit_set = limit_set_or_422(session, body.limit_set)
    from_m, to_m = inputs.whole_sections(line, body.from_m, body.to_m)
    runs = [r.model_dump(exclude_none=True) for r in body.runs]
    try:
        study_plan = solver_adapter.plan_study(
            line.track,
            line.sections,
            [(r["vehicle"], r["speed_kmh"]) for r in runs],
            from_m,
            to_m,
            body.window_m,
        )
    except solver_adapter.ScenarioInvalidError as err:
        raise _invalid(err, ["body"]) from err
    profile: Any = None
    run_in, unmeasured = None, ({}, [])
    if recording is not None:
        profile = inputs.recording_profile(session, recording.id)
        inputs.recording_covers(line, recording, profile[0], from_m, to_m)
        run_in = body.run_in_profile or DEFAULT_RUN_IN_PROFILE
        unmeasured = solver_adapter.study_unmeasured(study_plan.windows, profile, run_in)
    elif body.irregularity is not None:
        # the solver evaluates the seeded PSD components at the true chainage: every window
        # meets the same rail
        profile = body.irregularity.model_dump()
    scenarios: dict[tuple[int, int], tuple[dict, dict]] = {}
    for r, run in enumerate(runs):
        for w in study_plan.windows:
            try:
                data = solver_adapter.study_window_scenario(
                    w, line.track, line.sections, run["vehicle"], run["speed_kmh"], profile, r,
                    run_in,
                )  # fmt: skip
            except solver_adapter.ScenarioInvalidError as err:
                raise _invalid(err, ["body"]) from err
            scenarios[(w.index, r)] = check_scenario(data, settings, ["body", "runs", r])
    per_window, stretches = unmeasured
    return Planned(
        line, recording, study_plan, scenarios, limit_set, from_m, to_m,
        run_in_profile=run_in, unmeasured=per_window, unmeasured_stretches=stretches,
    )  # fmt: skip


def _invalid(err: solver_adapter.ScenarioInvalidError, loc: list) -> RefusalError:
    return RefusalError(
        422,
        [
            detail_item(str(e.get("msg", "")), [*loc, *list(e.get("loc") or [])], "study_error")
            for e in err.errors
        ],
    )


def estimate(session: Session, planned: Planned, settings) -> dict[str, Any]:
    """The body of ``POST /studies/estimate``: the plan, and its wall time on this service's
    workers at the rate measured on its recent jobs (jobs/calibration.py)."""
    workers = max(int(settings.workers), 1)
    windows = len(planned.plan.windows)
    jobs = len(planned.scenarios)
    cal = calibration(session)
    # the slowest worker's share: whole jobs are spread over the workers
    per_job = sorted((c["expected_seconds"] for _, c in planned.scenarios.values()), reverse=True)
    loads = [0.0] * workers
    for t in per_job:
        loads[loads.index(min(loads))] += t
    return {
        "windows": windows,
        "jobs": jobs,
        "expected_seconds": round(cal.seconds(max(loads)), 3),
        "solver_seconds": round(planned.solver_seconds, 3),
        "calibration": cal.to_dict(),
        "wave_jobs": settle.wave_jobs(settings),
        "workers": workers,
        "margins": planned.plan.margins.to_dict(),
        "from_m": planned.from_m,
        "to_m": planned.to_m,
        "run_in_profile": planned.run_in_profile,
        "unmeasured_stretches": planned.unmeasured_stretches,
    }


def store(
    session: Session, body: StudyCreate, planned: Planned, settings, submitted_by: str | None
) -> StudyRow:
    """Add the study row and its window jobs, held (the caller releases the first wave with
    ``settle.release_waves``, commits, then notifies the queue of the released ids)."""
    limit_set = planned.limit_set
    assert limit_set is not None
    study = StudyRow(
        line_id=planned.line.line_id,
        line_version=planned.line.version,
        from_m=planned.from_m,
        to_m=planned.to_m,
        recording_id=None if planned.recording is None else planned.recording.id,
        recorded_on=None if planned.recording is None else planned.recording.recorded_on,
        irregularity=None if body.irregularity is None else body.irregularity.model_dump(),
        runs=[
            {**r.model_dump(exclude_none=True), "label": run_label(r.model_dump())}
            for r in body.runs
        ],
        traffic=None if body.traffic is None else [t.model_dump() for t in body.traffic],
        label=body.label,
        limit_set_name=limit_set.name,
        limit_set_version=limit_set.version,
        limits=limit_set.quantities,
        window_m=planned.plan.window_m,
        margins={
            **planned.plan.margins.to_dict(),
            "requested_from_m": body.from_m,
            "requested_to_m": body.to_m,
            "run_in_profile": planned.run_in_profile,
            "unmeasured_stretches": planned.unmeasured_stretches,
        },
        windows=[
            {**asdict(w), "unmeasured_stretches": planned.unmeasured.get(w.index, [])}
            for w in planned.plan.windows
        ],
        status="queued",
        model_version=solver_adapter.model_version(),
        submitted_by=submitted_by,
    )
    session.add(study)
    session.flush()
    for (w, r), (scenario, cost) in sorted(planned.scenarios.items(), key=lambda kv: kv[0][::-1]):
        crud.create_job(
            session,
            scenario=scenario,
            cost=cost,
            limit_set=limit_set,
            label=f"study {study.id} window {w + 1}/{len(planned.plan.windows)} run {r + 1}",
            max_attempts=settings.max_attempts,
            submitted_by=submitted_by,
            study=(study.id, w, r),
            held=True,
        )
    session.flush()
    return study
