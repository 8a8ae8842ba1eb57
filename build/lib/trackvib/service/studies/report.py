"""The printable study report: plain HTML with inline SVG (no script, prints as it shows)."""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from trackvib.service.core import solver_adapter
from trackvib.service.core.models import CheckRow, StudyRow
from trackvib.service.limits import checks
from trackvib.service.studies import views

LEVEL_COLOURS = {
    None: "#cfe8cf",
    "alert": "#f3d36b",
    "intervention": "#f39c4a",
    "immediate_action": "#d9453b",
}
# the limit lines of the strip chart: darker than the band fills, so they read on white
LIMIT_STROKES = {"alert": "#b58f00", "intervention": "#d9641b", "immediate_action": "#a8201a"}
NOT_ASSESSED_COLOUR = "#b8b8b8"
RUN_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf")
# the strips always drawn; a quantity with an exceedance gets its own strip too
STRIP_QUANTITIES = ("wheel_rail_force_kN", "rail_deflection_mm")
FONT_PX = 11  # the SVG text size (CSS below); the layout allows up to 1 em per character
CSS = f"""
body{{font:13px/1.4 system-ui,sans-serif;margin:24px;color:#222}}
h1{{font-size:20px}}h2{{font-size:15px;margin-top:22px;border-bottom:1px solid #ccc}}
table{{border-collapse:collapse;margin:6px 0}}td,th{{border:1px solid #ccc;padding:3px 7px;
text-align:left}}th{{background:#f2f2f2}}.num{{text-align:right}}
.lv-alert{{background:#f3d36b}}.lv-intervention{{background:#f39c4a}}
.lv-immediate_action{{background:#d9453b;color:#fff}}.na{{background:#ddd}}
svg{{max-width:100%;height:auto;display:block;margin:4px 0 10px}}
svg text{{font:{FONT_PX}px system-ui,sans-serif}}
@media print{{body{{margin:10mm}}h2{{break-after:avoid}}table,svg{{break-inside:avoid}}}}
"""


def km(chainage_m: float) -> str:
    """Chainage as km+m: 12345.6 -> "12+345.6"."""
    tenths = round(abs(chainage_m) * 10)  # round first, so 999.96 m carries to 1+000
    sign = "-" if chainage_m < 0 and tenths else ""
    whole_km, rest = divmod(tenths, 10_000)
    text = f"{rest / 10:05.1f}" if rest % 10 else f"{rest // 10:03d}"
    return f"{sign}{whole_km}+{text}"


def section_colour(sec: dict[str, Any]) -> str:
    """A section band's fill: the level reached wherever one is (a partly covered section
    too: its exceedance is real); else grey when not assessed (never the fine colour); else
    the fine colour."""
    if sec.get("worst_level"):
        return LEVEL_COLOURS.get(sec["worst_level"], NOT_ASSESSED_COLOUR)
    return LEVEL_COLOURS[None] if sec.get("assessed") else NOT_ASSESSED_COLOUR


def section_cell(sec: dict[str, Any]) -> str:
    """The worst-level cell of the sections table, coloured as ``section_colour``."""
    level = sec.get("worst_level")
    if level:
        partly = "" if sec.get("assessed") else " (partly covered)"
        return f'<td class="lv-{_e(level)}">{_e(level.replace("_", " "))}{partly}</td>'
    return "<td>ok</td>" if sec.get("assessed") else '<td class="na">not assessed</td>'


def unmeasured_text(study: StudyRow) -> str:
    """Where the study's windows met no measured geometry, km+m, and what stood in there:
    "11+955 - 12+000, 12+600 - 12+645 (beyond the recording: flat taper)"; "none" without."""
    stretches = study.margins.get("unmeasured_stretches") or []
    if not stretches:
        return "none"
    profile = study.margins.get("run_in_profile")
    label = solver_adapter.run_in_profile_label(profile) if profile else "?"
    where = ", ".join(f"{km(s['start_m'])} – {km(s['end_m'])}" for s in stretches)
    return f"{where} (beyond the recording: {label})"


def _e(v: Any) -> str:
    return html.escape(str(v))


def _table(head: list[str], rows: list[list[Any]]) -> str:
    th = "".join(f"<th>{_e(h)}</th>" for h in head)
    body = "".join(
        "<tr>" + "".join(c if isinstance(c, _Raw) else f"<td>{_e(c)}</td>" for c in r) + "</tr>"
        for r in rows
    )
    return f"<table><tr>{th}</tr>{body}</table>"


class _Raw(str):
    """A pre-rendered table cell."""


def quantity_label(name: str) -> str:
    """A quantity's label from the one list (checks.QUANTITIES); the name if unknown."""
    spec = checks.QUANTITIES.get(name)
    return spec.label if spec else name.replace("_", " ")


def quantity_unit(name: str, fallback: str = "") -> str:
    spec = checks.QUANTITIES.get(name)
    return spec.unit if spec else fallback


def run_name(study: StudyRow, r: int) -> str:
    """A run in words: "run 1: coach 120 (manchester-coach, 120 km/h)"."""
    run = study.runs[r]
    vehicle = run["vehicle"] if isinstance(run["vehicle"], str) else "custom vehicle"
    label = run.get("label") or ""
    speed = f"{run['speed_kmh']:g} km/h"
    if label and vehicle in label and speed in label:  # the default label says it all
        return f"run {r + 1}: {label}"
    return (
        f"run {r + 1}: {label} ({vehicle}, {speed})"
        if label
        else f"run {r + 1}: {vehicle}, {speed}"
    )


def exceedance_stretch(
    x_m: Sequence[float],
    values: Sequence[float | None],
    start_m: float,
    end_m: float,
    limit: float,
    direction: str,
) -> dict[str, Any] | None:
    """Where a per-sleeper envelope reaches ``limit`` inside [start_m, end_m], m. Each sleeper
    stands for its cell, half-way to its neighbours and clipped to the section. Returns the
    total length, the first and last chainage and the number of separate stretches; None when
    no sleeper of the section reaches the limit (the peak lies between sleepers)."""
    pts = sorted(
        (float(x), float(v))
        for x, v in zip(x_m, values, strict=False)
        if v is not None and math.isfinite(v)
    )
    length, first, last, stretches, inside_prev = 0.0, None, None, 0, False
    for i, (x, v) in enumerate(pts):
        if not start_m <= x <= end_m:
            inside_prev = False
            continue
        reached = v >= limit if direction == "above" else v <= limit
        if not reached:
            inside_prev = False
            continue
        lo = (x + pts[i - 1][0]) / 2 if i > 0 else x
        hi = (x + pts[i + 1][0]) / 2 if i + 1 < len(pts) else x
        lo, hi = max(lo, start_m), min(hi, end_m)
        length += max(hi - lo, 0.0)
        first = lo if first is None else first
        last = hi
        stretches += 0 if inside_prev else 1
        inside_prev = True
    if first is None or last is None:
        return None
    return {"length_m": length, "from_m": first, "to_m": last, "stretches": stretches}


def exceedances(session: Session, study: StudyRow) -> list[dict[str, Any]]:
    """Every assessed check of the study that reached a level, worst first, each with its own
    length along the chainage: from the run's per-sleeper envelope where it reaches the
    level's limit (``length_basis`` "envelope"), "between_sleepers" when no sleeper does, or
    "section" (only the section's maximum is known: no stored envelope)."""
    rows = session.scalars(
        select(CheckRow).where(CheckRow.study_id == study.id, CheckRow.level.is_not(None))
    ).all()
    sections = {s["section_id"]: s for s in views.section_rows(study)}
    envelopes: dict[str, dict[str, Any]] = {}
    out = []
    for c in rows:
        sec = sections.get(c.section_id, {})
        run = c.run_index or 0
        limit = (c.limits or {}).get(c.level or "")
        entry: dict[str, Any] = {
            "section_id": c.section_id,
            "chainage_m": c.chainage_m,
            "section_length_m": (sec["end_m"] - sec["start_m"]) if sec else None,
            "length_m": None,
            "from_m": None,
            "to_m": None,
            "stretches": 0,
            "length_basis": "section",
            "quantity": c.quantity,
            "label": quantity_label(c.quantity),
            "value": c.value,
            "unit": quantity_unit(c.quantity, c.unit),
            "limit": limit,
            "level": c.level,
            "run_index": run,
            "run": study.runs[run].get("label") or "",
        }
        if sec and limit is not None and c.quantity in views.ENVELOPES:
            if c.quantity not in envelopes:
                envelopes[c.quantity] = views.envelope(study, c.quantity)
            env_run = envelopes[c.quantity]["runs"][run]
            if env_run["chainage_m"]:
                stretch = exceedance_stretch(
                    env_run["chainage_m"],
                    env_run["values"],
                    sec["start_m"],
                    sec["end_m"],
                    float(limit),
                    c.direction,
                )
                entry["length_basis"] = "envelope" if stretch else "between_sleepers"
                entry.update(stretch or {})
        out.append(entry)
    out.sort(key=lambda e: (-checks.LEVELS.index(e["level"]), e["chainage_m"] or 0.0))
    return out


def length_text(e: dict[str, Any]) -> str:
    """An exceedance's length in words, saying what it was measured on."""
    if e["length_basis"] == "envelope":
        text = f"{e['length_m']:.1f} m ({km(e['from_m'])} to {km(e['to_m'])})"
        return text + (f", in {e['stretches']} stretches" if e["stretches"] > 1 else "")
    if e["length_basis"] == "between_sleepers":
        return "under one sleeper bay (the peak lies between sleepers)"
    if e["section_length_m"] is None:
        return "not known"
    return f"section length {e['section_length_m']:.0f} m (only the section maximum is known)"


def limit_segments(
    session: Session, study: StudyRow, quantity: str
) -> list[tuple[str, float, float, float]]:
    """The limit lines of one quantity: ``(level, limit, from_m, to_m)``, from the study's
    checks (each section's own limits), sections with the same limit merged."""
    rows = session.scalars(
        select(CheckRow).where(CheckRow.study_id == study.id, CheckRow.quantity == quantity)
    ).all()
    spans = {s["section_id"]: (s["start_m"], s["end_m"]) for s in views.section_rows(study)}
    found: set[tuple[str, float, float, float]] = set()
    for c in rows:
        if c.section_id not in spans:
            continue
        for level in checks.LEVELS:
            limit = (c.limits or {}).get(level)
            if limit is not None and math.isfinite(limit):
                found.add((level, float(limit), *spans[c.section_id]))
    merged: list[tuple[str, float, float, float]] = []
    for level, limit, a, b in sorted(found):
        if merged and merged[-1][:2] == (level, limit) and a <= merged[-1][3] + 1e-6:
            merged[-1] = (level, limit, merged[-1][2], max(b, merged[-1][3]))
        else:
            merged.append((level, limit, a, b))
    return merged


@dataclass(frozen=True)
class _Frame:
    """A strip's plot area: ``width`` px wide with ``left``/``right`` margins, ``height`` px
    below ``top``; chainage ``x0``..``x1`` (m) across, values ``lo``..``hi`` up."""

    x0: float
    x1: float
    lo: float
    hi: float
    height: int
    # margins leave room for a tick label of 8 characters centred on either end (1 em each)
    width: int = 900
    left: int = 60
    right: int = 48
    top: int = 20

    @property
    def bottom(self) -> int:
        return self.top + self.height

    def px(self, x: float) -> float:
        return self.left + (x - self.x0) / max(self.x1 - self.x0, 1e-9) * (
            self.width - self.left - self.right
        )

    def py(self, y: float) -> float:
        return self.top + (self.hi - y) / (self.hi - self.lo) * self.height


def _value_range(env: dict, limits: list[tuple[str, float, float, float]]) -> tuple[float, float]:
    """(low, high) of the strip's value axis: every finite run value and limit, 0 included,
    5 % head room above the highest line."""
    values = [v for r in env["runs"] for v in r["values"] if v is not None and math.isfinite(v)]
    values += [lim for _, lim, _, _ in limits]
    lo, hi = (min(values), max(values)) if values else (0.0, 1.0)
    lo, hi = min(lo, 0.0), hi if hi > lo else lo + 1.0
    hi += 0.05 * (hi - lo)  # head room for the highest line
    return lo, hi


def _section_bands(f: _Frame, sections: list[dict[str, Any]]) -> list[str]:
    """A rectangle per section, coloured by its worst level."""
    return [
        f'<rect x="{f.px(sec["start_m"]):.1f}" y="{f.top}" '
        f'width="{max(f.px(sec["end_m"]) - f.px(sec["start_m"]), 0.5):.1f}" '
        f'height="{f.height}" fill="{section_colour(sec)}" opacity="0.45"/>'
        for sec in sections
    ]


def _limit_lines(f: _Frame, limits: list[tuple[str, float, float, float]]) -> list[str]:
    """A dashed line per (level, limit, from, to), clipped to the strip."""
    out = []
    for level, limit, a, b in limits:
        y = f"{f.py(limit):.1f}"
        out.append(
            f'<line class="limit" data-level="{level}" data-value="{limit:g}" '
            f'x1="{f.px(max(a, f.x0)):.1f}" y1="{y}" x2="{f.px(min(b, f.x1)):.1f}" y2="{y}" '
            f'stroke="{LIMIT_STROKES[level]}" stroke-width="1" stroke-dasharray="5 3"/>'
        )
    return out


def _run_lines(f: _Frame, env: dict) -> tuple[list[str], list[tuple[int, str]]]:
    """A polyline per run with a finite value, and (run index, colour) of those drawn."""
    out, drawn_runs = [], []
    for i, run in enumerate(env["runs"]):
        pts = [
            f"{f.px(x):.1f},{f.py(v):.1f}"
            for x, v in zip(run["chainage_m"], run["values"], strict=False)
            if v is not None and math.isfinite(v)
        ]
        if pts:
            colour = RUN_COLOURS[i % len(RUN_COLOURS)]
            drawn_runs.append((i, colour))
            out.append(
                f'<polyline data-run="{i}" fill="none" stroke="{colour}" stroke-width="1.2" '
                f'points="{" ".join(pts)}"/>'
            )
    return out, drawn_runs


def _axes(f: _Frame, label: str, unit: str, tick_y: int) -> list[str]:
    """The chainage axis with 6 km+m ticks, the title, and the value axis' ends."""
    out = [
        f'<line x1="{f.left}" y1="{f.bottom}" x2="{f.width - f.right}" y2="{f.bottom}" '
        'stroke="#444"/>'
    ]
    for k in range(6):
        x = f.x0 + (f.x1 - f.x0) * k / 5
        out.append(
            f'<line x1="{f.px(x):.1f}" y1="{f.bottom}" x2="{f.px(x):.1f}" y2="{f.bottom + 3}" '
            'stroke="#444"/>'
            f'<text class="tick" x="{f.px(x):.1f}" y="{tick_y}" text-anchor="middle">{km(x)}</text>'
        )
    out.append(f'<text x="{f.left}" y="13">{_e(label)} [{_e(unit)}]</text>')
    out.append(
        f'<text x="{f.left - 4}" y="{f.py(f.hi) + 4:.1f}" text-anchor="end">{f.hi:.3g}</text>'
    )
    out.append(
        f'<text x="{f.left - 4}" y="{f.py(f.lo) + 4:.1f}" text-anchor="end">{f.lo:.3g}</text>'
    )
    return out


def _legend(
    f: _Frame,
    study: StudyRow,
    drawn_runs: list[tuple[int, str]],
    limits: list[tuple[str, float, float, float]],
    y: float,
) -> tuple[list[str], float]:
    """One entry per drawn run, then per level with a limit line, wrapped in rows from
    ``y``; the entries and the last row's ``y``."""
    entries = [
        ("legend-run", f'data-run="{i}"', colour, "", run_name(study, i))
        for i, colour in drawn_runs
    ] + [
        (
            "legend-limit",
            f'data-level="{lv}"',
            LIMIT_STROKES[lv],
            ' stroke-dasharray="5 3"',
            f"{lv.replace('_', ' ')} limit",
        )
        for lv in checks.LEVELS
        if any(s[0] == lv for s in limits)
    ]
    out = []
    x = float(f.left)
    for cls, attr, colour, dash, text in entries:
        span = 26 + 0.62 * FONT_PX * len(text) + 16  # swatch, text (about 0.6 em a glyph), gap
        if x + span > f.width - f.right and x > f.left:
            x, y = float(f.left), y + 16
        out.append(
            f'<g class="{cls}" {attr}><line x1="{x:.1f}" y1="{y - 4}" x2="{x + 20:.1f}" '
            f'y2="{y - 4}" stroke="{colour}" stroke-width="2"{dash}/>'
            f'<text x="{x + 26:.1f}" y="{y}">{_e(text)}</text></g>'
        )
        x += span
    return out, y


def _strip(
    session: Session,
    study: StudyRow,
    sections: list[dict[str, Any]],
    quantity: str,
    height: int = 130,
) -> str:
    """One strip of the chart: the run envelopes of ``quantity`` along the chainage over the
    section bands coloured by worst level, the limit lines of the study's checks, the km+m
    ticks and a legend of the runs and limits."""
    env = views.envelope(study, quantity)
    label, unit = quantity_label(quantity), quantity_unit(quantity, env["unit"])
    limits = limit_segments(session, study, quantity)
    f = _Frame(study.from_m, study.to_m, *_value_range(env, limits), height)
    runs, drawn_runs = _run_lines(f, env)
    tick_y = f.bottom + 14
    legend, y = _legend(f, study, drawn_runs, limits, tick_y + 20)
    body = [
        *_section_bands(f, sections),
        *_limit_lines(f, limits),
        *runs,
        *_axes(f, label, unit, tick_y),
        *legend,
    ]
    total = int(y + 8)
    return (
        f'<svg width="{f.width}" height="{total}" '
        f'viewBox="0 0 {f.width} {total}" role="img" aria-label="{_e(label)} [{_e(unit)}]">'
        + "".join(body)
        + "</svg>"
    )


def exceedance_probabilities(study: StudyRow) -> list[dict[str, Any]]:
    """Per section, run and quantity of a probabilistic study with a limit: ``p_exceed`` of
    each level (``{"p", "std_error", "limit"}``, as GET /studies/{id}/sections serves it),
    the samples counted and the probabilistic level; in chainage order (empty for a
    deterministic study)."""
    out = []
    for sec in views.section_rows(study):
        for run in sec["runs"]:
            for quantity, st in (run.get("statistics") or {}).items():
                if not st.get("p_exceed"):
                    continue
                out.append(
                    {
                        "section_id": sec["section_id"],
                        "start_m": sec["start_m"],
                        "end_m": sec["end_m"],
                        "run_index": run["run"],
                        "quantity": quantity,
                        "n": st["n"],
                        "p_exceed": st["p_exceed"],
                        "level": run.get("probabilistic_level"),
                    }
                )
    return out


def probability_text(e: dict[str, Any] | None) -> str:
    """One level's p_exceed in words: "12.0 % ± 3.2 %" (the Monte Carlo standard error);
    "" without a limit."""
    if not e:
        return ""
    return f"{100 * e['p']:.1f} % ± {100 * e['std_error']:.1f} %"


def _probability_part(study: StudyRow) -> list[str]:
    """The report's "Exceedance probabilities" heading, rule and table (nothing for a
    deterministic study)."""
    rows = exceedance_probabilities(study)
    if not rows:
        return []
    var = study.variability or {}
    threshold = float(var.get("exceedance_probability") or 0.0)
    assumed = " (assumed)" if var.get("exceedance_probability_assumed") else ""
    cells = [
        [
            e["section_id"],
            km(e["start_m"]),
            km(e["end_m"]),
            run_name(study, e["run_index"]),
            quantity_label(e["quantity"]),
            e["n"],
            *(
                _Raw(
                    f'<td class="num{_reached(e["p_exceed"].get(lv), threshold, lv)}" '
                    f'data-level="{lv}">{_e(probability_text(e["p_exceed"].get(lv)))}</td>'
                )
                for lv in checks.LEVELS
            ),
        ]
        for e in rows
    ]
    return [
        "<h2>Exceedance probabilities</h2>",
        f"<p>Over {study.samples} Monte Carlo samples: the share of the samples reaching each "
        "level's limit (p_exceed), ± its standard error sqrt(p (1 - p) / n). A level is raised "
        f"when p_exceed reaches the exceedance probability {100 * threshold:g} %{assumed} "
        "(cells coloured).</p>",
        _table(
            ["section", "from", "to", "run", "quantity", "samples"]
            + [lv.replace("_", " ") for lv in checks.LEVELS],
            cells,
        ),
    ]


def _reached(e: dict[str, Any] | None, threshold: float, level: str) -> str:
    """The level's class when its p_exceed reaches the exceedance probability, else ""."""
    return f" lv-{level}" if e and threshold > 0 and e["p"] >= threshold - 1e-12 else ""


def _inputs(study: StudyRow) -> list[list[str]]:
    """The rows of the report's "Inputs" table."""
    return [
        ["line", f"{study.line_id} (version {study.line_version})"],
        ["range", f"{km(study.from_m)} to {km(study.to_m)}"],
        [
            "geometry",
            f"recording {study.recording_id} of {study.recorded_on}"
            if study.recording_id
            else (f"random profile {study.irregularity}" if study.irregularity else "smooth rail"),
        ],
        ["limit set", f"{study.limit_set_name} (version {study.limit_set_version})"],
        [
            "windows",
            f"{len(study.windows)} of {study.window_m:g} m; run-in "
            f"{study.margins.get('run_in_m', 0):.1f} m, "
            f"run-out {study.margins.get('run_out_m', 0):.1f} m",
        ],
        *([["unmeasured", unmeasured_text(study)]] if study.recording_id else []),
        ["status", f"{study.status}" + (f": {study.error}" if study.error else "")],
        ["model", study.model_version or "?"],
    ]


def render(session: Session, study: StudyRow) -> str:
    out = views.study_out(session, study)
    sections = views.section_rows(study)
    inputs = _inputs(study)
    runs = [[r["run"] + 1, r["label"], r["speed_kmh"]] for r in out["runs"]]
    exc = exceedances(session, study)
    exc_rows = [
        [
            km(e["chainage_m"]) if e["chainage_m"] is not None else "?",
            e["section_id"],
            length_text(e),
            e["label"],
            f"{e['value']:.4g} {e['unit']}" if e["value"] is not None else "n/a",
            f"{e['limit']:.4g} {e['unit']}" if e["limit"] is not None else "",
            _Raw(f'<td class="lv-{_e(e["level"])}">{_e(e["level"].replace("_", " "))}</td>'),
            run_name(study, e["run_index"]),
        ]
        for e in exc
    ]
    sec_rows = [
        [
            s["section_id"],
            s["label"],
            km(s["start_m"]),
            km(s["end_m"]),
            _Raw(section_cell(s)),
        ]
        for s in sections
    ]
    strips = list(STRIP_QUANTITIES) + sorted(
        {e["quantity"] for e in exc if e["quantity"] in views.ENVELOPES} - set(STRIP_QUANTITIES)
    )
    title = f"Study {study.id}: line {study.line_id}"
    return "".join(
        [
            f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{_e(title)}"
            f"</title><style>{CSS}</style></head><body>",
            f"<h1>{_e(title)}</h1>",
            f"<p>{_e(study.label or '')}</p>",
            "<h2>Inputs</h2>",
            _table(["", ""], inputs),
            "<h2>Runs</h2>",
            _table(["run", "train", "speed (km/h)"], runs),
            "<h2>Exceedances</h2>",
            "<p>Length: the stretch of the section where the run's per-sleeper envelope "
            "reaches the level's limit (each sleeper counts for half the bay either side).</p>"
            if exc_rows
            else "",
            _table(
                ["chainage", "section", "length", "quantity", "peak", "limit", "level", "run"],
                exc_rows,
            )
            if exc_rows
            else "<p>No assessed section reached a limit.</p>",
            "<h2>Sections</h2>",
            _table(["section", "label", "from", "to", "worst level"], sec_rows),
            *_probability_part(study),
            "<h2>Strip chart</h2>",
            *(_strip(session, study, sections, q) for q in strips),
            "</body></html>",
        ]
    )
