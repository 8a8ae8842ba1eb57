"""Stitch the window results of one run into per-line-section values and envelopes.

A piece is a pair (Window, result dict as ``simulate().to_dict()`` gives; histories are not
needed). Each window reports only its own stretch, so a line section's value is the maximum
(minimum for the smallest force) over the pieces it was cut into."""

from __future__ import annotations

import math

import numpy as np

from trackvib.solver.outputs import ENVELOPE_KEYS, SECTION_OUTPUTS

from .scenario import TOL_M
from .windows import Window

# Section values taken as the largest over the pieces, each with its chainage key if any
# (solver/outputs.py is the list) ...
SECTION_MAXIMA = {k: o.at for k, o in SECTION_OUTPUTS.items() if o.extreme == "max"}
# ... and the smallest.
SECTION_MINIMA = {k: o.at for k, o in SECTION_OUTPUTS.items() if o.extreme == "min"}
# Envelope quantities along the chainage (result ``envelopes`` keys besides x_m, section_id).
ENVELOPE_QUANTITIES = ENVELOPE_KEYS


def _own_pieces(pieces: list[tuple[Window, dict]], section_id: str):
    """The result entries of ``section_id`` that lie in their window's own stretch."""
    for window, result in pieces:
        for entry in result.get("sections", []):
            if (
                entry["id"] == section_id
                and entry["start_m"] >= window.from_m - TOL_M
                and entry["end_m"] <= window.to_m + TOL_M
            ):
                yield window, entry


def _extreme(entries: list[dict], key: str, at_key: str | None, pick) -> tuple:
    vals = [(e[key], e.get(at_key) if at_key else None) for e in entries if e.get(key) is not None]
    if not vals:
        return None, None
    return pick(vals, key=lambda p: p[0])


def _covers(pieces: list[dict], start_m: float, end_m: float) -> bool:
    """True when the pieces, together, cover [start_m, end_m]."""
    reach = start_m
    for p in sorted(pieces, key=lambda e: e["start_m"]):
        if p["start_m"] > reach + TOL_M:
            return False
        reach = max(reach, p["end_m"])
    return reach >= end_m - TOL_M


def stitch_sections(line_sections: list[dict], pieces: list[tuple[Window, dict]]) -> list[dict]:
    """Per line section (dicts with ``id``, ``label``, ``start_m``, ``end_m``): its values over
    the pieces of one run.

    Each item: ``section_id``, ``label``, ``start_m``, ``end_m``, ``pieces`` (how many),
    ``assessed`` (every piece assessed and together they cover the whole section; a section the
    study range cuts is not), ``contact_loss`` (any piece), every SECTION_MAXIMA key (largest
    over the pieces) and SECTION_MINIMA key (smallest), with the chainage of the worst value
    under the paired ``*_at_m`` key (None where no piece has one)."""
    out = []
    for sec in line_sections:
        entries = [e for _, e in _own_pieces(pieces, sec["id"])]
        item = {
            "section_id": sec["id"],
            "label": sec.get("label", ""),
            "start_m": float(sec["start_m"]),
            "end_m": float(sec["end_m"]),
            "pieces": len(entries),
            "assessed": bool(entries)
            and all(e.get("assessed") for e in entries)
            and _covers(entries, float(sec["start_m"]), float(sec["end_m"])),
            "contact_loss": any(bool(e.get("contact_loss")) for e in entries),
        }
        for table, pick in ((SECTION_MAXIMA, max), (SECTION_MINIMA, min)):
            for key, at_key in table.items():
                value, at = _extreme(entries, key, at_key, pick)
                item[key] = value
                if at_key:
                    item[at_key] = at
        out.append(item)
    return out


def stitch_envelope(pieces: list[tuple[Window, dict]], quantities=ENVELOPE_QUANTITIES) -> dict:
    """The envelopes along the chainage from each window's own stretch ``[from_m, to_m)``,
    sorted by chainage, one value per sleeper (none twice at a join): ``{"x_m": [...],
    <quantity>: [...]}``; a missing value is None."""
    xs, cols = [], {q: [] for q in quantities}
    for window, result in pieces:
        env = result["envelopes"]
        x = np.asarray(env["x_m"], dtype=float)
        keep = np.flatnonzero((x >= window.from_m - TOL_M) & (x < window.to_m - TOL_M))
        xs.append(x[keep])
        for q in quantities:
            col = env.get(q)
            vals = [None] * keep.size if col is None else [col[i] for i in keep]
            cols[q].append(vals)
    if not xs:
        return {"x_m": [], **{q: [] for q in quantities}}
    x = np.concatenate(xs)
    order = np.argsort(x, kind="stable")
    x_sorted = x[order]
    first = np.ones(x_sorted.size, dtype=bool)
    first[1:] = np.diff(x_sorted) > TOL_M  # a sleeper at a join counts once
    idx = order[first]
    out = {"x_m": [round(float(v), 6) for v in x[idx]]}
    for q in quantities:
        flat = [v for part in cols[q] for v in part]
        out[q] = [None if flat[i] is None or not math.isfinite(flat[i]) else flat[i] for i in idx]
    return out
