"""A calibration applied to the line's sections (pure: no database). Without ``split`` each
section the segments reach takes the length-weighted value of its segments, the part of it
they do not reach counted at its current value; with ``split`` a section is cut at the
segment boundaries inside it and each piece takes its segment's value (a piece beyond the
segments keeps the section's track)."""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass, field
from typing import Any


@dataclass
class Plan:
    """The new version's sections, the ones changed (as ApplyOut items) and the untouched."""

    sections: list[dict[str, Any]]
    changed: list[dict[str, Any]] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)


def _segments(result: dict[str, Any]) -> tuple[str, list[tuple[float, float, float]]]:
    name = result["fitted"][0]
    return name, [
        (float(s["start_m"]), float(s["end_m"]), float(s["parameters"][name]["value"]))
        for s in result["segments"]
    ]


def _overlap(a0: float, a1: float, b0: float, b1: float) -> float:
    return max(0.0, min(a1, b1) - max(a0, b0))


def _with_value(sec: dict[str, Any], name: str, value: float) -> dict[str, Any]:
    """A copy of section ``sec`` whose track overrides set ``name`` ("subgrade.stiffness_N_per_m")
    to ``value``."""
    out = copy.deepcopy(sec)
    node = out.setdefault("track", {}) or {}
    out["track"] = node
    *path, leaf = name.split(".")
    for key in path:
        node = node.setdefault(key, {})
    node[leaf] = float(value)
    return out


def _own(sec: dict[str, Any], name: str) -> float | None:
    node: Any = sec.get("track") or {}
    for key in name.split("."):
        node = node.get(key) if isinstance(node, dict) else None
    return float(node) if isinstance(node, int | float) else None


def weighted_value(
    start_m: float, end_m: float, segments: list[tuple[float, float, float]], current: float
) -> tuple[float, float]:
    """(value, covered length in m) of the stretch [start_m, end_m]: the segments' values
    weighted by their overlap with it, the rest of it at ``current``."""
    length = end_m - start_m
    covered = sum(_overlap(a, b, start_m, end_m) for a, b, _ in segments)
    total = sum(v * _overlap(a, b, start_m, end_m) for a, b, v in segments)
    return (total + current * max(0.0, length - covered)) / length, covered


def plan(
    sections: list[dict[str, Any]],
    result: dict[str, Any],
    current: list[float],
    *,
    split: bool = False,
) -> Plan:
    """The sections of the calibrated version. ``current``: each section's value of the fitted
    parameter now (N/m, as the solver runs it)."""
    name, segs = _segments(result)
    out = Plan(sections=[])
    for sec, now in zip(sections, current, strict=True):
        s0, s1 = float(sec["start_m"]), float(sec["end_m"])
        if sum(_overlap(a, b, s0, s1) for a, b, _ in segs) <= 0:
            out.sections.append(sec)
            out.unchanged.append(sec["id"])
            continue
        if not split:
            value, covered = weighted_value(s0, s1, segs, now)
            pieces = [(sec, s0, s1, value, covered)]
        else:
            cuts = sorted({s0, s1, *(x for a, b, _ in segs for x in (a, b) if s0 < x < s1)})
            pieces = []
            for k, (a, b) in enumerate(itertools.pairwise(cuts)):
                value, covered = weighted_value(a, b, segs, now)
                piece = {**sec, "start_m": a, "end_m": b}
                if len(cuts) > 2:
                    piece["id"] = f"{sec['id']}.{k + 1}"
                pieces.append((piece, a, b, value if covered > 0 else None, covered))
        for piece, a, b, value, covered in pieces:
            new = piece if value is None else _with_value(piece, name, value)
            out.sections.append(new)
            out.changed.append(
                {
                    "id": new["id"],
                    "start_m": a,
                    "end_m": b,
                    "from_section": sec["id"],
                    "parameters": {
                        name: {"before": _own(sec, name), "current": now, "after": value}
                    },
                    "calibrated_m": covered,
                }
            )
    return out
