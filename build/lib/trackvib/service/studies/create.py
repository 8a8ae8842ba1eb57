"""Submitting a study: plan its windows, check each window x run scenario with the solver,
then store the study and one held job per window x run, in one transaction (the queue takes
them in waves: studies/settle.py ``release_waves``)."""

from __future__ import annotations

import json
import threading
from dataclasses import asdict, dataclass, field
from typing import Any

from sqlalchemy.orm import Session

from trackvib.service.core import solver_adapter
from trackvib.service.core.errors import RefusalError, detail_item, refusal
from trackvib.service.core.models import LimitSetRow, StudyRow
from trackvib.service.core.submission_checks import check_scenario, limit_set_or_422
from trackvib.service.jobs.calibration import calibration
from trackvib.service.jobs.store import create_job
from trackvib.service.limits.checks import DEFAULT_EXCEEDANCE_PROBABILITY
from trackvib.service.lines import store as lines
from trackvib.service.studies import inputs, settle
from trackvib.service.studies.schemas import DEFAULT_RUN_IN_PROFILE, StudyCreate

# Most distinct window x run scenarios one estimate checks with the solver (assumed: a check
# takes about 0.1 s on this shared 2-core machine, so an estimate works 15 s at most);
# beyond it the estimate is a 422 (submitting the study checks every window anyway).
MAX_ESTIMATE_CHECKS = 150


@dataclass(frozen=True)
class Planned:
    """A checked study, ready to store: its plan, every window x run scenario and costs."""

    line: inputs.LineInput
    recording: inputs.RecordingInput | None
    plan: Any  # solver_adapter.StudyPlan
    # (window, run) -> (scenario, cost); empty for an estimate (``plan(every_window=False)``)
    scenarios: dict[tuple[int, int], tuple[dict, dict]]
    limit_set: LimitSetRow | None
    from_m: float  # the range, widened to whole sections
    to_m: float
    run_in_profile: str | None = None  # beyond the recording (None: no recording)
    # per window index, and merged: where the windows model rail beyond the recording
    unmeasured: dict[int, list[dict[str, float]]] = field(default_factory=dict)
    unmeasured_stretches: list[dict[str, float]] = field(default_factory=list)
    costs: dict[tuple[int, int], dict] = field(default_factory=dict)  # (window, run) -> cost
    checks: int = 0  # the solver scenario checks made
    # the samples run (0: the deterministic one) and each one's seed (None for 0)
    samples: tuple[int, ...] = (0,)
    seeds: dict[int, int | None] = field(default_factory=lambda: {0: None})

    @property
    def solver_seconds(self) -> float:
        return len(self.samples) * sum(cost["expected_seconds"] for cost in self.costs.values())


def samples_of(body: StudyCreate) -> tuple[int, ...]:
    """The samples a study runs: one re-run sample, or the deterministic one (0) and samples
    1..N when ``samples`` is above 1."""
    if body.sample is not None:
        return (body.sample,)
    return tuple(range(body.samples + 1)) if body.samples > 1 else (0,)


def seeds_of(body: StudyCreate, samples: tuple[int, ...]) -> dict[int, int | None]:
    """Each sample's seed (from the variability's seed; None for the deterministic 0)."""
    v = body.variability
    return {
        k: None if k == 0 or v is None else solver_adapter.sample_seed(v.seed, k) for k in samples
    }


def _too_many_jobs(jobs: int, windows: int, runs: int, samples: int, limit: int) -> RefusalError:
    return refusal(
        422,
        f"the study makes {jobs} window jobs ({windows} windows x {runs} runs x {samples} "
        f"samples), more than TRACKVIB_MAX_STUDY_JOBS = {limit}: ask for fewer samples, "
        "a shorter range or fewer runs",
        ["body", "samples"],
        "too_many_study_jobs",
        jobs=jobs,
        max_study_jobs=limit,
    )


def run_label(run: dict[str, Any]) -> str:
    """A run in words: "manchester-coach at 120 km/h"."""
    vehicle = run["vehicle"] if isinstance(run["vehicle"], str) else "custom vehicle"
    return run.get("label") or f"{vehicle} at {run['speed_kmh']:g} km/h"


def shape_key(data: dict[str, Any]) -> str:
    """A window x run scenario with its chainages taken from its rail start and a measured
    profile left out: two windows with one key cost the solver the same (the mesh, the run and
    the time step are all relative to the rail start, and the cost model does not read the
    profile's values; names and labels of sections change nothing)."""
    x0 = float(data["track_start_m"])

    def rel(v: Any) -> float:
        return round(float(v) - x0, 6)

    key = {k: v for k, v in data.items() if k not in ("track_start_m", "irregularity")}
    irregularity = data.get("irregularity")
    if irregularity is not None and "profile" not in irregularity:
        key["irregularity"] = irregularity  # a random spec: the same for every window
    key["start_position_m"] = rel(data["start_position_m"])
    key["track_length_m"] = round(float(data["track_length_m"]), 6)
    key["duration_s"] = round(float(data["duration_s"]), 9)
    key["sections"] = [
        {
            **{k: v for k, v in sec.items() if k not in ("id", "label")},
            "start_m": rel(sec["start_m"]),
            "end_m": rel(sec["end_m"]),
        }
        for sec in data.get("sections") or []
    ]
    return json.dumps(key, sort_keys=True, default=str)


class PlanStoppedError(Exception):
    """``plan`` stopped before its next solver check: its ``stop`` event was set."""


def plan(
    session: Session,
    body: StudyCreate,
    settings,
    every_window: bool = True,
    stop: threading.Event | None = None,
) -> Planned:
    """Everything a study needs, checked; raises a 404/409/422 naming the field at fault.
    ``every_window``: check each window x run scenario with the solver (a submit); False (an
    estimate): one check per distinct ``shape_key`` (at most MAX_ESTIMATE_CHECKS), its cost
    shared by the windows of that shape, and no scenarios kept. ``stop`` (e.g. set when the
    client went away): PlanStoppedError before the next solver check."""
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
    samples = samples_of(body)
    jobs = len(study_plan.windows) * len(runs) * len(samples)
    if jobs > settings.max_study_jobs:
        raise _too_many_jobs(
            jobs, len(study_plan.windows), len(runs), len(samples), settings.max_study_jobs
        )
    profile, run_in, unmeasured = _profile(session, body, line, recording, study_plan, from_m, to_m)
    checked = _Checked()
    for r, run in enumerate(runs):
        _check_run(
            checked, line, run, r, run_in, profile, len(runs), study_plan.windows,
            settings=settings, every_window=every_window, stop=stop,
        )  # fmt: skip
    per_window, stretches = unmeasured
    return Planned(
        line, recording, study_plan, checked.scenarios, limit_set, from_m, to_m,
        run_in_profile=run_in, unmeasured=per_window, unmeasured_stretches=stretches,
        costs=checked.costs, checks=checked.checks, samples=samples,
        seeds=seeds_of(body, samples),
    )  # fmt: skip


def _profile(session: Session, body: StudyCreate, line, recording, study_plan, from_m, to_m):
    """The rail every window meets: the recording's profile (checked to cover the study),
    with the run-in profile and the unmeasured stretches per window; else the body's random
    irregularity (the solver evaluates the seeded PSD components at the true chainage: every
    window meets the same rail), or None. Returns (profile, run_in, unmeasured)."""
    if recording is not None:
        profile = inputs.recording_profile(session, recording.id)
        inputs.recording_covers(line, recording, profile[0], from_m, to_m)
        run_in = body.run_in_profile or DEFAULT_RUN_IN_PROFILE
        unmeasured = solver_adapter.study_unmeasured(study_plan.windows, profile, run_in)
        return profile, run_in, unmeasured
    if body.irregularity is not None:
        return body.irregularity.model_dump(), None, ({}, [])
    return None, None, ({}, [])


@dataclass
class _Checked:
    """What the solver checks gave: the scenarios (window, run) -> (scenario, cost) of a
    submit, the cost per (window, run), the cost per window shape (an estimate) and the
    number of checks run."""

    scenarios: dict[tuple[int, int], tuple[dict, dict]] = field(default_factory=dict)
    costs: dict[tuple[int, int], dict] = field(default_factory=dict)
    shapes: dict[str, dict] = field(default_factory=dict)
    checks: int = 0


def _check_run(
    out: _Checked,
    line,
    run: dict,
    r: int,
    run_in,
    profile: Any,
    n_runs: int,
    windows,
    *,
    settings,
    every_window: bool,
    stop: threading.Event | None,
) -> None:
    """Check each window of run ``r`` with the solver (``every_window``), or one per distinct
    shape_key (at most MAX_ESTIMATE_CHECKS in all), into ``out``; PlanStoppedError once
    ``stop`` is set."""
    recorded = isinstance(profile, tuple)
    margins = solver_adapter.run_margins(
        line.track, line.sections, run["vehicle"], run["speed_kmh"]
    )
    for w in windows:
        loc = ["body", "runs", r]
        if stop is not None and stop.is_set():
            raise PlanStoppedError()
        if every_window:
            out.checks += 1
            data = _window(line, run, r, run_in, margins, w, profile)
            out.scenarios[(w.index, r)] = check_scenario(data, settings, loc)
            out.costs[(w.index, r)] = out.scenarios[(w.index, r)][1]
            continue
        # the shape without the recording's cut (the cheap part of a window's scenario)
        data = _window(line, run, r, run_in, margins, w, None if recorded else profile)
        key = shape_key(data)
        if key not in out.shapes:
            if out.checks >= MAX_ESTIMATE_CHECKS:
                raise _too_many_shapes(len(windows), n_runs)
            out.checks += 1
            full = _window(line, run, r, run_in, margins, w, profile) if recorded else data
            out.shapes[key] = check_scenario(full, settings, loc)[1]
        out.costs[(w.index, r)] = out.shapes[key]


def _window(line, run: dict, r: int, run_in, margins, w, irregularity: Any) -> dict[str, Any]:
    """The scenario of window ``w`` x run ``r`` (a 422 naming the field when it cannot be
    built)."""
    try:
        return solver_adapter.study_window_scenario(
            w, line.track, line.sections, run["vehicle"], run["speed_kmh"], irregularity, r,
            run_in, margins,
        )  # fmt: skip
    except solver_adapter.ScenarioInvalidError as err:
        raise _invalid(err, ["body"]) from err


def _too_many_shapes(windows: int, runs: int) -> RefusalError:
    return refusal(
        422,
        f"the study's {windows} windows x {runs} runs take more than {MAX_ESTIMATE_CHECKS} "
        "distinct solver checks to estimate (windows across section changes each differ): "
        "estimate a shorter range (to_m) or fewer runs at a time",
        ["body", "to_m"],
        "estimate_too_large",
        max_checks=MAX_ESTIMATE_CHECKS,
    )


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
    jobs = len(planned.costs) * len(planned.samples)
    cal = calibration(session)
    # the slowest worker's share: whole jobs are spread over the workers
    per_job = sorted(
        (c["expected_seconds"] for c in planned.costs.values() for _ in planned.samples),
        reverse=True,
    )
    loads = [0.0] * workers
    for t in per_job:
        loads[loads.index(min(loads))] += t
    return {
        "windows": windows,
        "jobs": jobs,
        "samples": len(planned.samples),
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
        samples=body.samples,
        variability=variability_record(body, planned),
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
    windows = {w.index: w for w in planned.plan.windows}
    variability = None if body.variability is None else body.variability.model_dump()
    # window-major: the jobs that share a window (its runs, its samples) follow one another
    # in the queue, so a worker running them in turn reuses the window's prepared track
    # (solver/share.py); the study's job list is still served run by run (views._jobs)
    for (w, r), (scenario, cost), k in job_order(planned):
        seed = planned.seeds[k]
        if seed is not None and variability is not None:
            try:
                scenario = solver_adapter.sample_scenario(scenario, windows[w], variability, seed)
            except solver_adapter.ScenarioInvalidError as err:
                raise _invalid(err, ["body", "variability"]) from err
        sample = "" if k == 0 else f" sample {k}"
        create_job(
            session,
            scenario=scenario,
            cost=cost,
            limit_set=limit_set,
            label=f"study {study.id} window {w + 1}/{len(windows)} run {r + 1}{sample}",
            max_attempts=settings.max_attempts,
            submitted_by=submitted_by,
            study=(study.id, w, r),
            held=True,
            sample=k,
        )
    session.flush()
    return study


def job_order(planned: Planned) -> list[tuple[tuple[int, int], tuple[dict, dict], int]]:
    """The study's window jobs in queue order, ((window, run), (scenario, cost), sample):
    window by window, then run, then sample."""
    return [(wr, sc, k) for wr, sc in sorted(planned.scenarios.items()) for k in planned.samples]


def variability_record(body: StudyCreate, planned: Planned) -> dict[str, Any] | None:
    """What a study keeps of its variability: the request's, each sample's seed (a sample is
    re-run alone from it: ``sample``) and the limit set's exceedance probability."""
    if body.variability is None:
        return None
    p = planned.limit_set.exceedance_probability if planned.limit_set is not None else None
    return {
        **body.variability.model_dump(),
        "sample": body.sample,
        "sample_seeds": {str(k): s for k, s in planned.seeds.items()},
        "exceedance_probability": DEFAULT_EXCEEDANCE_PROBABILITY if p is None else p,
        "exceedance_probability_assumed": p is None,
    }
