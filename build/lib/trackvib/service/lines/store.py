"""Lines and their versions: checks of a line body and reads/writes (no web: the routes turn
``LineProblem`` into 422s)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from trackvib.forecast.errors import ForecastError
from trackvib.forecast.formations import formation_warnings, resolve_formation
from trackvib.service.audit import trail as audit
from trackvib.service.core import solver_adapter
from trackvib.service.core.errors import RefusalError, refusal
from trackvib.service.core.models import LineRow, LineVersionRow, RecordingRow, utcnow
from trackvib.service.lines import geometry as line_geometry
from trackvib.service.studies.report import km


@dataclass(frozen=True)
class LineProblem:
    loc: list[str | int]  # inside the body, e.g. ["sections", 1, "start_m"]
    msg: str
    type: str = "value_error"


def _prune(d: Any) -> Any:
    """A dict without empty sub-dicts (the solver's defaults dump as {})."""
    if isinstance(d, dict):
        out = {k: _prune(v) for k, v in d.items()}
        return {k: v for k, v in out.items() if v != {}}
    return d


def _shorter_than_a_bay(track: Any, sec: dict[str, Any], overrides: dict[str, Any]) -> str:
    """Why a section is shorter than one sleeper bay of its track, or "" (not shorter, or the
    end is not after the start: reported apart). Chainages are metres: a section typed as
    decimal kilometres ("12.000" to "12.300") arrives a few metres long."""
    length = sec["end_m"] - sec["start_m"]
    bay = solver_adapter.sleeper_spacing_m(track, overrides)
    if bay is None or length <= 0 or length >= bay:
        return ""
    return (
        f"section {sec['id']!r} is {length:g} m long ({sec['start_m']:g} to {sec['end_m']:g} m), "
        f"shorter than one sleeper bay ({bay:g} m): chainages are in metres. For kilometres "
        f"send metres ({sec['start_m'] * 1000:g}), or in the dashboard type km+m "
        f"({km(sec['start_m'] * 1000)} for km {sec['start_m']:g})"
    )


SUBGRADE_KEYS = ("stiffness_N_per_m", "modulus_Pa_per_m", "rigid")  # what a formation sets


def given_formation(formation: dict[str, Any] | None) -> dict[str, Any] | None:
    """A formation body without its unset fields (None: no formation)."""
    if not formation:
        return None
    out = {k: v for k, v in formation.items() if v is not None}
    return out or None


def _formation_problems(
    formation: dict[str, Any] | None, track: Any, sections: list[dict[str, Any]]
) -> list[LineProblem]:
    """A line formation complete by itself, each section's complete over it, and no subgrade
    set both by a formation and by a track (the formation's stiffness is the subgrade's)."""
    problems: list[LineProblem] = []
    if formation is not None:
        try:
            resolve_formation(formation, None)
        except ForecastError as err:
            problems += [
                LineProblem(e["loc"], e["msg"], "formation_incomplete") for e in err.errors
            ]
        sub = (track.get("subgrade") or {}) if isinstance(track, dict) else {}
        problems += [
            LineProblem(
                ["track", "subgrade", k],
                f"the line's formation sets the subgrade (formation.stiffness_N_per_m): "
                f"leave subgrade.{k} out of the track",
                "formation_conflict",
            )
            for k in SUBGRADE_KEYS
            if k in sub
        ]
    for i, sec in enumerate(sections):
        own = given_formation(sec.get("formation"))
        if own is not None:
            try:
                resolve_formation(formation, own)
            except ForecastError as err:
                problems += [
                    LineProblem(["sections", i, *e["loc"]], e["msg"], "formation_incomplete")
                    for e in err.errors
                ]
        if formation is None and own is None:
            continue
        sub = (sec.get("track") or {}).get("subgrade") or {}
        problems += [
            LineProblem(
                ["sections", i, "track", "subgrade", k],
                f"section {sec['id']!r} has a formation, which sets the subgrade "
                f"(formation.stiffness_N_per_m): leave subgrade.{k} out of its track",
                "formation_conflict",
            )
            for k in SUBGRADE_KEYS
            if k in sub
        ]
    return problems


def effective_formations(
    formation: dict[str, Any] | None, sections: list[dict[str, Any]]
) -> dict[str | None, dict[str, Any] | None]:
    """The formation in effect per section id (key None: the line's), of a checked line."""
    out: dict[str | None, dict[str, Any] | None] = {None: resolve_formation(formation, None)}
    for sec in sections:
        out[sec["id"]] = resolve_formation(formation, sec.get("formation"))
    return out


def _with_stiffness(track: Any, f: dict[str, Any] | None) -> Any:
    """A track (or a section's overrides) with the formation's subgrade stiffness."""
    if f is None:
        return track
    base = {"preset": track} if isinstance(track, str) else dict(track or {})
    sub = {**(base.get("subgrade") or {}), "stiffness_N_per_m": float(f["stiffness_N_per_m"])}
    return {**base, "subgrade": sub}


def solver_track(
    track: Any, sections: list[dict[str, Any]], formation: dict[str, Any] | None
) -> tuple[Any, list[dict[str, Any]]]:
    """The track and the sections' overrides the solver runs on: each formation's stiffness
    written as the subgrade spring (the line's on the track, a section's on its overrides)."""
    eff = effective_formations(formation, sections)
    out_track = _with_stiffness(track, eff[None])
    out = []
    for sec in sections:
        f = eff[sec["id"]] if given_formation(sec.get("formation")) is not None else None
        out.append({**sec, "track": _with_stiffness(sec.get("track") or {}, f)})
    return out_track, out


def check_line(
    track: Any, sections: list[dict[str, Any]], formation: dict[str, Any] | None = None
) -> tuple[Any, list[dict[str, Any]]]:
    """The track and sections of a line body, normalised by the solver's models (TrackSpec /
    TrackOverrides); raises ``LineInvalidError`` listing every problem. ``formation`` (the
    line's, without unset fields) and the sections' ``formation`` are checked too."""
    problems: list[LineProblem] = []
    track_ok = True
    try:
        norm_track = _prune(solver_adapter.validate_track(track))
    except solver_adapter.ScenarioInvalidError as err:
        problems += [LineProblem(["track", *e["loc"]], e["msg"]) for e in err.errors]
        norm_track, track_ok = track, False
    out: list[dict[str, Any]] = []
    seen: dict[str, int] = {}
    prev_end: float | None = None
    for i, sec in enumerate(sections):
        if sec["id"] in seen:
            problems.append(
                LineProblem(
                    ["sections", i, "id"],
                    f"section id {sec['id']!r} already used by section {seen[sec['id']]}",
                    "duplicate_section",
                )
            )
        seen.setdefault(sec["id"], i)
        if not sec["end_m"] > sec["start_m"]:
            problems.append(
                LineProblem(["sections", i, "end_m"], "end_m must be greater than start_m")
            )
        if prev_end is not None and sec["start_m"] < prev_end:
            problems.append(
                LineProblem(
                    ["sections", i, "start_m"],
                    f"section {sec['id']!r} starts at {sec['start_m']:g} m, before the end of "
                    f"the section before it ({prev_end:g} m): sections must be sorted by "
                    "chainage and not overlap",
                    "overlapping_sections",
                )
            )
        prev_end = max(prev_end or sec["end_m"], sec["end_m"])
        try:
            overrides = _prune(solver_adapter.validate_track_overrides(sec.get("track") or {}))
        except solver_adapter.ScenarioInvalidError as err:
            problems += [
                LineProblem(["sections", i, "track", *e["loc"]], e["msg"]) for e in err.errors
            ]
            overrides = None
        if overrides is not None and track_ok:
            short = _shorter_than_a_bay(norm_track, sec, overrides)
            if short:
                problems.append(LineProblem(["sections", i, "end_m"], short, "section_too_short"))
        overrides = overrides or {}
        out.append({**sec, "track": overrides, "formation": given_formation(sec.get("formation"))})
    problems += _formation_problems(formation, norm_track, out)
    if not problems:  # each piece is well formed: now the overrides on the track, together
        run_track, run_sections = solver_track(norm_track, out, formation)
        try:
            solver_adapter.check_line_track(run_track, [s["track"] for s in run_sections])
        except solver_adapter.ScenarioInvalidError as err:
            problems += [LineProblem(e["loc"], e["msg"]) for e in err.errors]
    if problems:
        raise LineInvalidError(problems)
    return norm_track, out


def check_geometry(
    geometry: dict[str, Any] | None, sections: list[dict[str, Any]]
) -> dict[str, Any] | None:
    """The line's geometry as stored (``line_geometry.check_geometry``) or None; raises
    ``LineInvalidError`` naming the field. ``sections`` are already checked."""
    if geometry is None:
        return None
    stored, problems = line_geometry.check_geometry(geometry, sections)
    if problems:
        raise LineInvalidError([LineProblem(p.loc, p.msg, p.type) for p in problems])
    return stored


class LineInvalidError(ValueError):
    def __init__(self, problems: list[LineProblem]):
        super().__init__("; ".join(p.msg for p in problems))
        self.problems = problems


def get_line(session: Session, line_id: str) -> LineRow | None:
    return session.get(LineRow, line_id)


def get_version(session: Session, line_id: str, version: int) -> LineVersionRow | None:
    return session.scalar(
        select(LineVersionRow).where(
            LineVersionRow.line_id == line_id, LineVersionRow.version == version
        )
    )


def list_versions(session: Session, line_id: str) -> list[LineVersionRow]:
    return list(
        session.scalars(
            select(LineVersionRow)
            .where(LineVersionRow.line_id == line_id)
            .order_by(LineVersionRow.version.desc())
        )
    )


def list_lines(
    session: Session, limit: int, offset: int, include_archived: bool = False
) -> tuple[list[LineRow], int]:
    """A page of lines by id and their total; archived ones only with ``include_archived``."""
    q = select(LineRow)
    if not include_archived:
        q = q.where(LineRow.archived_at.is_(None))
    total = session.scalar(select(func.count()).select_from(q.subquery())) or 0
    rows = session.scalars(q.order_by(LineRow.id).limit(limit).offset(offset))
    return list(rows), total


def archive_state(line: LineRow) -> dict[str, Any]:
    """What an audit event keeps of a line's archiving (before/after)."""
    return {
        "id": line.id,
        "archived": line.archived_at is not None,
        "archived_at": line.archived_at.isoformat() if line.archived_at else None,
        "archived_by": line.archived_by,
    }


def set_archived(session: Session, line: LineRow, archived: bool, user: str) -> None:
    """Archive (or bring back) a line, with its audit event; nothing when it already is so.
    Not committed."""
    if (line.archived_at is not None) == archived:
        return
    before = archive_state(line)
    line.archived_at, line.archived_by = (utcnow(), user) if archived else (None, None)
    session.flush()
    action = "line.archive" if archived else "line.unarchive"
    audit.record(session, user, action, "line", line.id, before=before, after=archive_state(line))


def archived_refusal(line: LineRow, loc: list[str | int]) -> RefusalError:
    """The 409 for a study or a change of an archived line, naming the way out."""
    when = line.archived_at.strftime("%Y-%m-%d %H:%M UTC") if line.archived_at else "?"
    return refusal(
        409,
        f"line {line.id!r} is archived (by {line.archived_by or '?'} on {when}): an admin can "
        f"unarchive it (POST /api/v1/lines/{line.id}/unarchive) first",
        loc,
        "line_archived",
    )


def refuse_archived(session: Session, line_id: str, loc: list[str | int]) -> None:
    """Raise the 409 of ``archived_refusal`` when ``line_id`` is an archived line."""
    line = get_line(session, line_id)
    if line is not None and line.archived_at is not None:
        raise archived_refusal(line, loc)


def recording_counts(session: Session, line_ids: list[str]) -> dict[str, int]:
    if not line_ids:
        return {}
    rows = session.execute(
        select(RecordingRow.line_id, func.count())
        .where(RecordingRow.line_id.in_(line_ids))
        .group_by(RecordingRow.line_id)
    )
    return {lid: int(n) for lid, n in rows}


def save_version(
    session: Session,
    line: LineRow,
    *,
    name: str,
    description: str,
    track: Any,
    sections: list[dict[str, Any]],
    user: str | None,
    geometry: dict[str, Any] | None = None,
    formation: dict[str, Any] | None = None,
    calibration_id: int | None = None,
) -> LineVersionRow:
    """Keep the line's content as its version ``line.version`` (not committed);
    ``calibration_id``: the calibration it is written from (null: not calibrated)."""
    ver = LineVersionRow(
        line_id=line.id,
        version=line.version,
        name=name,
        description=description,
        track=track,
        sections=sections,
        geometry=geometry,
        formation=formation,
        calibration_id=calibration_id,
        created_by=user,
    )
    session.add(ver)
    return ver


def line_state(line: LineRow, ver: LineVersionRow) -> dict[str, Any]:
    """What an audit event keeps of a line version (before/after)."""
    return {
        "id": line.id,
        "version": ver.version,
        "name": ver.name,
        "description": ver.description,
        "track": ver.track,
        "formation": ver.formation,
        "sections": list(ver.sections or []),
        "geometry": ver.geometry,
    }


def line_out(line: LineRow, ver: LineVersionRow, recordings: int) -> dict[str, Any]:
    """The LineOut body of ``line`` at version ``ver``."""
    sections = [_section_out(ver.formation, s) for s in ver.sections or []]
    return {
        "id": line.id,
        "name": ver.name,
        "description": ver.description,
        "version": ver.version,
        "track": ver.track,
        "formation": ver.formation,
        "calibration_id": ver.calibration_id,
        "sections": sections,
        "geometry": ver.geometry,
        "start_m": min((s["start_m"] for s in sections), default=None),
        "end_m": max((s["end_m"] for s in sections), default=None),
        "created_at": line.created_at,
        "updated_at": ver.created_at,
        "created_by": line.created_by,
        "recordings": recordings,
        "archived": line.archived_at is not None,
        "archived_at": line.archived_at,
        "archived_by": line.archived_by,
    }


def _section_out(formation: dict[str, Any] | None, sec: dict[str, Any]) -> dict[str, Any]:
    """A stored section with the formation in effect on it and its warnings."""
    try:
        eff = resolve_formation(formation, sec.get("formation"))
    except ForecastError as err:  # stored before a preset changed: say so, do not fail
        return {**sec, "formation_effective": None, "warnings": [str(err)]}
    return {
        **sec,
        "formation_effective": eff,
        "warnings": [f"formation: {w}" for w in formation_warnings(eff)] if eff else [],
    }
