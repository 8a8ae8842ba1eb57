"""Compact array storage: float32 arrays, zlib-compressed, plus a JSON index.

``pack`` turns ``{name: list of numbers | list of lists}`` into one compressed blob and an index
``{"arrays": {name: {"offset": int, "shape": [..]}}, "json": {name: value}}``; values that are not
numeric (for example the per-sleeper section ids) are kept verbatim in the index under "json".
"""

from __future__ import annotations

import itertools
import json
import math
import zlib
from typing import Any

import numpy as np


def _numeric_leaves(value: Any) -> bool:
    if isinstance(value, list | tuple):
        return all(_numeric_leaves(v) for v in value)
    return value is None or (isinstance(value, int | float) and not isinstance(value, bool))


def _numeric_array(value: Any) -> np.ndarray | None:
    if not isinstance(value, list | tuple):
        return None
    try:
        arr = np.asarray(value)  # one pass in C; ragged lists raise
    except (TypeError, ValueError):
        return None
    if arr.dtype.kind in "fiu":
        return arr.astype(np.float32)
    if arr.dtype.kind != "O" or not _numeric_leaves(value):  # strings, bools, mixed
        return None
    try:  # numbers with None: numpy turns None into NaN for a float dtype
        return np.asarray(value, dtype=np.float32)
    except (TypeError, ValueError):
        return None


def pack(data: dict[str, Any]) -> tuple[bytes, dict[str, Any]]:
    chunks: list[bytes] = []
    offset = 0
    arrays: dict[str, Any] = {}
    verbatim: dict[str, Any] = {}
    for name, value in data.items():
        arr = _numeric_array(value)
        if arr is None:
            verbatim[name] = value
            continue
        arrays[name] = {"offset": offset, "shape": list(arr.shape)}
        chunks.append(np.ascontiguousarray(arr, dtype="<f4").tobytes())
        offset += int(arr.size)
    blob = zlib.compress(b"".join(chunks), 6)
    return blob, {"arrays": arrays, "json": verbatim}


class Unpacked:
    """Lazy view on a packed blob."""

    def __init__(self, blob: bytes, index: dict[str, Any]):
        self._flat = np.frombuffer(zlib.decompress(blob), dtype="<f4")
        self.index = index

    @property
    def names(self) -> list[str]:
        return list(self.index.get("arrays", {})) + list(self.index.get("json", {}))

    def __contains__(self, name: str) -> bool:
        return name in self.index.get("arrays", {}) or name in self.index.get("json", {})

    def array(self, name: str) -> np.ndarray:
        meta = self.index["arrays"][name]
        size = int(np.prod(meta["shape"])) if meta["shape"] else 1
        return self._flat[meta["offset"] : meta["offset"] + size].reshape(meta["shape"])

    def value(self, name: str) -> Any:
        if name in self.index.get("json", {}):
            return self.index["json"][name]
        return f32_to_json(self.array(name))

    def to_dict(self) -> dict[str, Any]:
        return {name: self.value(name) for name in self.names}


def f32_to_json(arr: np.ndarray) -> Any:
    """float32 array -> nested lists of short floats (7 significant digits), NaN -> None."""
    if arr.ndim > 1:
        return [f32_to_json(row) for row in arr]
    return [
        None if x != x or x in (math.inf, -math.inf) else float(f"{x:.7g}") for x in arr.tolist()
    ]


def pack_json(data: Any) -> bytes:
    return zlib.compress(json.dumps(data, separators=(",", ":")).encode(), 6)


def unpack_json(blob: bytes) -> Any:
    return json.loads(zlib.decompress(blob))


def minmax_decimate(t: np.ndarray, y: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray]:
    """Keep at most ``max_points`` points so that every peak survives: the samples are split into
    ``max_points // 2`` buckets and each bucket keeps its minimum and its maximum, in time order."""
    n = y.shape[0]
    if n <= max_points:
        return t, y
    buckets = max(1, max_points // 2)
    edges = np.linspace(0, n, buckets + 1).astype(np.int64)
    keep: list[int] = []
    finite = np.where(np.isfinite(y), y, np.nan)
    for a, b in itertools.pairwise(edges):
        if b <= a:
            continue
        seg = finite[a:b]
        if np.all(np.isnan(seg)):
            keep.append(int(a))
            continue
        i_min = int(np.nanargmin(seg)) + a
        i_max = int(np.nanargmax(seg)) + a
        if i_min == i_max:
            keep.append(i_min)
        else:
            keep.extend(sorted((i_min, i_max)))
    idx = np.asarray(keep, dtype=np.int64)
    return t[idx], y[idx]
