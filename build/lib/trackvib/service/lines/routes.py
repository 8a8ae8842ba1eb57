"""Lines: create, read, list, replace (a new version; earlier versions stay readable), archive
and unarchive (admin)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, Query
from fastapi.responses import JSONResponse

from trackvib.service.api.deps import (
    AS_VIEWER,
    AdminDep,
    EngineerDep,
    PageDep,
    SessionDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.core.models import ForecastRow, LineRow, StudyRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.lines import geojson as sections_geojson
from trackvib.service.lines import store as lines
from trackvib.service.lines.schemas import (
    ID_PATTERN,
    LineIn,
    LineOut,
    LineVersionsOut,
    SectionsGeoJsonOut,
)

router = APIRouter(prefix="/lines", tags=["lines"], dependencies=AS_VIEWER)
LineId = Annotated[str, Path(min_length=1, max_length=64, pattern=ID_PATTERN)]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}


class GeoJSONResponse(JSONResponse):
    media_type = "application/geo+json"  # RFC 7946, section 12


def _json_error(description: str) -> dict:
    """An error response of a GeoJSON route: the service's JSON error shape, not geo+json."""
    ref = {"$ref": "#/components/schemas/ErrorOut"}
    return {"description": description, "content": {"application/json": {"schema": ref}}}


def get_line_or_404(session, line_id: str) -> LineRow:
    row = lines.get_line(session, line_id)
    if row is None:
        raise not_found("line", repr(line_id), ["path", "line_id"])
    return row


def _checked(body: LineIn):
    """(track, sections, geometry) normalised (the solver's models; the geometry checked
    against the sections), or a 422 listing every problem."""
    try:
        track, sections = lines.check_line(
            body.track, [s.model_dump() for s in body.sections], _formation(body)
        )
        geometry = body.geometry.model_dump(exclude={"bbox"}) if body.geometry else None
        return track, sections, lines.check_geometry(geometry, sections)
    except lines.LineInvalidError as err:
        raise HTTPException(
            status_code=422,
            detail=[{"loc": ["body", *p.loc], "msg": p.msg, "type": p.type} for p in err.problems],
        ) from None


def _formation(body: LineIn) -> dict | None:
    """The line's formation without its unset fields (None: no formation)."""
    return lines.given_formation(body.formation.model_dump() if body.formation else None)


def _out(session, row: LineRow, version: int | None = None) -> LineOut:
    ver = lines.get_version(session, row.id, version or row.version)
    if ver is None:
        raise not_found(f"version of line {row.id!r}", version, ["query", "version"])
    count = lines.recording_counts(session, [row.id]).get(row.id, 0)
    return LineOut.model_validate(lines.line_out(row, ver, count))


@router.get(
    "",
    response_model=Page[LineOut],
    summary="Lines, by id (each at its latest version; geometry null here: GET one line for it)",
)
def list_lines(
    session: SessionDep,
    page: PageDep,
    include_archived: Annotated[
        bool, Query(description="Also list the archived lines (default: only those in use)")
    ] = False,
) -> dict:
    rows, total = lines.list_lines(session, page.limit, page.offset, include_archived)
    counts = lines.recording_counts(session, [r.id for r in rows])
    items = []
    for r in rows:
        ver = lines.get_version(session, r.id, r.version)
        if ver is not None:
            out = lines.line_out(r, ver, counts.get(r.id, 0))
            items.append(LineOut.model_validate({**out, "geometry": None}))  # GET one has it
    return {"items": items, "total": total, "limit": page.limit, "offset": page.offset}


@router.post("", status_code=201, response_model=LineOut, responses=ERRORS, summary="Create a line")
def create_line(body: LineIn, session: SessionDep, principal: EngineerDep) -> LineOut:
    if body.id is None:
        raise error(422, "a new line needs an id", ["body", "id"], "missing")
    track, sections, geometry = _checked(body)
    if lines.get_line(session, body.id) is not None:
        raise error(409, f"line {body.id!r} exists (PUT to change it)", ["body", "id"], "exists")
    row = LineRow(
        id=body.id,
        name=body.name,
        description=body.description,
        version=1,
        created_by=principal.name,
    )
    session.add(row)
    session.flush()
    ver = lines.save_version(
        session,
        row,
        name=body.name,
        description=body.description,
        track=track,
        sections=sections,
        geometry=geometry,
        user=principal.name,
        formation=_formation(body),
    )
    session.flush()
    audit.record(
        session, principal.name, "line.create", "line", row.id, after=lines.line_state(row, ver)
    )
    session.commit()
    return _out(session, row)


@router.get("/{line_id}", response_model=LineOut, responses=ERRORS, summary="One line")
def get_line(
    line_id: LineId,
    session: SessionDep,
    version: Annotated[DbId | None, Query(description="A saved version (default: latest)")] = None,
) -> LineOut:
    return _out(session, get_line_or_404(session, line_id), version)


@router.get(
    "/{line_id}/versions",
    response_model=LineVersionsOut,
    responses=ERRORS,
    summary="Every saved version of a line, newest first",
)
def list_line_versions(line_id: LineId, session: SessionDep) -> dict:
    get_line_or_404(session, line_id)
    return {
        "items": [
            {
                "version": v.version,
                "created_at": v.created_at,
                "created_by": v.created_by,
                "sections": len(v.sections or []),
                "calibration_id": v.calibration_id,
            }
            for v in lines.list_versions(session, line_id)
        ]
    }


@router.put(
    "/{line_id}",
    response_model=LineOut,
    responses=ERRORS,
    summary="Replace a line's name, track and sections (a new version)",
)
def replace_line(
    line_id: LineId, body: LineIn, session: SessionDep, principal: EngineerDep
) -> LineOut:
    row = get_line_or_404(session, line_id)
    if body.id is not None and body.id != line_id:
        raise error(
            422,
            f"the body's id {body.id!r} is not the path's {line_id!r}",
            ["body", "id"],
            "id_mismatch",
        )
    if row.archived_at is not None:
        raise lines.archived_refusal(row, ["path", "line_id"])
    track, sections, geometry = _checked(body)
    old = lines.get_version(session, row.id, row.version)
    before = lines.line_state(row, old) if old is not None else None
    row.version = (row.version or 1) + 1
    row.name, row.description = body.name, body.description
    ver = lines.save_version(
        session,
        row,
        name=body.name,
        description=body.description,
        track=track,
        sections=sections,
        geometry=geometry,
        user=principal.name,
        formation=_formation(body),
    )
    session.flush()
    audit.record(
        session,
        principal.name,
        "line.replace",
        "line",
        row.id,
        before=before,
        after=lines.line_state(row, ver),
    )
    session.commit()
    return _out(session, row)


@router.post(
    "/{line_id}/archive",
    response_model=LineOut,
    responses=ERRORS,
    summary="Archive a line (admin, audited): hidden from the list, no new study nor change",
)
def archive_line(line_id: LineId, session: SessionDep, principal: AdminDep) -> LineOut:
    row = get_line_or_404(session, line_id)
    lines.set_archived(session, row, True, principal.name)
    session.commit()
    return _out(session, row)


@router.post(
    "/{line_id}/unarchive",
    response_model=LineOut,
    responses=ERRORS,
    summary="Bring an archived line back into use (admin, audited)",
)
def unarchive_line(line_id: LineId, session: SessionDep, principal: AdminDep) -> LineOut:
    row = get_line_or_404(session, line_id)
    lines.set_archived(session, row, False, principal.name)
    session.commit()
    return _out(session, row)


def _study_and_forecast(
    session, line_id: str, study_id: int | None, forecast_id: int | None
) -> tuple[StudyRow | None, ForecastRow | None]:
    """The study (given, or the forecast's) and the forecast of a sections.geojson request:
    404 when unknown, 422 when of another line or study, 409 for a forecast not succeeded."""
    forecast = None
    if forecast_id is not None:
        forecast = session.get(ForecastRow, forecast_id)
        if forecast is None:
            raise not_found("forecast", forecast_id, ["query", "forecast_id"])
        if study_id is not None and forecast.study_id != study_id:
            raise error(
                422,
                f"forecast {forecast_id} is of study {forecast.study_id}, not {study_id}",
                ["query", "forecast_id"],
                "forecast_of_another_study",
            )
        if forecast.status != JobStatus.SUCCEEDED:
            raise error(
                409,
                f"forecast {forecast_id} is {forecast.status}: it has no years yet",
                ["query", "forecast_id"],
                "forecast_not_succeeded",
            )
        study_id = forecast.study_id
    study = None
    if study_id is not None:
        study = session.get(StudyRow, study_id)
        if study is None:
            raise not_found("study", study_id, ["query", "study_id"])
        if study.line_id != line_id:
            where = "forecast_id" if forecast_id is not None else "study_id"
            raise error(
                422,
                f"study {study_id} is of line {study.line_id!r}, not {line_id!r}",
                ["query", where],
                "study_of_another_line",
            )
    return study, forecast


@router.get(
    "/{line_id}/sections.geojson",
    response_model=SectionsGeoJsonOut,
    response_class=GeoJSONResponse,
    responses={
        200: {"description": "A GeoJSON FeatureCollection (RFC 7946), one LineString per section"},
        404: _json_error("Unknown line, study or forecast"),
        409: _json_error(
            "The line (at the study's version) has no geometry, or the forecast has not succeeded"
        ),
        422: _json_error("Invalid input, a study of another line or a forecast of another study"),
    },
    summary="The line's sections on the map: one LineString each, cut by chainage, with the "
    "study's worst level and alerts and the forecast's years",
)
def line_sections_geojson(
    line_id: LineId,
    session: SessionDep,
    study_id: Annotated[
        DbId | None, Query(description="A study of the line: its worst levels and alerts")
    ] = None,
    forecast_id: Annotated[
        DbId | None, Query(description="A forecast of the study: its years to each level")
    ] = None,
) -> GeoJSONResponse:
    row = get_line_or_404(session, line_id)
    study, forecast = _study_and_forecast(session, line_id, study_id, forecast_id)
    version = study.line_version if study is not None else row.version
    ver = lines.get_version(session, line_id, version)
    if ver is None or not ver.geometry:
        raise error(
            409,
            f"line {line_id!r} (version {version}) has no geometry: PUT the line with a "
            "GeoJSON LineString in 'geometry' first",
            ["path", "line_id"],
            "no_geometry",
        )
    body = sections_geojson.feature_collection(session, ver, study, forecast)
    return GeoJSONResponse(
        SectionsGeoJsonOut.model_validate(body).model_dump(mode="json"),
        headers={"Content-Disposition": f'inline; filename="line-{line_id}-sections.geojson"'},
    )
