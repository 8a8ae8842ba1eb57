"""What a study reads: the line version (track and sections) and the recording's profile."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.core.errors import not_found, refusal
from trackvib.service.core.models import LineRow, LineVersionRow, RecordingRow
from trackvib.service.lines import store as lines
from trackvib.service.lines.sections import latest_line_version


@dataclass(frozen=True)
class LineInput:
    line_id: str
    version: int
    track: Any  # preset name or TrackSpec dict
    sections: list[dict[str, Any]]  # sorted by start_m


@dataclass(frozen=True)
class RecordingInput:
    id: int
    line_id: str
    recorded_on: str | None
    name: str


def line_version(session: Session, line_id: str, version: int | None) -> LineInput:
    """The line's version ``version`` (default: its latest); 422 naming the field if absent."""
    row = (
        latest_version(session, line_id)
        if version is None
        else session.scalar(
            select(LineVersionRow).where(
                LineVersionRow.line_id == line_id, LineVersionRow.version == version
            )
        )
    )
    if row is None:
        if session.get(LineRow, line_id) is None:
            raise refusal(422, f"unknown line {line_id!r}", ["body", "line_id"], "unknown_line")
        raise refusal(
            422,
            f"line {line_id} has no version {version}",
            ["body", "line_version"],
            "unknown_line_version",
        )
    sections = sorted(row.sections or [], key=lambda s: s["start_m"])
    # the solver runs on the formations' subgrade stiffness (issue 21 item 1)
    track, sections = lines.solver_track(row.track, sections, row.formation)
    return LineInput(line_id, row.version, track, sections)


def latest_version(session: Session, line_id: str) -> LineVersionRow | None:
    """The newest version of a line (None: no such line)."""
    return latest_line_version(session, line_id)


def recording(session: Session, recording_id: int, line_id: str) -> RecordingInput:
    row = session.get(RecordingRow, recording_id)
    if row is None or row.line_id != line_id:
        where = "" if row is None else f" of line {row.line_id}, not {line_id}"
        raise refusal(
            422,
            f"recording {recording_id} not found{where}",
            ["body", "recording_id"],
            "unknown_recording",
        )
    recorded = row.recorded_on
    return RecordingInput(
        row.id, row.line_id, None if recorded is None else str(recorded), row.name
    )


def recording_profile(session: Session, recording_id: int) -> tuple[np.ndarray, np.ndarray]:
    """(chainage_m, longitudinal level in mm, positive = down: the solver's convention) of a
    stored recording (stored with a dip negative: the one conversion, here)."""
    from trackvib.geometry.recording import solver_level_mm
    from trackvib.service.recordings import store as recordings

    profile = recordings.get_profile(session, recording_id)
    if profile is None:
        raise refusal(
            422,
            f"recording {recording_id} has no stored profile",
            ["body", "recording_id"],
            "unknown_recording",
        )
    return (
        np.asarray(profile.chainage_m, dtype=float),
        solver_level_mm(profile.longitudinal_level_mm),
    )


def recording_covers(
    line: LineInput,
    recording: RecordingInput,
    chainage_m: np.ndarray,
    from_m: float,
    to_m: float,
) -> None:
    """422 unless the recording covers the studied range ``[from_m, to_m]`` (already widened
    to whole sections): a section is assessed on measured geometry only, so only the windows'
    run-ins and run-outs may reach beyond the recording (the study's ``run_in_profile``). The
    refusal names the range field at fault and the sections, and says the way out."""
    x0, x1 = float(chainage_m[0]), float(chainage_m[-1])
    tol = 1e-6  # m
    what = f"recording {recording.id} ({recording.name!r}, {x0:g} to {x1:g} m)"
    inside = [s for s in line.sections if s["end_m"] > from_m and s["start_m"] < to_m]

    def refuse(field: str, cut: list[dict], gap: str, way: dict | None, edge: str) -> Exception:
        names = ", ".join(s["id"] for s in cut)
        who = f"section{'s' if len(cut) > 1 else ''} {names}" if cut else "the range"
        start, one = field == "from_m", len(cut) <= 1
        where = ("starts before" if one else "start before") if start else "run past the end of"
        where = where.replace("run ", "runs ") if one and not start else where
        fix = "use a recording that covers it"
        if way is not None:
            fix = (
                f"{'start' if start else 'end'} the study at {way[edge]:g} m (section "
                f"{way['id']}) or {fix}"
            )
        return refusal(
            422,
            f"{who} {where} {what}: no measured geometry for {gap}, where the study would "
            f"assess the track; {fix}",
            ["body", field],
            "range_not_recorded",
        )

    if from_m < x0 - tol:
        later = [s for s in inside if s["start_m"] >= x0 - tol]
        cut = [s for s in inside if s["start_m"] < x0 - tol]
        raise refuse(
            "from_m", cut, f"{from_m:g} to {x0:g} m", later[0] if later else None, "start_m"
        )
    if to_m > x1 + tol:
        earlier = [s for s in inside if s["end_m"] <= x1 + tol]
        cut = [s for s in inside if s["end_m"] > x1 + tol]
        raise refuse(
            "to_m", cut, f"{x1:g} to {to_m:g} m", earlier[-1] if earlier else None, "end_m"
        )


def whole_sections(line: LineInput, from_m: float, to_m: float) -> tuple[float, float]:
    """The range widened to whole sections: a section the range cuts is studied whole, so that
    every section of the range can come out assessed. 422 if no section lies in the range."""
    inside = [s for s in line.sections if s["end_m"] > from_m and s["start_m"] < to_m]
    if not inside:
        raise refusal(
            422,
            f"no section of line {line.line_id} (version {line.version}) lies in "
            f"{from_m:g} to {to_m:g} m",
            ["body", "from_m"],
            "empty_range",
        )
    return min(from_m, inside[0]["start_m"]), max(to_m, inside[-1]["end_m"])


def not_found_study(study_id: int) -> Exception:
    return not_found("study", study_id, ["path", "study_id"])
