"""Measurements of a line for calibration (issue 22): upload (CSV multipart or JSON, as
recordings), list, read, profile, delete. docs/calibration.md."""

from __future__ import annotations

import json
from typing import Annotated, Any, get_args

from fastapi import APIRouter, HTTPException, Path, Request
from fastapi.concurrency import run_in_threadpool
from pydantic import TypeAdapter, ValidationError
from starlette.datastructures import UploadFile

from trackvib.calibration.parameters import COLUMNS, KINDS, PARAMETERS, view
from trackvib.geometry import RecordingError
from trackvib.geometry import recording as fmt
from trackvib.service.api.deps import AS_VIEWER, EngineerDep, SessionDep, error, not_found
from trackvib.service.audit import trail as audit
from trackvib.service.calibrations import store as calibrations
from trackvib.service.core.models import MeasurementRow
from trackvib.service.core.openapi import model_ref
from trackvib.service.core.schemas import DbId, ErrorOut
from trackvib.service.lines import store as lines
from trackvib.service.lines.routes import LineId, get_line_or_404
from trackvib.service.measurements import store as measurements
from trackvib.service.measurements.schemas import (
    AxleBoxAccelerationIn,
    LoadedDeflectionIn,
    MeasurementIn,
    MeasurementKindsOut,
    MeasurementOut,
    MeasurementProfileOut,
)
from trackvib.service.recordings.routes import _decoded

router = APIRouter(tags=["measurements"], dependencies=AS_VIEWER)
MeasurementId = Annotated[DbId, Path()]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}
UPLOAD_ERRORS = {**ERRORS, 413: {"model": ErrorOut}, 415: {"model": ErrorOut}}
ADAPTER: TypeAdapter = TypeAdapter(MeasurementIn)
# The form fields of a CSV upload besides the file (JSON-valued: vehicle as an object).
FORM_FIELDS = (
    "kind",
    "name",
    "measured_on",
    "axle_load_kN",
    "speed_kmh",
    "vehicle",
    "wheel",
    "sample_interval_m",
    "sample_rate_Hz",
)
CSV_FORM = {
    "type": "object",
    "required": ["file", "kind"],
    "properties": {
        "file": {
            "type": "string",
            "format": "binary",
            "description": "CSV (or .csv.gz), a header line then the kind's columns: "
            + "; ".join(f"{k}: {','.join(c)}" for k, c in COLUMNS.items()),
        },
        "kind": {"type": "string", "enum": list(COLUMNS)},
        "name": {"type": "string", "maxLength": 200, "description": "default: the file name"},
        "measured_on": {"type": "string", "format": "date"},
        "axle_load_kN": {"type": "number"},
        "speed_kmh": {"type": "number"},
        "vehicle": {"type": "string", "description": "a preset name or a JSON object"},
        "wheel": AxleBoxAccelerationIn.model_json_schema()["properties"]["wheel"],
        "sample_interval_m": {"type": "number"},
        "sample_rate_Hz": {"type": "number"},
    },
}
UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "application/json": {
                "schema": {
                    "oneOf": [model_ref(LoadedDeflectionIn), model_ref(AxleBoxAccelerationIn)],
                    "discriminator": {"propertyName": "kind"},
                }
            },
            "multipart/form-data": {"schema": CSV_FORM},
        },
    }
}
_TAGS = set(COLUMNS)


def _items(line_id: str, err: ValidationError) -> HTTPException:
    out = []
    for e in err.errors():
        loc = [p for p in e.get("loc", ()) if p not in _TAGS]
        if e.get("type") in ("union_tag_invalid", "union_tag_not_found"):
            loc = ["kind"]
        field = loc[0] if loc else "body"
        out.append(
            {
                "loc": ["body", *loc],
                "msg": f"measurement for line {line_id!r}, field {field!r}: {e.get('msg')}",
                "type": e.get("type", "value_error"),
            }
        )
    return HTTPException(status_code=422, detail=out)


def _column_error(line_id: str, column: str | None, msg: str, row: int | None, csv_rows: bool):
    col = column or "file"
    where = ""
    if row is not None:
        where = f" (CSV line {row + 2})" if csv_rows else f" (sample {row})"
    return HTTPException(
        status_code=422,
        detail=[
            {
                "loc": ["body", col],
                "msg": f"measurement for line {line_id!r}, column {col!r}{where}: {msg}",
                "type": "bad_measurement",
                "row": row,
            }
        ],
    )


def _checked(line_id: str, body: Any, cols: dict[str, Any], csv_rows: bool):
    """The body's columns checked (422 naming the line and the column) and its vehicle."""
    try:
        arrays = measurements.check_columns(body.kind, cols)
    except measurements.ColumnError as err:
        raise _column_error(line_id, err.column, err.msg, err.row, csv_rows) from None
    if body.kind == "axle_box_acceleration":
        problems = measurements.check_vehicle(body.vehicle, body.wheel)
        if problems:
            raise HTTPException(
                status_code=422,
                detail=[
                    {
                        "loc": ["body", p["field"]],
                        "msg": f"measurement for line {line_id!r}, field {p['field']!r}: "
                        + p["msg"],
                        "type": "value_error",
                    }
                    for p in problems
                ],
            )
    return arrays


def _from_json(line_id: str, raw: bytes):
    try:
        body = ADAPTER.validate_json(raw)
    except ValidationError as err:
        raise _items(line_id, err) from None
    cols = {c: getattr(body, c) for c in COLUMNS[body.kind]}
    return body, _checked(line_id, body, cols, csv_rows=False)


def _form_meta(line_id: str, form, upload: UploadFile) -> Any:
    fields = {k: form.get(k) for k in FORM_FIELDS}
    if not all(isinstance(v, str | None) for v in fields.values()):
        raise error(422, f"{', '.join(FORM_FIELDS)} are text fields", ["body"])
    kind = fields["kind"]
    if kind not in COLUMNS:
        raise error(
            422,
            f"measurement for line {line_id!r}, field 'kind': one of {', '.join(COLUMNS)}, "
            f"got {kind!r}",
            ["body", "kind"],
        )
    meta: dict[str, Any] = {"kind": kind, "name": fields["name"] or upload.filename or kind}
    for c in COLUMNS[kind]:
        meta[c] = []
    for k in FORM_FIELDS[2:]:
        v = fields[k]
        if v in (None, ""):
            continue
        if k == "vehicle" and v.lstrip().startswith("{"):
            try:
                v = json.loads(v)
            except json.JSONDecodeError as err:
                raise error(
                    422,
                    f"measurement for line {line_id!r}, field 'vehicle': not valid JSON: {err}",
                    ["body", "vehicle"],
                ) from None
        meta[k] = v
    try:
        return ADAPTER.validate_python(meta, strict=False)  # form fields are text
    except ValidationError as err:
        raise _items(line_id, err) from None


async def _from_form(line_id: str, request: Request):
    try:
        form = await request.form()
    except Exception as err:  # a malformed multipart body is the input's fault
        raise error(422, f"unreadable multipart body: {err}", ["body"], "bad_multipart") from None
    upload = form.get("file")
    if not isinstance(upload, UploadFile):
        raise error(
            422,
            f"measurement for line {line_id!r}: the CSV goes in the form field 'file'",
            ["body", "file"],
            "missing",
        )
    body = _form_meta(line_id, form, upload)
    names = COLUMNS[body.kind]

    def read() -> dict[str, Any]:
        upload.file.seek(0)
        return fmt.read_columns(upload.file, names, names, what="measurement")

    try:
        cols = await run_in_threadpool(read)
    except fmt.RecordingTooLargeError as err:
        raise error(
            413, f"measurement for line {line_id!r}: {err.msg}", ["body", "file"], "body_too_large"
        ) from None
    except fmt.RecordingFileError as err:
        raise error(422, f"measurement for line {line_id!r}: {err.msg}", ["body", "file"]) from None
    except RecordingError as err:
        raise _column_error(line_id, err.column, err.msg, err.row, csv_rows=True) from None
    return body, await run_in_threadpool(_checked, line_id, body, cols, True)


def _fields(body: Any) -> dict[str, Any]:
    skip = {"kind", "name", "measured_on", *COLUMNS[body.kind]}
    return {k: v for k, v in body.model_dump(mode="json").items() if k not in skip}


def _store(session, line_id: str, body: Any, arrays: dict, user: str) -> MeasurementOut:
    line = get_line_or_404(session, line_id)
    if line.archived_at is not None:
        raise lines.archived_refusal(line, ["path", "line_id"])
    names = COLUMNS[body.kind]
    x = arrays[names[0]]
    row = MeasurementRow(
        line_id=line.id,
        line_version=line.version,
        kind=body.kind,
        name=body.name,
        measured_on=body.measured_on,
        fields=_fields(body),
        from_m=float(x[0]),
        to_m=float(x[-1]),
        samples=int(x.size),
        columns=list(names),
        data=measurements.pack(arrays, names),
        created_by=user,
    )
    session.add(row)
    session.flush()
    audit.record(
        session,
        user,
        "measurement.create",
        "measurement",
        row.id,
        after=measurements.measurement_state(row),
    )
    session.commit()
    return MeasurementOut.model_validate(row)


@router.post(
    "/lines/{line_id}/measurements",
    status_code=201,
    response_model=MeasurementOut,
    responses=UPLOAD_ERRORS,
    openapi_extra=UPLOAD_BODY,
    summary="Upload a measurement for calibration (CSV multipart or JSON): loaded_deflection "
    "or axle_box_acceleration",
)
async def create_measurement(
    line_id: LineId, request: Request, session: SessionDep, principal: EngineerDep
) -> MeasurementOut:
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    await run_in_threadpool(lines.refuse_archived, session, line_id, ["path", "line_id"])
    await run_in_threadpool(get_line_or_404, session, line_id)
    request = await _decoded(line_id, request)
    if ctype == "multipart/form-data":
        body, arrays = await _from_form(line_id, request)
    elif ctype == "application/json":
        body, arrays = await run_in_threadpool(_from_json, line_id, await request.body())
    else:
        raise error(
            415,
            "send the measurement as multipart/form-data (a CSV in 'file') or application/json",
            ["header", "content-type"],
            "unsupported_media_type",
        )
    return await run_in_threadpool(_store, session, line_id, body, arrays, principal.name)


# each kind's request model, by its ``kind`` tag
MODELS = {
    get_args(m.model_fields["kind"].annotation)[0]: m
    for m in (LoadedDeflectionIn, AxleBoxAccelerationIn)
}


def _field_type(prop: dict[str, Any]) -> str:
    """number, integer or text: how the upload form takes a field of the JSON schema."""
    types = [prop.get("type")] + [a.get("type") for a in prop.get("anyOf", [])]
    for t in ("number", "integer"):
        if t in types:
            return t
    return "text"


def _kind_fields(kind: str) -> list[dict[str, Any]]:
    """The upload's fields of ``kind`` besides its columns, from its request model."""
    schema = MODELS[kind].model_json_schema()
    skip = {"kind", "name", "measured_on", *COLUMNS[kind]}
    required = set(schema.get("required", []))
    return [
        {
            "name": k,
            "type": _field_type(p),
            "required": k in required,
            "description": p.get("description"),
        }
        for k, p in schema["properties"].items()
        if k not in skip
    ]


@router.get(
    "/measurement-kinds",
    response_model=MeasurementKindsOut,
    summary="The measurement kinds: their columns, their fields and what a calibration of each "
    "can fit (the upload and calibration forms read them)",
)
def list_measurement_kinds() -> dict[str, Any]:
    items = [
        {
            "kind": kind,
            "columns": list(cols),
            "fields": _kind_fields(kind),
            "parameters": None if KINDS.get(kind) is None else list(KINDS[kind]),
            "calibration": None if KINDS.get(kind) is None else view(kind),
        }
        for kind, cols in COLUMNS.items()
    ]
    return {"items": items, "parameters": list(PARAMETERS)}


@router.get(
    "/lines/{line_id}/measurements",
    response_model=dict[str, list[MeasurementOut]],
    responses=ERRORS,
    summary="A line's measurements, newest first",
)
def list_line_measurements(line_id: LineId, session: SessionDep) -> dict:
    get_line_or_404(session, line_id)
    rows = measurements.list_measurements(session, line_id)
    return {"items": [MeasurementOut.model_validate(r) for r in rows]}


def _get(session, mid: int) -> MeasurementRow:
    row = session.get(MeasurementRow, mid)
    if row is None:
        raise not_found("measurement", mid, ["path", "measurement_id"])
    return row


@router.get(
    "/measurements/{measurement_id}",
    response_model=MeasurementOut,
    responses=ERRORS,
    summary="One measurement: kind, fields, extent",
)
def get_measurement(measurement_id: MeasurementId, session: SessionDep) -> MeasurementOut:
    return MeasurementOut.model_validate(_get(session, measurement_id))


@router.get(
    "/measurements/{measurement_id}/profile",
    response_model=MeasurementProfileOut,
    responses=ERRORS,
    summary="The measured columns along the chainage",
)
def get_measurement_profile(measurement_id: MeasurementId, session: SessionDep) -> dict:
    row = measurements.get_with_data(session, measurement_id)
    if row is None:
        raise not_found("measurement", measurement_id, ["path", "measurement_id"])
    cols = measurements.unpack(row)
    x_name = row.columns[0]
    return {
        "kind": row.kind,
        "chainage_m": cols[x_name].tolist(),
        "values": {c: cols[c].tolist() for c in row.columns[1:]},
    }


@router.delete(
    "/measurements/{measurement_id}",
    status_code=204,
    responses=ERRORS,
    summary="Delete a measurement",
)
def delete_measurement(
    measurement_id: MeasurementId, session: SessionDep, principal: EngineerDep
) -> None:
    row = _get(session, measurement_id)
    used = calibrations.using_measurement(session, row.id)
    if used:
        raise error(
            409,
            f"measurement {row.id} is used by calibration{'s' if len(used) > 1 else ''} "
            f"{', '.join(map(str, used))}: delete "
            f"{'them' if len(used) > 1 else 'it'} first (DELETE /calibrations/{{id}})",
            ["path", "measurement_id"],
            "measurement_in_use",
            calibrations=used,
        )
    audit.record(
        session,
        principal.name,
        "measurement.delete",
        "measurement",
        row.id,
        before=measurements.measurement_state(row),
    )
    session.delete(row)
    session.commit()
