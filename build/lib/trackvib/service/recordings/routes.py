"""Geometry recordings of a line: upload (CSV multipart or JSON), list, read, profile, delete.
The EN 13848 quality is computed on upload with the line's current version and a limit set."""

from __future__ import annotations

import re
from typing import Annotated, Any, BinaryIO

from fastapi import APIRouter, HTTPException, Path, Query, Request
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError
from starlette.datastructures import UploadFile

from trackvib.geometry import RecordingError, profile_from_arrays, read_csv
from trackvib.geometry import recording as fmt
from trackvib.service.api.deps import (
    AS_VIEWER,
    EngineerDep,
    SessionDep,
    SettingsDep,
    error,
    not_found,
)
from trackvib.service.audit import trail as audit
from trackvib.service.core.models import RecordingProfileRow, RecordingRow
from trackvib.service.core.openapi import model_ref
from trackvib.service.core.schemas import DbId, ErrorOut
from trackvib.service.limits.store import get_default_limit_set, get_limit_set
from trackvib.service.lines import store as lines
from trackvib.service.lines.routes import LineId, get_line_or_404
from trackvib.service.recordings import compare as recording_compare
from trackvib.service.recordings import store as recordings
from trackvib.service.recordings.schemas import CompareOut, ProfileOut, RecordingIn, RecordingOut

router = APIRouter(tags=["recordings"], dependencies=AS_VIEWER)
RecordingId = Annotated[DbId, Path()]
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}, 422: {"model": ErrorOut}}
UPLOAD_ERRORS = {**ERRORS, 413: {"model": ErrorOut}, 415: {"model": ErrorOut}}
CSV_FORM = {
    "type": "object",
    "required": ["file"],
    "properties": {
        "file": {
            "type": "string",
            "format": "binary",
            "description": "CSV (or the CSV gzip-compressed, .csv.gz), a header line then "
            "chainage_m,longitudinal_level_mm[,longitudinal_level_right_mm]; delimiter comma, "
            "semicolon or tab; with a semicolon or tab a decimal comma is read too",
        },
        "name": {"type": "string", "maxLength": 200, "description": "default: the file name"},
        "recorded_on": {"type": "string", "format": "date"},
        "sign": {
            "type": "string",
            "enum": list(fmt.SIGNS),
            "default": fmt.DEFAULT_SIGN,
            "description": "how the levels are signed (the profile is stored in "
            f"{fmt.STORED_SIGN!r})",
        },
        "limit_set": {"type": "string", "maxLength": 100},
    },
}
FORM_FIELDS = ("name", "recorded_on", "sign", "limit_set")
GZIP_MAGIC = b"\x1f\x8b"
UPLOAD_PATH = r"/lines/[^/]+/recordings/?"


def body_limit(settings, prefix: str) -> tuple[str, re.Pattern[str], int, str]:
    """The recording upload's own body limit, for main.BodySizeLimit: (method, path regex,
    max bytes, the 413 text telling the limit and what to do)."""
    n = settings.max_recording_body_bytes
    msg = (
        f"recording upload larger than {n / 1e6:g} MB (TRACKVIB_MAX_RECORDING_BODY_BYTES): "
        "gzip the CSV and upload the .csv.gz (a recording's CSV packs to a third or less), "
        "or split the recording"
    )
    return "POST", re.compile(f"^{re.escape(prefix)}{UPLOAD_PATH}$"), n, msg


UPLOAD_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "application/json": {"schema": model_ref(RecordingIn)},
            "multipart/form-data": {"schema": CSV_FORM},
        },
    }
}


def _unprocessable(items: list[dict[str, Any]]) -> HTTPException:
    return HTTPException(status_code=422, detail=items)


def _column_error(line_id: str, err: RecordingError, csv_rows: bool) -> HTTPException:
    col = err.column or "file"
    where = ""
    if err.row is not None:
        where = f" (CSV line {err.row + 2})" if csv_rows else f" (sample {err.row})"
    return _unprocessable(
        [
            {
                "loc": ["body", col],
                "msg": f"recording for line {line_id!r}, column {col!r}{where}: {err.msg}",
                "type": "bad_recording",
                "row": err.row,
            }
        ]
    )


def _unpacked(line_id: str, data: bytes, where: list[str]) -> bytes:
    """``data`` gunzipped (413 beyond geometry.recording.MAX_CSV_BYTES, 422 if unreadable)."""
    try:
        return fmt.gunzip(data)
    except fmt.RecordingTooLargeError as err:
        raise error(
            413, f"recording for line {line_id!r}: {err.msg}", where, "body_too_large"
        ) from None
    except RecordingError as err:
        raise error(422, f"recording for line {line_id!r}: {err.msg}", where) from None


async def _decoded(line_id: str, request: Request) -> Request:
    """The request with its body decoded by its Content-Encoding (none or gzip; 415 else)."""
    enc = request.headers.get("content-encoding", "").strip().lower()
    if enc in ("", "identity"):
        return request
    if enc != "gzip":
        raise error(
            415,
            f"Content-Encoding {enc!r} is not read: send the body as it is or gzip-compressed "
            "(Content-Encoding: gzip)",
            ["header", "content-encoding"],
            "unsupported_media_type",
        )
    body = await run_in_threadpool(_unpacked, line_id, await request.body(), ["body"])
    sent = False

    async def receive() -> dict[str, Any]:
        nonlocal sent
        if sent:
            return {"type": "http.disconnect"}
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return Request(request.scope, receive)


def _from_json(line_id: str, raw: bytes) -> tuple[RecordingIn, Any]:
    try:
        body = RecordingIn.model_validate_json(raw)  # strict, JSON rules (dates as text)
    except ValidationError as err:
        items = []
        for e in err.errors():
            loc = ["body", *e.get("loc", ())]
            col = loc[1] if len(loc) > 1 else "body"
            items.append(
                {
                    "loc": loc,
                    "msg": f"recording for line {line_id!r}, field {col!r}: {e.get('msg')}",
                    "type": e.get("type", "value_error"),
                }
            )
        raise _unprocessable(items) from None
    try:
        profile = profile_from_arrays(
            body.chainage_m,
            body.longitudinal_level_mm,
            body.longitudinal_level_right_mm,
            sign=body.sign,
        )
    except RecordingError as err:
        raise _column_error(line_id, err, csv_rows=False) from None
    return body, profile


def _read_upload(file: BinaryIO, sign: str) -> Any:
    """The uploaded CSV (or .csv.gz, found by its content) read as a stream from its spooled
    file, in a worker thread: the sample cap stops the reading (geometry.recording.read_csv)."""
    file.seek(0)
    return read_csv(file, sign=sign)


async def _from_form(line_id: str, request: Request) -> tuple[RecordingIn, Any]:
    try:
        form = await request.form()
    except Exception as err:  # a malformed multipart body is the input's fault
        raise error(422, f"unreadable multipart body: {err}", ["body"], "bad_multipart") from None
    upload = form.get("file")
    if not isinstance(upload, UploadFile):
        raise error(
            422,
            f"recording for line {line_id!r}: the CSV goes in the form field 'file'",
            ["body", "file"],
            "missing",
        )
    fields = {k: form.get(k) for k in FORM_FIELDS}
    if not all(isinstance(v, str | None) for v in fields.values()):
        raise error(422, f"{', '.join(FORM_FIELDS)} are text fields", ["body"])
    meta: dict[str, Any] = {
        "name": fields["name"] or upload.filename or "recording",
        "recorded_on": fields["recorded_on"] or None,
        "limit_set": fields["limit_set"] or None,
        "chainage_m": [],
        "longitudinal_level_mm": [],
    }
    if fields["sign"]:
        meta["sign"] = fields["sign"]
    try:
        body = RecordingIn.model_validate(meta, strict=False)  # form fields are all text
    except ValidationError as err:
        raise _unprocessable(
            [
                {
                    "loc": ["body", *e.get("loc", ())],
                    "msg": f"recording for line {line_id!r}: {e.get('msg')}",
                    "type": e.get("type", "value_error"),
                }
                for e in err.errors()
            ]
        ) from None
    try:
        profile = await run_in_threadpool(_read_upload, upload.file, body.sign)
    except fmt.RecordingTooLargeError as err:
        raise error(
            413, f"recording for line {line_id!r}: {err.msg}", ["body", "file"], "body_too_large"
        ) from None
    except fmt.RecordingFileError as err:
        raise error(422, f"recording for line {line_id!r}: {err.msg}", ["body", "file"]) from None
    except RecordingError as err:
        raise _column_error(line_id, err, csv_rows=True) from None
    return body, profile


def _store(session, line_id: str, body: RecordingIn, profile, user: str) -> RecordingOut:
    line = get_line_or_404(session, line_id)
    if line.archived_at is not None:  # archived while the upload was read: still refused
        raise lines.archived_refusal(line, ["path", "line_id"])
    ver = lines.get_version(session, line.id, line.version)
    if body.limit_set:
        limit_set = get_limit_set(session, body.limit_set)
        if limit_set is None:
            raise not_found("limit set", repr(body.limit_set), ["body", "limit_set"])
    else:
        limit_set = get_default_limit_set(session)
    quantities = dict(limit_set.quantities or {}) if limit_set else {}
    quality, _ = recordings.quality(
        profile,
        list(ver.sections or []) if ver else [],
        quantities,
        limit_set.name if limit_set else "none",
        limit_set.version if limit_set else None,
    )
    row = RecordingRow(
        line_id=line.id,
        line_version=line.version,
        name=body.name,
        recorded_on=body.recorded_on,
        from_m=float(profile.chainage_m[0]),
        to_m=float(profile.chainage_m[-1]),
        samples=profile.samples,
        sample_interval_m=profile.sample_interval_m,
        columns=profile.columns,
        sign=body.sign,
        quality=quality,
        created_by=user,
    )
    session.add(row)
    session.flush()
    blob = recordings.pack_profile(profile)
    blob.recording_id = row.id
    session.add(blob)
    recordings.raise_recording_alerts(session, row)  # its checks, alerts per line section
    audit.record(
        session,
        user,
        "recording.create",
        "recording",
        row.id,
        after=recordings.recording_state(row),
    )
    session.commit()
    return RecordingOut.model_validate(row)


@router.post(
    "/lines/{line_id}/recordings",
    status_code=201,
    response_model=RecordingOut,
    responses=UPLOAD_ERRORS,
    openapi_extra=UPLOAD_BODY,
    summary="Upload a geometry recording (CSV multipart or JSON); its quality is computed",
)
async def create_recording(
    line_id: LineId, request: Request, session: SessionDep, principal: EngineerDep
) -> RecordingOut:
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    # an archived line takes no recording (409, as its other writes): said before the body is read
    await run_in_threadpool(lines.refuse_archived, session, line_id, ["path", "line_id"])
    request = await _decoded(line_id, request)
    if ctype == "multipart/form-data":
        body, profile = await _from_form(line_id, request)
    elif ctype == "application/json":
        body, profile = await run_in_threadpool(_from_json, line_id, await request.body())
    else:
        raise error(
            415,
            "send the recording as multipart/form-data (a CSV in 'file') or application/json",
            ["header", "content-type"],
            "unsupported_media_type",
        )
    return await run_in_threadpool(_store, session, line_id, body, profile, principal.name)


@router.get(
    "/recording-format",
    summary="What a recording upload takes: columns, delimiters, decimal sign, sign "
    "conventions, size limits (the upload form states them)",
)
def recording_format(settings: SettingsDep) -> dict[str, Any]:
    return {
        "columns": list(fmt.COLUMNS),
        "required": list(fmt.REQUIRED),
        "delimiters": list(fmt.DELIMITERS),
        "delimiter_names": [fmt.DELIMITER_NAMES[d] for d in fmt.DELIMITERS],
        "decimal": "a point; with a semicolon or tab delimiter a comma too (12000,25;-1,5)",
        "signs": [
            {
                "value": k,
                "label": fmt.SIGN_LABELS[k],
                "description": v,
                "default": k == fmt.DEFAULT_SIGN,
            }
            for k, v in fmt.SIGNS.items()
        ],
        "default_sign": fmt.DEFAULT_SIGN,
        "stored_sign": fmt.STORED_SIGN,
        "max_upload_bytes": settings.max_recording_body_bytes,
        "max_csv_bytes": fmt.MAX_CSV_BYTES,
        "gzip": True,
    }


@router.get(
    "/lines/{line_id}/recordings",
    response_model=dict[str, list[RecordingOut]],
    responses=ERRORS,
    summary="A line's recordings, latest recorded first",
)
def list_line_recordings(line_id: LineId, session: SessionDep) -> dict:
    get_line_or_404(session, line_id)
    rows = recordings.list_recordings(session, line_id)
    return {"items": [RecordingOut.model_validate(r) for r in rows]}


def _of_line(session, line_id: str, rid: int, param: str) -> tuple[RecordingRow, Any]:
    """Recording ``rid`` of line ``line_id`` and its profile; a 422 naming ``param`` when it is
    unknown or belongs to another line."""
    row = session.get(RecordingRow, rid)
    profile = recordings.get_profile(session, rid) if row is not None else None
    if row is None or profile is None:
        raise error(422, f"recording {rid} not found", ["query", param], "not_found")
    if row.line_id != line_id:
        raise error(
            422,
            f"recording {rid} belongs to line {row.line_id!r}, not to line {line_id!r}",
            ["query", param],
            "other_line",
        )
    return row, profile


def _summary(row: RecordingRow) -> dict[str, Any]:
    return {
        "id": row.id,
        "name": row.name,
        "recorded_on": row.recorded_on,
        "from_m": row.from_m,
        "to_m": row.to_m,
        "sample_interval_m": row.sample_interval_m,
    }


@router.get(
    "/lines/{line_id}/recordings/compare",
    response_model=CompareOut,
    responses=ERRORS,
    summary="Two recordings of the line compared: D1 traces, difference b - a, SD per window",
)
def compare_recordings(
    line_id: LineId,
    session: SessionDep,
    a: Annotated[DbId, Query(description="the first (older) recording")],
    b: Annotated[DbId, Query(description="the second recording")],
    max_points: Annotated[
        int, Query(ge=100, le=200_000, description="points per trace at most, for display")
    ] = recording_compare.MAX_POINTS,
) -> dict[str, Any]:
    line = get_line_or_404(session, line_id)
    ver = lines.get_version(session, line.id, line.version)
    if a == b:
        raise error(422, f"a and b are the same recording ({a}): choose two", ["query", "b"])
    row_a, prof_a = _of_line(session, line_id, a, "a")
    row_b, prof_b = _of_line(session, line_id, b, "b")
    try:
        out = recording_compare.compare(
            prof_a, prof_b, list(ver.sections or []) if ver else [], max_points=max_points
        )
    except recording_compare.CompareError as err:
        raise error(
            422, f"recordings {a} and {b}: {err.msg}", ["query", err.param], "no_overlap"
        ) from None
    return {"line_id": line_id, "a": _summary(row_a), "b": _summary(row_b), **out}


def _get(session, rid: int) -> RecordingRow:
    row = session.get(RecordingRow, rid)
    if row is None:
        raise not_found("recording", rid, ["path", "recording_id"])
    return row


@router.get(
    "/recordings/{recording_id}",
    response_model=RecordingOut,
    responses=ERRORS,
    summary="One recording with its quality",
)
def get_recording(recording_id: RecordingId, session: SessionDep) -> RecordingOut:
    return RecordingOut.model_validate(_get(session, recording_id))


@router.get(
    "/recordings/{recording_id}/profile",
    response_model=ProfileOut,
    responses=ERRORS,
    summary="The recorded and the D1-filtered longitudinal level, mm, along the chainage",
)
def get_recording_profile(recording_id: RecordingId, session: SessionDep) -> dict:
    _get(session, recording_id)
    profile = recordings.get_profile(session, recording_id)
    if profile is None:
        raise not_found("profile of recording", recording_id, ["path", "recording_id"])
    from trackvib.geometry import d1_filter

    def mm(a) -> list[float]:
        return [round(float(v), 4) for v in a]

    x = profile.chainage_m
    out: dict[str, Any] = {
        "sign": fmt.STORED_SIGN,
        "chainage_m": mm(x),
        "longitudinal_level_mm": mm(profile.longitudinal_level_mm),
        "d1_mm": mm(d1_filter(x, profile.longitudinal_level_mm / 1000.0) * 1000.0),
    }
    right = profile.longitudinal_level_right_mm
    if right is not None:
        out["longitudinal_level_right_mm"] = mm(right)
        out["d1_right_mm"] = mm(d1_filter(x, right / 1000.0) * 1000.0)
    return out


@router.delete(
    "/recordings/{recording_id}",
    status_code=204,
    responses=ERRORS,
    summary="Delete a recording and its profile (409 while a study uses it)",
)
def delete_recording(
    recording_id: RecordingId, session: SessionDep, principal: EngineerDep
) -> None:
    row = _get(session, recording_id)
    used = recordings.recording_in_use(session, recording_id)
    if used:
        raise error(
            409, f"recording {recording_id} is in use: {used}", ["path", "recording_id"], "in_use"
        )
    audit.record(
        session,
        principal.name,
        "recording.delete",
        "recording",
        row.id,
        before=recordings.recording_state(row),
    )
    blob = session.get(RecordingProfileRow, row.id)
    if blob is not None:
        session.delete(blob)
    session.delete(row)
    session.commit()
