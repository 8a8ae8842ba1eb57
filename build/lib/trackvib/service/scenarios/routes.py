from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Body

from trackvib.service.api.deps import AS_ENGINEER, AS_VIEWER, SessionDep, SettingsDep
from trackvib.service.core.schemas import ErrorOut
from trackvib.service.core.submission_checks import check_scenario
from trackvib.service.jobs.calibration import calibration
from trackvib.service.jobs.schemas import SCENARIO_EXAMPLE, ScenarioJSON, ValidateOut

router = APIRouter(tags=["scenarios"], dependencies=AS_VIEWER)


@router.post(
    "/scenarios/validate",
    response_model=ValidateOut,
    dependencies=AS_ENGINEER,
    responses={422: {"model": ErrorOut, "description": "Field-level reasons or cost too high"}},
    summary="Validate a scenario: the normalised scenario and a cost estimate",
)
def validate_scenario(
    settings: SettingsDep,
    session: SessionDep,
    scenario: Annotated[ScenarioJSON, Body(examples=[SCENARIO_EXAMPLE])],
) -> dict[str, Any]:
    normalised, cost = check_scenario(scenario, settings, ["body"])
    cal = calibration(session)
    return {
        "scenario": normalised,
        "cost": cost,
        "expected_wall_seconds": round(cal.seconds(cost["expected_seconds"]), 4),
        "calibration": cal.to_dict(),
        "max_expected_seconds": settings.max_expected_seconds,
        "max_job_memory_MB": settings.max_job_memory_mb,
        "max_result_MB": settings.max_result_mb,
    }
