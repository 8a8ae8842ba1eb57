"""The body of ``GET /lines/{id}/sections.geojson`` (issue 25): a GeoJSON FeatureCollection
(RFC 7946) with one LineString per line section, cut from the line's geometry by chainage,
its properties the section, the study's worst level and alerts, and the forecast's years."""

from __future__ import annotations

from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.core.models import AlertRow, ForecastRow, LineVersionRow, StudyRow
from trackvib.service.lines import geometry as line_geometry
from trackvib.service.studies import views
from trackvib.service.studies.report import km

ALERT_FIELDS = ("id", "quantity", "level", "status", "value", "limit", "unit", "run_index")


def _alerts(session: Session, study: StudyRow) -> dict[str, list[dict[str, Any]]]:
    """The study's alerts per section id, oldest first, each as ``ALERT_FIELDS`` and where."""
    rows = session.scalars(
        select(AlertRow).where(AlertRow.study_id == study.id).order_by(AlertRow.id)
    )
    out: dict[str, list[dict[str, Any]]] = {}
    for a in rows:
        item = {k: getattr(a, k) for k in ALERT_FIELDS}
        out.setdefault(a.section_id, []).append({**item, "chainage_m": a.chainage_m})
    return out


def _years(item: dict[str, Any]) -> dict[str, Any]:
    """A forecast item's years to each level, with any band fields it has (every key that
    starts with ``years_to_``: years_to_alert, years_to_alert_p10, ...)."""
    return {k: v for k, v in item.items() if k.startswith("years_to_")}


def feature_collection(
    session: Session,
    ver: LineVersionRow,
    study: StudyRow | None,
    forecast: ForecastRow | None,
) -> dict[str, Any]:
    """The FeatureCollection of line version ``ver`` (which has a geometry); the study's and
    the forecast's fields when given (else null)."""
    sections = list(ver.sections or [])
    pieces = line_geometry.cut(ver.geometry, [(s["start_m"], s["end_m"]) for s in sections])
    studied = {s["section_id"]: s for s in views.section_rows(study)} if study else {}
    alerts = _alerts(session, study) if study else {}
    years = {i["section_id"]: _years(i) for i in (forecast.items or [])} if forecast else {}
    features = []
    for sec, coords in zip(sections, pieces, strict=True):
        sid = sec["id"]
        st = studied.get(sid)
        props: dict[str, Any] = {
            "section_id": sid,
            "label": sec.get("label") or "",
            "start_m": sec["start_m"],
            "end_m": sec["end_m"],
            "km_from": km(sec["start_m"]),
            "km_to": km(sec["end_m"]),
            "study_id": study.id if study else None,
            "worst_level": st["worst_level"] if st else None,
            "assessed": bool(st["assessed"]) if st else None,
            "alerts": alerts.get(sid, []),
            "forecast_id": forecast.id if forecast else None,
            **years.get(sid, {}),
        }
        geometry = None if coords is None else {"type": "LineString", "coordinates": coords}
        features.append({"type": "Feature", "id": sid, "geometry": geometry, "properties": props})
    return {
        "type": "FeatureCollection",
        "line_id": ver.line_id,
        "line_version": ver.version,
        "features": features,
    }
