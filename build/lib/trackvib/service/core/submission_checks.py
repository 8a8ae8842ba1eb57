"""Checks of a submitted job or study that refuse it with a 422 naming the field: the scenario
(the solver's validation, the cost, memory and result-size limits) and the limit set."""

from __future__ import annotations

from typing import Any

from sqlalchemy.orm import Session

from trackvib.service.core import solver_adapter
from trackvib.service.core.errors import RefusalError, detail_item, nonfinite_paths, refusal
from trackvib.service.limits.store import get_default_limit_set, get_limit_set


def check_scenario(data: Any, settings, loc: list[str | int]) -> tuple[dict, dict]:
    """Validate with the solver and apply the cost limits; returns (normalised scenario, cost).
    Refuses with a 422 naming the fields (a 503 if the solver cannot be imported)."""
    bad = nonfinite_paths(data)
    if bad:
        raise refusal(
            422,
            "NaN and Infinity are not numbers in JSON",
            [*loc, *bad[0]],
            "value_error.nonfinite",
        )
    try:
        scenario, cost = solver_adapter.validate(data)
    except solver_adapter.ScenarioInvalidError as err:
        raise RefusalError(
            422,
            [
                detail_item(
                    str(e.get("msg", "")),
                    [*loc, *list(e.get("loc") or [])],
                    str(e.get("type", "scenario_error")),
                )
                for e in err.errors
            ]
            or [detail_item("invalid scenario", loc, "scenario_error")],
        ) from err
    except ImportError as err:
        raise refusal(503, f"solver unavailable: {err}", loc, "solver_unavailable") from err
    if cost["expected_seconds"] > settings.max_expected_seconds:
        raise refusal(
            422,
            f"estimated solve time {cost['expected_seconds']:.1f} s exceeds the maximum "
            f"{settings.max_expected_seconds:g} s (TRACKVIB_MAX_EXPECTED_SECONDS): shorten the "
            "run, the track or coarsen the time step",
            loc,
            "cost_limit_exceeded",
            estimate=cost,
            max_expected_seconds=settings.max_expected_seconds,
        )
    refusals = _size_refusals(cost, settings, loc)
    if refusals:
        raise RefusalError(422, refusals)
    return scenario, cost


def _size_refusals(cost: dict, settings, loc: list[str | int]) -> list[dict]:
    """One 422 item per field that would bring the estimated memory / result size down."""
    items = []
    memory = cost.get("expected_peak_memory_MB") or 0.0
    result = cost.get("result_size_MB") or 0.0
    if memory > settings.max_job_memory_mb:
        why = (
            f"estimated peak memory {memory:.0f} MB exceeds the maximum "
            f"{settings.max_job_memory_mb:g} MB (TRACKVIB_MAX_JOB_MEMORY_MB)"
        )
        for field, how in (
            ("time_step_s", "a coarser time step means fewer steps"),
            ("output_interval_s", "a longer output interval stores fewer samples"),
            ("monitored_points_m", "fewer monitored points store fewer histories"),
            ("duration_s", "a shorter run means fewer steps"),
            ("track_length_m", "a shorter track means fewer DOFs"),
        ):
            items.append(
                {
                    "loc": [*loc, field],
                    "msg": f"{why}: {how}",
                    "type": "memory_limit_exceeded",
                    "estimate": cost,
                    "max_job_memory_MB": settings.max_job_memory_mb,
                }
            )
    if result > settings.max_result_mb:
        why = (
            f"estimated result size {result:.1f} MB exceeds the maximum "
            f"{settings.max_result_mb:g} MB (TRACKVIB_MAX_RESULT_MB)"
        )
        for field, how in (
            ("output_interval_s", "a longer output interval stores fewer samples"),
            ("monitored_points_m", "fewer monitored points store fewer histories"),
            ("duration_s", "a shorter run stores fewer samples"),
        ):
            items.append(
                {
                    "loc": [*loc, field],
                    "msg": f"{why}: {how}",
                    "type": "result_limit_exceeded",
                    "estimate": cost,
                    "max_result_MB": settings.max_result_mb,
                }
            )
    return items


def limit_set_or_422(session: Session, name: str | None):
    """The limit set ``name`` (default: the default set); a 422 on ``["body", "limit_set"]``
    if there is none."""
    row = get_limit_set(session, name) if name else get_default_limit_set(session)
    if row is None:
        raise refusal(
            422,
            f"unknown limit set {name!r}" if name else "no default limit set",
            ["body", "limit_set"],
            "unknown_limit_set",
        )
    return row


def check_queue_room(session: Session, settings, submitter: str | None) -> None:
    """Refuse a new queued job when the queue is full (503) or ``submitter`` already has the
    most queued jobs one user may have (429)."""
    from trackvib.service.jobs import store as job_store

    if job_store.queued_count(session) >= settings.max_queued_jobs:
        raise refusal(
            503,
            f"the queue is full: {settings.max_queued_jobs} jobs are waiting "
            "(TRACKVIB_MAX_QUEUED_JOBS); submit again when some have run",
            ["body"],
            "queue_full",
        )
    if submitter is None:
        return
    queued = job_store.queued_jobs_of(session, submitter)
    if queued >= settings.max_queued_jobs_per_user:
        raise refusal(
            429,
            f"{submitter} already has {queued} queued jobs, the most one user may have "
            f"(TRACKVIB_MAX_QUEUED_JOBS_PER_USER={settings.max_queued_jobs_per_user}): "
            "wait for some to start or cancel them",
            ["body"],
            "too_many_queued_jobs",
            max_queued_jobs_per_user=settings.max_queued_jobs_per_user,
        )
