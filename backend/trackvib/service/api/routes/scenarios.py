from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body, HTTPException

from trackvib.service import solver_adapter
from trackvib.service.api.deps import AS_ENGINEER, AS_VIEWER, SettingsDep, error, nonfinite_paths
from trackvib.service.schemas import SCENARIO_EXAMPLE, ErrorOut, ScenarioJSON, ValidateOut

router = APIRouter(tags=["scenarios"], dependencies=AS_VIEWER)


def check_scenario(data: Any, settings, loc: list[str | int]) -> tuple[dict, dict]:
    """Validate with the solver and apply the cost limit. Raises 422 with field-level reasons."""
    bad = nonfinite_paths(data)
    if bad:
        raise error(
            422,
            "NaN and Infinity are not numbers in JSON",
            [*loc, *bad[0]],
            "value_error.nonfinite",
        )
    try:
        scenario, cost = solver_adapter.validate(data)
    except solver_adapter.ScenarioInvalidError as err:
        raise HTTPException(
            status_code=422,
            detail=[
                {
                    "loc": [*loc, *list(e.get("loc") or [])],
                    "msg": str(e.get("msg", "")),
                    "type": str(e.get("type", "scenario_error")),
                }
                for e in err.errors
            ]
            or [{"loc": loc, "msg": "invalid scenario", "type": "scenario_error"}],
        ) from err
    except ImportError as err:
        raise error(503, f"solver unavailable: {err}", loc, "solver_unavailable") from err
    if cost["expected_seconds"] > settings.max_expected_seconds:
        raise error(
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
        raise HTTPException(status_code=422, detail=refusals)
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


@router.post(
    "/scenarios/validate",
    response_model=ValidateOut,
    dependencies=AS_ENGINEER,
    responses={422: {"model": ErrorOut, "description": "Field-level reasons or cost too high"}},
    summary="Validate a scenario: the normalised scenario and a cost estimate",
)
def validate_scenario(
    settings: SettingsDep,
    scenario: Annotated[ScenarioJSON, Body(examples=[SCENARIO_EXAMPLE])],
) -> dict[str, Any]:
    normalised, cost = check_scenario(scenario, settings, ["body"])
    return {
        "scenario": normalised,
        "cost": cost,
        "max_expected_seconds": settings.max_expected_seconds,
        "max_job_memory_MB": settings.max_job_memory_mb,
        "max_result_MB": settings.max_result_mb,
    }
