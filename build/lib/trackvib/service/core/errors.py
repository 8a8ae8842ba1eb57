"""Refusals raised below the API layer (job and study checks, study inputs), free of the web
framework: an HTTP status and FastAPI-style detail items. ``main.py`` answers a ``RefusalError``
with ``{"detail": [...]}``, as it answers an HTTPException raised by a route."""

from __future__ import annotations

import math
from typing import Any


def detail_item(msg: str, loc: list[str | int] | None = None, type_: str = "error", **extra):
    """One FastAPI-style detail item: ``{"loc", "msg", "type", **extra}``."""
    item: dict[str, Any] = {"loc": loc or [], "msg": msg, "type": type_}
    item.update(extra)
    return item


class RefusalError(Exception):
    """A request the service refuses: ``status`` and the ``detail`` items naming the fields."""

    def __init__(self, status: int, detail: list[dict[str, Any]]):
        super().__init__(detail[0]["msg"] if detail else f"refused ({status})")
        self.status = status
        self.detail = detail


def refusal(
    status: int, msg: str, loc: list[str | int] | None = None, type_: str = "error", **extra: Any
) -> RefusalError:
    """A RefusalError with one detail item."""
    return RefusalError(status, [detail_item(msg, loc, type_, **extra)])


def not_found(what: str, ident: Any, loc: list[str | int] | None = None) -> RefusalError:
    return refusal(404, f"{what} {ident!s} not found", loc or ["path"], "not_found")


def nonfinite_paths(value: Any, path: list[str | int] | None = None) -> list[list[str | int]]:
    """Locations of NaN / Infinity numbers (Python's JSON parser accepts them; JSON does not)."""
    path = path or []
    if isinstance(value, float) and not math.isfinite(value):
        return [path]
    out: list[list[str | int]] = []
    if isinstance(value, dict):
        for k, v in value.items():
            out.extend(nonfinite_paths(v, [*path, str(k)]))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.extend(nonfinite_paths(v, [*path, i]))
    return out
