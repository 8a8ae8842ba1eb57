"""A window's prepared track, shared between the runs of one process (issues 23 and 24).

The vehicle is coupled to the track only through the contact, so the assembled track, the
Newmark effective matrix's factor and the compliance columns depend on the track and the time
step alone: the runs of a study and the Monte Carlo samples that differ only in the
irregularity, which a worker runs one after another on the same window, can reuse them.

A small LRU store, bounded in entries and bytes, keyed by a content hash of exactly what
determines each piece: the track (``content_key`` of the assembly's inputs), a segment's
factor (its effective block's entries: equal stretches of track give equal blocks wherever
they lie, so the segments of a uniform track and of the other windows on it share a few
factors) and its compliance columns (the factor, one entry per column's DOF in the block's
numbering). What it holds is read-only (``freeze``); arrays that
the compiled kernel receives are handed out as copies, so that numba sees the same array types
as without sharing. Results are bit for bit those of a run without it (tests/test_share.py).
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp

# bounds of the store (assumed): a window's track and its segments (a 250 m window's 434 m
# model with the coach at 120 km/h: 30 MB), inside the worker's 512 MB address-space headroom
# (service/core/queue/worker.py)
MAX_BYTES = 128 * 2**20
MAX_ENTRIES = 256
# the kinds evicted first when the store is full, once the older windows' tracks are gone
# (``PreparedStore._evict_one``)
EVICTION_ORDER = ("columns", "factor", "track")


class PreparedStore:
    """A thread-safe LRU of prepared pieces, bounded in entries and bytes; hit and miss
    counts per kind."""

    def __init__(self, max_bytes: int = MAX_BYTES, max_entries: int = MAX_ENTRIES) -> None:
        self.max_bytes = max_bytes
        self.max_entries = max_entries
        self.enabled = True
        self._lock = threading.Lock()
        self._items: OrderedDict[tuple[str, str], tuple[Any, int]] = OrderedDict()
        self._bytes = 0
        self._hits: dict[str, int] = {}
        self._misses: dict[str, int] = {}

    def get(self, kind: str, key: str) -> Any | None:
        """The piece stored under (kind, key), or None (counted as a hit or a miss)."""
        if not self.enabled:
            return None
        with self._lock:
            item = self._items.get((kind, key))
            count = self._hits if item is not None else self._misses
            count[kind] = count.get(kind, 0) + 1
            if item is None:
                return None
            self._items.move_to_end((kind, key))
            return item[0]

    def put(self, kind: str, key: str, value: Any, n_bytes: int) -> None:
        """Store a (frozen) piece, evicting the least recently used; a piece larger than the
        whole bound is not stored."""
        if not self.enabled or n_bytes > self.max_bytes:
            return
        with self._lock:
            old = self._items.pop((kind, key), None)
            if old is not None:
                self._bytes -= old[1]
            self._items[(kind, key)] = (value, n_bytes)
            self._bytes += n_bytes
            while self._bytes > self.max_bytes or len(self._items) > self.max_entries:
                self._evict_one()

    def _evict_one(self) -> None:
        """Drop an older window's track if one is held (the least recently used of the tracks
        but the latest: the study's windows come one after another, and each has its own
        track, while the factors and columns of equal stretches of track serve them all);
        else the least recently used piece of the cheapest kind held (columns before factors
        before tracks: a run's own segments fill the store after its track, which the
        window's next run, of another vehicle or speed, still shares). Under the lock."""
        tracks = [k for k in self._items if k[0] == "track"]
        if len(tracks) > 1:
            key = tracks[0]
        else:
            held = {kind for kind, _ in self._items}
            kind = next((k for k in EVICTION_ORDER if k in held), None)
            key = next(k for k in self._items if kind is None or k[0] == kind)
        _, size = self._items.pop(key)
        self._bytes -= size

    def stats(self) -> dict[str, Any]:
        """Hits and misses per kind, entries and bytes held."""
        with self._lock:
            return {
                "hits": dict(self._hits),
                "misses": dict(self._misses),
                "entries": len(self._items),
                "bytes": self._bytes,
                "enabled": self.enabled,
            }

    def clear(self) -> None:
        """Drop every piece and reset the counts."""
        with self._lock:
            self._items.clear()
            self._bytes = 0
            self._hits.clear()
            self._misses.clear()


STORE = PreparedStore()


def cache_stats() -> dict[str, Any]:
    """The shared store's hits and misses per kind (``track``, ``factor``, ``columns``),
    entries and bytes."""
    return STORE.stats()


def clear_cache() -> None:
    """Empty the shared store and reset its counts."""
    STORE.clear()


def set_sharing(enabled: bool) -> bool:
    """Turn sharing on or off (off: every run prepares its track itself); the previous
    setting."""
    previous = STORE.enabled
    STORE.enabled = bool(enabled)
    return previous


def content_key(*parts: Any) -> str:
    """A hash of the parts' content (their pickle: floats exact, arrays by dtype, shape and
    bytes). Parts equal in content give the same key; a different pickle at worst misses."""
    h = hashlib.blake2b(digest_size=20)
    h.update(pickle.dumps(parts, protocol=5))
    return h.hexdigest()


def freeze(value: Any) -> Any:
    """Make the arrays of ``value`` (an array, a sparse matrix, a dataclass, a tuple of them)
    read-only, in place; return it."""
    if isinstance(value, np.ndarray):
        value.flags.writeable = False
    elif sp.issparse(value):
        for name in ("data", "indices", "indptr"):
            arr = getattr(value, name, None)
            if isinstance(arr, np.ndarray):
                arr.flags.writeable = False
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for f in dataclasses.fields(value):
            freeze(getattr(value, f.name))
    elif isinstance(value, tuple):
        for v in value:
            freeze(v)
    return value


def n_bytes(value: Any) -> int:
    """The bytes held by the arrays of ``value`` (as ``freeze`` walks it); a SuperLU factor
    counted from its nonzeros."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if sp.issparse(value):
        return sum(getattr(value, n).nbytes for n in ("data", "indices", "indptr"))
    if hasattr(value, "nnz") and hasattr(value, "solve"):  # scipy's SuperLU
        return 12 * int(value.nnz)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return sum(n_bytes(getattr(value, f.name)) for f in dataclasses.fields(value))
    if isinstance(value, tuple):
        return sum(n_bytes(v) for v in value)
    return 0


def shared(kind: str, key: str | None, make: Callable[[], Any]) -> Any:
    """The piece (kind, key) from the store, else ``make()``'s, frozen and stored. A None key
    (nothing to share by) always makes it."""
    if key is None or not STORE.enabled:
        return make()
    value = STORE.get(kind, key)
    if value is None:
        value = freeze(make())
        STORE.put(kind, key, value, n_bytes(value))
    return value
