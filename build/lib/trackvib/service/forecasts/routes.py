"""Settlement forecasts of studies and the maintenance plan of a line (issue 13)."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path, Query

from trackvib import forecast as fc
from trackvib.forecast.section import CALIBRATE
from trackvib.service.api.deps import (
    AS_VIEWER,
    EngineerDep,
    PageDep,
    SessionDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.core.models import ForecastRow, LineRow, StudyRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.forecasts import run as forecasts
from trackvib.service.forecasts.schemas import (
    ForecastCreate,
    ForecastModelsOut,
    ForecastOut,
    ForecastSummary,
    PlanOut,
    ProfilesOut,
    TrafficPreviewIn,
    TrafficPreviewOut,
)
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.lines.schemas import ID_PATTERN
from trackvib.service.lines.sections import calibration_of

router = APIRouter(tags=["forecasts"], dependencies=AS_VIEWER)
ERRORS: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut},
    409: {"model": ErrorOut},
    422: {"model": ErrorOut},
}
StudyId = Annotated[DbId, Path(description="Study id")]
ForecastId = Annotated[DbId, Path(description="Forecast id")]
LineId = Annotated[str, Path(min_length=1, max_length=64, pattern=ID_PATTERN)]


def _succeeded_study(session, study_id: int, loc: list[str]) -> StudyRow:
    """The study a forecast is made on: 404 if unknown, 409 unless it succeeded (``loc``
    names where its id came from)."""
    study = session.get(StudyRow, study_id)
    if study is None:
        raise not_found("study", study_id, loc)
    if study.status != JobStatus.SUCCEEDED:
        raise error(
            409,
            f"study {study_id} is {study.status}: a forecast needs a succeeded study",
            loc,
            "study_not_succeeded",
        )
    return study


def _calibration(session, study: StudyRow | None) -> int | None:
    """The calibration the study's line version was written from (None: not calibrated)."""
    return None if study is None else calibration_of(session, study.line_id, study.line_version)


def _invalid(err: forecasts.ForecastInputError, type_: str) -> HTTPException:
    return HTTPException(status_code=422, detail=[{**e, "type": type_} for e in err.errors])


def _forecast(session, forecast_id: int) -> ForecastRow:
    row = session.get(ForecastRow, forecast_id)
    if row is None:
        raise not_found("forecast", forecast_id, ["path", "forecast_id"])
    return row


@router.get(
    "/forecast-models",
    response_model=ForecastModelsOut,
    summary="The settlement models: parameters with units and sources",
)
def forecast_models() -> dict:
    return {**fc.models_to_dict(), "calibrate": list(CALIBRATE)}


@router.post(
    "/studies/{study_id}/forecast",
    status_code=202,
    response_model=ForecastOut,
    responses=ERRORS,
    summary="Forecast the settlement and SD growth of a finished study's sections",
)
def create_forecast(
    study_id: StudyId, body: ForecastCreate, session: SessionDep, principal: EngineerDep
) -> dict:
    study = _succeeded_study(session, study_id, ["path", "study_id"])
    try:
        row = forecasts.create(
            session,
            study,
            model=body.model,
            years=body.years,
            traffic=None if body.traffic is None else [t.model_dump() for t in body.traffic],
            params=body.params,
            user=principal.name,
            recording_id=body.recording_id,
            calibrate=body.calibrate,
        )
    except forecasts.ForecastInputError as err:
        raise _invalid(err, "invalid_forecast") from None
    audit.record(
        session,
        principal.name,
        "forecast.create",
        "forecast",
        row.id,
        after={
            "study_id": row.study_id,
            "line_id": row.line_id,
            "model": row.model,
            "years": row.years,
            "traffic": row.traffic,
            "recording_id": row.recording_id,
            "calibrate": row.calibrate,
            "status": row.status,
        },
    )
    out = forecasts.forecast_out(row, study, _calibration(session, study))
    session.commit()
    return out


@router.post(
    "/forecast-traffic",
    response_model=TrafficPreviewOut,
    responses=ERRORS,
    summary="The yearly tonnage (MGT) of a forecast's traffic on a study, before it is run",
)
def traffic_preview(body: TrafficPreviewIn, session: SessionDep) -> dict:
    """Per traffic entry: the run's axle load (2 x its static wheel load), passages, load
    cycles, train mass and MGT per year, and the total; what the forecast form shows. Writes
    nothing (a viewer may ask)."""
    study = _succeeded_study(session, body.study_id, ["body", "study_id"])
    try:
        return forecasts.traffic_preview(
            study, None if body.traffic is None else [t.model_dump() for t in body.traffic]
        )
    except forecasts.ForecastInputError as err:
        raise _invalid(err, "invalid_traffic") from None


@router.get(
    "/forecasts",
    response_model=Page[ForecastSummary],
    summary="List forecasts, newest first",
)
def list_forecasts(
    session: SessionDep,
    page: PageDep,
    study_id: Annotated[DbId | None, Query()] = None,
    line_id: Annotated[str | None, Query(max_length=64)] = None,
) -> dict:
    rows, total = forecasts.list_forecasts(session, study_id, line_id, page.limit, page.offset)
    return {
        "items": [forecasts.forecast_summary(r) for r in rows],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.get(
    "/forecasts/{forecast_id}",
    response_model=ForecastOut,
    responses=ERRORS,
    summary="One forecast: per section settlement, SD growth and years to each level",
)
def get_forecast(forecast_id: ForecastId, session: SessionDep) -> dict:
    row = _forecast(session, forecast_id)
    study = session.get(StudyRow, row.study_id)
    return forecasts.forecast_out(row, study, _calibration(session, study))


@router.get(
    "/forecasts/{forecast_id}/profiles",
    response_model=ProfilesOut,
    responses=ERRORS,
    summary="Settlement along the chainage at each year (for the time slider)",
)
def forecast_profiles(forecast_id: ForecastId, session: SessionDep) -> dict:
    row = _forecast(session, forecast_id)
    if row.profiles is None:
        raise error(
            409,
            f"forecast {forecast_id} is {row.status}: it has no profiles",
            ["path", "forecast_id"],
            "forecast_failed",
        )
    return {"forecast_id": row.id, **row.profiles}


@router.get(
    "/lines/{line_id}/plan",
    response_model=PlanOut,
    responses=ERRORS,
    summary="The line's sections from their newest forecast, by earliest intervention",
)
def line_plan(line_id: LineId, session: SessionDep) -> dict:
    if session.get(LineRow, line_id) is None:
        raise not_found("line", repr(line_id), ["path", "line_id"])
    return {
        "line_id": line_id,
        "ordering": forecasts.plan_ordering(),
        "items": forecasts.plan(session, line_id),
    }
