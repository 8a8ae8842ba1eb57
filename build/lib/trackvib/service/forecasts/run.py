"""Settlement forecasts in the service (issue 13): the inputs from a finished study, the pure
``trackvib.forecast`` package run on them, the measured trend of the line's recordings beside
the model, storage, and the line's maintenance plan.

Inputs of a forecast (see docs/forecast.md, "Service"):

* pressures: the study's stitched envelopes ``ballast_pressure_kPa`` and
  ``subgrade_pressure_kPa`` per run along the chainage (one passage's peak per sleeper);
* axle load per run: 2 x the run's static wheel load (``max_static_wheel_load_kN`` of the
  run's stitched sections; the model is per rail, the axle carries two wheels);
* traffic: the request's, else the study's own ``traffic``;
* recorded SD per section: ``max_sd_mm`` of the quality of the recording the request names
  (``recording_id``, one of the line's), else of the line's newest recording (by date, then
  upload: a recording newer than the study's is where the track is now), else none;
* limits: the ``longitudinal_level_sd_mm`` rule of the study's limit snapshot (the shipped
  default where a set predates the geometry quantities), in the order of checks.LEVELS.

The measured trend: with recordings of the line on two or more dates, the D1 SD of each
section (``max_sd_mm``) is fitted against cumulative tonnage, the tonnage at each date being
the forecast's MGT per year x the years since the first date (assumed: the forecast's traffic
has run steadily since then). Recordings of the same date count as one point (the mean of
their SDs). The linear fit is used unless the exponential one has a smaller residual (both
exact with two dates: then linear). It is set beside the modelled SD on the forecast's time
axis (years from the forecast's starting recording) with the difference, and carries the
fit's warnings (fewer than 3 points, read more than 3 spans beyond its data). Each of its years
has its band: the trend's from the fit's covariance (none through two dates:
``measured_band_note`` says so), the model's the section's own. Without a trend,
``measured_note`` says why.

Calibration (issue 21): the line's dated recordings up to the starting one give each section
its history of recorded SDs (years before the start, 365.25-day years; the forecast's traffic
taken as steady over them, as for the trend); ``calibrate`` (default ``per_section`` when a
section has recordings on two or more dates, else ``none``) fits the model to them, every
year gets its p10/p50/p90 band, and with three or more dates ``holdout`` predicts the latest.
"""

from __future__ import annotations

import math
from datetime import date, timedelta
from typing import Any

import numpy as np
from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib import forecast as fc
from trackvib.forecast.formations import formation_warnings
from trackvib.forecast.section import MAX_YEARS
from trackvib.service.core.models import ForecastRow, RecordingRow, StudyRow
from trackvib.service.jobs.lifecycle import JobStatus
from trackvib.service.limits import checks
from trackvib.service.lines import store as lines
from trackvib.service.recordings.store import SD, geometry_rules, list_recordings
from trackvib.service.studies import settle, views

DAYS_PER_YEAR = 365.25  # years between recording dates and for the plan's dates (Julian year)
PROFILE_EVERY_YEARS = 1.0  # the time slider's step


class ForecastInputError(ValueError):
    """A request the forecast cannot take; ``errors`` are ``{"loc", "msg"}`` (loc from the
    body)."""

    def __init__(self, errors: list[dict[str, Any]]) -> None:
        super().__init__("; ".join(e["msg"] for e in errors))
        self.errors = errors


def _body_errors(err: fc.ForecastError) -> ForecastInputError:
    return ForecastInputError(
        [{"loc": ["body", *e.get("loc", [])], "msg": e["msg"]} for e in err.errors]
    )


def check_request(
    study: StudyRow, model: str, years: float, traffic: list | None, params: dict | None
) -> list[dict[str, Any]]:
    """The model, its params, the horizon and the traffic checked before anything is stored;
    returns the traffic used. ForecastInputError with loc in the body."""
    try:
        m = fc.get_model(model)
    except fc.ForecastError as err:
        raise _body_errors(err) from None
    try:
        m.params(params)
    except fc.ForecastError as err:
        raise _body_errors(_under(err, "params")) from None
    if not 0 < years <= MAX_YEARS:
        raise ForecastInputError(
            [{"loc": ["body", "years"], "msg": f"years must be > 0 and <= {MAX_YEARS:g}"}]
        )
    return list(traffic_used(study, traffic)[0])


def traffic_used(
    study: StudyRow, traffic: list | None
) -> tuple[list[dict[str, Any]], tuple[fc.TrafficEntry, ...]]:
    """The request's traffic, else the study's own, as given and as checked against the
    study's runs. ForecastInputError with loc in the body."""
    used = traffic if traffic is not None else study.traffic
    if not used:
        raise ForecastInputError(
            [
                {
                    "loc": ["body", "traffic"],
                    "msg": f"study {study.id} has no traffic: give the traffic of its runs "
                    '([{"run": 0, "trains_per_day": ..., "axles_per_train": ...}])',
                }
            ]
        )
    try:
        entries = fc.parse_traffic(used, len(study.runs))
    except fc.ForecastError as err:
        raise _body_errors(err) from None
    return list(used), entries


def traffic_preview(study: StudyRow, traffic: list | None) -> dict[str, Any]:
    """The yearly traffic a forecast of ``study`` would take from ``traffic`` (else the
    study's own): the axle load of each run and, per entry, passages, load cycles, train mass
    and MGT per year, with the total (the same functions and axle loads as :func:`compute`,
    so the figure is the one a forecast stores). ForecastInputError with loc in the body; a
    run without a static wheel load is an error of the study (``loc`` ``["body",
    "study_id"]``)."""
    _, entries = traffic_used(study, traffic)
    loads = axle_loads_kN(study)
    missing = sorted({e.run for e in entries if not loads[e.run] > 0})
    if missing:
        raise ForecastInputError(
            [
                {
                    "loc": ["body", "study_id"],
                    "msg": f"study {study.id} has no static wheel load for run(s) "
                    f"{', '.join(map(str, missing))}: its sections are not assessed",
                }
            ]
        )
    yearly = fc.annual_traffic(entries, loads)
    return {
        "study_id": study.id,
        "axle_load_kN": [q if q > 0 else None for q in loads],
        "items": [t.to_dict() for t in yearly],
        "mgt_per_year": fc.total_mgt_per_year(yearly),
    }


def _under(err: fc.ForecastError, field: str) -> fc.ForecastError:
    """Errors of a part of the body (``params``) located under that field."""
    return fc.ForecastError(
        [
            {**e, "loc": e["loc"] if e["loc"][:1] == [field] else [field, *e["loc"]]}
            for e in err.errors
        ]
    )


def sd_limits(study: StudyRow) -> dict[str, float | None]:
    """The ``longitudinal_level_sd_mm`` levels of the study's limit snapshot, mildest first."""
    rule = geometry_rules(study.limits or {})[0].get(SD) or {}
    if not rule.get("enabled", True):
        return {lv: None for lv in checks.LEVELS}
    return {lv: (None if rule.get(lv) is None else float(rule[lv])) for lv in checks.LEVELS}


def axle_loads_kN(study: StudyRow) -> list[float]:
    """2 x each run's static wheel load (kN), from the run's stitched sections."""
    loads = []
    for r in range(len(study.runs)):
        wheel = [
            s.get("max_static_wheel_load_kN")
            for s in study.sections or []
            if s.get("run") == r and s.get("max_static_wheel_load_kN")
        ]
        loads.append(2.0 * float(max(wheel)) if wheel else float("nan"))
    return loads


def starting_recording(
    session: Session, study: StudyRow, recording_id: int | None = None
) -> RecordingRow | None:
    """The recording ``recording_id`` (one of the study's line, else ForecastInputError on
    ``recording_id``), else the line's newest (by date, then upload), even when newer than
    the study's own recording: the forecast starts from the track as last measured."""
    if recording_id is not None:
        row = session.get(RecordingRow, recording_id)
        if row is None or row.line_id != study.line_id:
            raise ForecastInputError(
                [
                    {
                        "loc": ["body", "recording_id"],
                        "msg": f"recording {recording_id} is not a recording of line "
                        f"{study.line_id!r} (GET /lines/{study.line_id}/recordings lists them)",
                    }
                ]
            )
        return row
    rows = list_recordings(session, study.line_id)
    if not rows:
        return None
    return max(rows, key=lambda r: (r.recorded_on or date.min, r.id))


def recorded_sd(row: RecordingRow | None) -> dict[str, float]:
    """``max_sd_mm`` per section id of a recording's quality (sections without one left out)."""
    if row is None:
        return {}
    return {
        s["section_id"]: float(s["max_sd_mm"])
        for s in (row.quality or {}).get("sections", [])
        if s.get("max_sd_mm") is not None
    }


def _pressures(study: StudyRow) -> dict[str, Any]:
    """Chainage and the (runs, sleepers) pressure arrays of both envelopes (None if absent)."""
    from trackvib.forecast.models import DRIVERS  # the envelopes a model reads (its one list)

    out: dict[str, Any] = {"chainage_m": None}
    for q in DRIVERS:
        try:
            x, p = fc.pressures_from_envelope(views.envelope(study, q)["runs"], q)
        except fc.ForecastError:
            out[q] = None
            continue
        if out["chainage_m"] is None:
            out["chainage_m"] = x
        elif len(x) != len(out["chainage_m"]):  # both envelopes share the stitched chainage
            raise fc.ForecastError([{"loc": [q], "msg": "the envelopes' chainages differ"}])
        out[q] = p
    return out


def sample_pressures(
    session: Session, study: StudyRow, chainage_m: np.ndarray
) -> tuple[list[dict[str, np.ndarray | None]], int]:
    """A probabilistic study's samples 1..N as the forecast's ``pressure_samples``: each
    sample's stitched pressure envelopes (``forecast.models.DRIVERS``) per run, on the
    study's chainage ``chainage_m`` (linear interpolation); a sample without an envelope of
    every driver (a failed window) is left out. Returns them and the number left out (none
    and 0 for a deterministic study)."""
    from trackvib.forecast.models import DRIVERS

    out, missing = [], 0
    for runs in settle.sample_envelopes(session, study):
        sample: dict[str, np.ndarray | None] = {}
        try:
            for q in DRIVERS:
                channel = views.ENVELOPES[q][0]
                rows = [
                    {"run": r, "chainage_m": env.get("x_m") or [], "values": env.get(channel) or []}
                    for r, env in sorted(runs.items())
                ]
                x, p = fc.pressures_from_envelope(rows, q)
                sample[q] = np.stack([np.interp(chainage_m, x, row) for row in p])
        except fc.ForecastError:
            missing += 1
            continue
        out.append(sample)
    return out, missing


def sd_history(
    session: Session, line_id: str, start: RecordingRow | None
) -> dict[str, list[tuple[float, float]]]:
    """Per section id, ``(years before the start, max_sd_mm)`` of each dated recording of the
    line up to the starting one (``start``'s date, else the newest); years <= 0."""
    rows = [r for r in list_recordings(session, line_id) if r.recorded_on is not None]
    if not rows:
        return {}
    now = start.recorded_on if start is not None and start.recorded_on else None
    now = now or max(r.recorded_on for r in rows)
    out: dict[str, list[tuple[float, float]]] = {}
    for r in sorted(rows, key=lambda r: (r.recorded_on, r.id)):
        if r.recorded_on > now:
            continue
        for sid, v in recorded_sd(r).items():
            if v > 0:
                out.setdefault(sid, []).append(((r.recorded_on - now).days / DAYS_PER_YEAR, v))
    return out


def calibrate_mode(requested: str | None, history: dict[str, list]) -> str:
    """The request's mode, else ``per_section`` when a section has recordings on two or more
    dates, else ``none`` (issue 21's default)."""
    if requested is not None:
        return requested
    dated = (len({round(y, 6) for y, _ in pts}) for pts in history.values())
    return "per_section" if any(n >= 2 for n in dated) else "none"


def study_formations(session: Session, study: StudyRow) -> dict[str | None, Any] | None:
    """The formation in effect per section id of the line version the study ran on (key None:
    the line's); None when the line has none."""
    ver = lines.get_version(session, study.line_id, study.line_version)
    if ver is None:
        return None
    eff = lines.effective_formations(ver.formation, list(ver.sections or []))
    return eff if any(v is not None for v in eff.values()) else None


def compute(
    session: Session,
    study: StudyRow,
    model: str,
    years: float,
    traffic: list[dict[str, Any]],
    params: dict | None,
    start: RecordingRow | None = None,
    calibrate: str | None = None,
) -> dict[str, Any]:
    """Run the forecast from the recording ``start`` (:func:`starting_recording`); the fields
    of a ForecastRow (status succeeded, or failed with the package's message)."""
    history = sd_history(session, study.line_id, start)
    mode = calibrate_mode(calibrate, history)
    base: dict[str, Any] = {
        "calibrate": mode,
        "recording_id": None if start is None else start.id,
        "recorded_on": None
        if start is None or start.recorded_on is None
        else start.recorded_on.isoformat(),
    }
    sections = [
        {"id": s["section_id"], "start_m": s["start_m"], "end_m": s["end_m"]}
        for s in views.section_rows(study)
    ]
    limits = sd_limits(study)
    try:
        formations = study_formations(session, study)
        pr = _pressures(study)
        if pr["chainage_m"] is None:
            raise fc.ForecastError(
                [{"loc": ["study"], "msg": f"study {study.id} has no pressure envelopes"}]
            )
        samples, left_out = sample_pressures(session, study, pr["chainage_m"])
        result = fc.forecast_sections(
            model,
            chainage_m=pr["chainage_m"],
            ballast_pressure_kPa=pr["ballast_pressure_kPa"],
            subgrade_pressure_kPa=pr["subgrade_pressure_kPa"],
            traffic=traffic,
            axle_load_kN=axle_loads_kN(study),
            years=years,
            sections=sections,
            limits=limits,
            recorded_sd_mm=recorded_sd(start),
            params=params,
            history=history,
            calibrate=mode,
            formations=formations,
            pressure_samples=samples or None,
        )
    except fc.ForecastError as err:
        return {
            **base,
            "status": JobStatus.FAILED.value,
            "error": "; ".join(f"{'.'.join(map(str, e['loc']))}: {e['msg']}" for e in err.errors),
        }
    out = _with_item_notes(result.to_dict(), formations, len(samples), left_out)
    measured, note = measured_trends(session, study.line_id, start, result, limits)
    return {
        **base,
        "status": JobStatus.SUCCEEDED.value,
        "error": None,
        "params": out["params"],
        "items": out["items"],
        "warnings": out["warnings"],
        "mgt_per_year": out["mgt_per_year"],
        "profiles": result.profiles_to_dict(PROFILE_EVERY_YEARS),
        "measured": measured,
        "measured_note": note,
        "holdout": out["holdout"],
    }


def _with_item_notes(
    out: dict[str, Any], formations: dict | None, samples: int, left_out: int
) -> dict[str, Any]:
    """The forecast's dict with, per item, the formation it was forecast on (issue 21 item 1)
    and the study's samples in its band (issue 23), and a warning for samples left out."""
    for item in out["items"]:
        f = (formations or {}).get(item["section_id"])
        item["formation"] = f
        item["formation_warnings"] = [] if f is None else formation_warnings(f)
        item["band_study_samples"] = samples
    if left_out:
        out["warnings"].append(
            f"{left_out} of the study's {left_out + samples} samples have no pressure "
            "envelope (a failed window): left out of the band"
        )
    return out


def measured_trends(
    session: Session,
    line_id: str,
    start: RecordingRow | None,
    result: fc.Forecast,
    limits: dict[str, float | None],
) -> tuple[list[dict[str, Any]], str | None]:
    """Per section with recordings on two or more dates: the fitted trend against tonnage and
    its comparison with the modelled SD (see the module docstring); and, when no section has
    one, why (else None)."""
    rows = [r for r in list_recordings(session, line_id) if r.recorded_on is not None]
    note = no_trend_note(len(list_recordings(session, line_id)), [r.recorded_on for r in rows])
    if note is not None:
        return [], note
    if not result.mgt_per_year > 0:
        return [], "no traffic (0 MGT per year): the recordings cannot be placed on a tonnage"
    rows.sort(key=lambda r: (r.recorded_on, r.id))
    first = rows[0].recorded_on
    now = start.recorded_on if start is not None and start.recorded_on else rows[-1].recorded_on
    rate = result.mgt_per_year

    def mgt(d: date) -> float:
        return rate * (d - first).days / DAYS_PER_YEAR

    out = []
    for item in result.items:
        pts = [(r, recorded_sd(r).get(item.section_id)) for r in rows]
        pts = [(r, v) for r, v in pts if v is not None]
        dates = sorted({r.recorded_on for r, _ in pts})
        if len(dates) < 2:
            continue
        x = [mgt(d) for d in dates]  # one point per date: the mean SD of its recordings
        sd = [float(np.mean([v for r, v in pts if r.recorded_on == d])) for d in dates]
        fits = fc.fit_trends(x, sd, x_unit="MGT")
        fit = fits["linear"]
        expo = fits.get("exponential")
        if expo is not None and expo.rms_residual_mm < fit.rms_residual_mm - 1e-9:
            fit = expo
        cmp = fc.compare(
            item.section_id, fit, item.years, item.sd_mm, limits, mgt(now), rate, item.band
        )
        out.append(
            {
                **cmp.to_dict(),
                "x_unit": "MGT",
                "fit": fit.to_dict(),
                "recordings": [
                    {
                        "recording_id": r.id,
                        "recorded_on": r.recorded_on.isoformat(),
                        "mgt": round(mgt(r.recorded_on), 6),
                        "sd_mm": v,
                    }
                    for r, v in pts
                ],
            }
        )
    if not out:
        return [], "no section has a recorded SD on two or more dates: no measured trend"
    return out, None


def no_trend_note(recordings: int, dates: list[date]) -> str | None:
    """Why the line's recordings (``recordings`` in all, ``dates`` those of the dated ones)
    give no trend: fewer than two distinct dates; None when they can."""
    distinct = sorted(set(dates))
    if len(distinct) >= 2:
        return None
    undated = recordings - len(dates)
    tail = f" ({undated} undated, not counted)" if undated else ""
    if not distinct:
        return f"the line has {recordings} recording(s), none dated{tail}: no measured trend"
    if len(dates) == 1:
        return (
            f"the line has one dated recording ({distinct[0].isoformat()}){tail}: a measured "
            "trend needs recordings on two or more dates"
        )
    return (
        f"the line's {len(dates)} recordings share one date ({distinct[0].isoformat()}){tail}: "
        "recordings of the same date count as one, and a measured trend needs recordings on "
        "two or more dates"
    )


def create(
    session: Session,
    study: StudyRow,
    *,
    model: str,
    years: float,
    traffic: list | None,
    params: dict | None,
    user: str | None,
    recording_id: int | None = None,
    calibrate: str | None = None,
) -> ForecastRow:
    """Check, compute and add a forecast row (flushed, not committed); it starts from the
    recording ``recording_id``, else the line's newest."""
    used = check_request(study, model, years, traffic, params)
    start = starting_recording(session, study, recording_id)
    fields = compute(session, study, model, years, used, params, start, calibrate)
    row = ForecastRow(
        study_id=study.id,
        line_id=study.line_id,
        model=model,
        params=fields.pop("params", None) or dict(params or {}),
        years=float(years),
        traffic=used,
        created_by=user,
        **fields,
    )
    session.add(row)
    session.flush()
    return row


def forecast_out(
    row: ForecastRow, study: StudyRow | None, calibration_id: int | None = None
) -> dict[str, Any]:
    """The body of GET /forecasts/{id}; ``limits`` the SD levels the years_to_* refer to;
    ``calibration_id`` the calibration the study's line version came from."""
    return {
        **forecast_summary(row),
        "calibration_id": calibration_id,
        "params": row.params or {},
        "traffic": row.traffic,
        "limits": {"quantity": SD, **(sd_limits(study) if study is not None else {})},
        "items": list(row.items or []),
        "measured": row.measured or [],
        "measured_note": row.measured_note,
        "study_recording_id": None if study is None else study.recording_id,
        "warnings": row.warnings or [],
        "holdout": row.holdout,
    }


def forecast_summary(row: ForecastRow) -> dict[str, Any]:
    """A forecast without its arrays (lists)."""
    return {
        "id": row.id,
        "study_id": row.study_id,
        "line_id": row.line_id,
        "status": row.status,
        "error": row.error,
        "model": row.model,
        "calibrate": row.calibrate,
        "years_horizon": row.years,
        "mgt_per_year": row.mgt_per_year,
        "recording_id": row.recording_id,
        "recorded_on": row.recorded_on,
        "created_at": row.created_at,
        "created_by": row.created_by,
    }


def list_forecasts(
    session: Session, study_id: int | None, line_id: str | None, limit: int, offset: int
) -> tuple[list[ForecastRow], int]:
    """Forecasts, newest first, optionally of one study or one line; (page, total)."""
    q = select(ForecastRow)
    if study_id is not None:
        q = q.where(ForecastRow.study_id == study_id)
    if line_id:
        q = q.where(ForecastRow.line_id == line_id)
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(ForecastRow.id.desc()).limit(limit).offset(offset)).all()
    return list(rows), int(total)


# ---- the maintenance plan -------------------------------------------------------------


def _date_after(created: date, years: float | None) -> str | None:
    if years is None or not math.isfinite(years):
        return None
    return (created + timedelta(days=round(years * DAYS_PER_YEAR))).isoformat()


def plan(session: Session, line_id: str) -> list[dict[str, Any]]:
    """Each section of the line from its newest succeeded forecast, ordered by the median
    (p50) years to intervention (null last), then the other levels' medians from the most
    severe down (immediate action, then alert; null last each), then the chainage; each with
    the sections whose intervention band overlaps its own."""
    rows = session.scalars(
        select(ForecastRow)
        .where(ForecastRow.line_id == line_id, ForecastRow.status == JobStatus.SUCCEEDED.value)
        .order_by(ForecastRow.id.desc())
    ).all()
    newest: dict[str, tuple[ForecastRow, dict[str, Any]]] = {}
    for row in rows:
        for item in row.items or []:
            newest.setdefault(item["section_id"], (row, item))
    items = []
    for sid, (row, item) in newest.items():
        created = row.created_at.date()
        entry = {
            "section_id": sid,
            "start_m": item["start_m"],
            "end_m": item["end_m"],
            **{f"years_to_{lv}": item.get(f"years_to_{lv}") for lv in checks.LEVELS},
            **{  # forecasts made before issue 21 have no band
                f"years_to_{lv}_{q}": item[f"years_to_{lv}_{q}"]
                for lv in checks.LEVELS
                for q in BAND_QUANTILES
                if f"years_to_{lv}_{q}" in item
            },
            **{
                f"{lv}_date": _date_after(created, item.get(f"years_to_{lv}"))
                for lv in checks.LEVELS
            },
            "parameters_basis": item.get("parameters_basis", "uncalibrated"),
            "governing_quantity": SD,
            "model": row.model,
            "forecast_id": row.id,
            "study_id": row.study_id,
            "recording_id": row.recording_id,
            "recorded_on": row.recorded_on,
            "created_at": row.created_at,
        }
        entry["_median_dates"] = {
            lv: _date_after(created, item[f"years_to_{lv}_p50"])
            for lv in checks.LEVELS
            if f"years_to_{lv}_p50" in item
        }
        items.append(entry)
    items.sort(key=_plan_key)
    for entry in items:
        del entry["_median_dates"]
    _mark_overlaps(items)
    return items


BAND_QUANTILES = ("p10", "p50", "p90")  # the band fields of every year (trackvib.forecast)


def _band(item: dict[str, Any], level: str) -> tuple[float, float] | None:
    """``(p10, p90)`` years of ``level`` (p90 None: beyond the horizon); None: no band."""
    lo, hi = item.get(f"years_to_{level}_p10"), item.get(f"years_to_{level}_p90")
    if lo is None:
        return None
    return float(lo), math.inf if hi is None else float(hi)


def _mark_overlaps(items: list[dict[str, Any]]) -> None:
    """``overlaps``: the other sections whose p10-p90 band of the plan's level overlaps this
    one's (their order then is within what the forecast can resolve)."""
    for a in items:
        ba = _band(a, PLAN_LEVEL)
        a["overlaps"] = [
            b["section_id"]
            for b in items
            if b is not a
            and ba is not None
            and (bb := _band(b, PLAN_LEVEL)) is not None
            and ba[0] <= bb[1]
            and bb[0] <= ba[1]
        ]


PLAN_LEVEL = "intervention"  # the level the plan orders by (issue 13: "earliest intervention")


def _plan_order() -> list[str]:
    """The levels the plan sorts by: the intervention date, then the other levels' dates from
    the most severe down."""
    return [PLAN_LEVEL, *[lv for lv in reversed(checks.LEVELS) if lv != PLAN_LEVEL]]


def plan_ordering() -> str:
    """The plan's order in words (GET /lines/{id}/plan "ordering"), from the sort key's list."""
    first, *rest = [lv.replace("_", " ") for lv in _plan_order()]
    then = ", then ".join(f"the earliest median {lv} date" for lv in rest)
    return (
        f"the earliest median (p50) {first} date first, then {then}, then the chainage; "
        "a section that does not reach a level within the forecast's horizon comes after "
        "those that do; overlaps lists the sections whose p10-p90 intervention band "
        "overlaps"
    )


def _plan_key(item: dict[str, Any]) -> tuple:
    """The date of each level in ``_plan_order`` (its median's, ``_median_dates``, where the
    forecast has a band), None last; then the chainage."""
    key: list[Any] = []
    medians = item.get("_median_dates", {})
    for lv in _plan_order():
        d = medians[lv] if lv in medians else item.get(f"{lv}_date")
        key += [d is None, d or ""]
    return (*key, item["start_m"])
