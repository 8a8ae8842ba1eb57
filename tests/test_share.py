"""Issue 24 item 3, issue 23 item 2: the runs and irregularity-only samples of one window share
its prepared track (solver/share.py): the assembly, the effective matrix's factors and the
compliance columns. Sharing must change no result by a single bit, must be seen to happen
(the store's hit counts) and must not happen for another track (another support field)."""

from __future__ import annotations

import json
import threading
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp

from trackvib import simulate
from trackvib.service.studies.create import job_order
from trackvib.solver import compliance, kernel, share
from trackvib.solver.skyline import factorize

# a coach over 250 m for 1 s: the moving window's two segments (a coarse step: a quick test)
CASE = {
    "vehicle": "manchester-coach",
    "track": "zhai-2004",
    "track_length_m": 250.0,
    "speed_kmh": 120.0,
    "duration_s": 1.0,
    "time_step_s": 2.5e-4,
    "initial_state": "static_equilibrium",
    "irregularity": {"spectrum": "fra-5", "seed": 1},
    "monitored_points_m": [60.0],
}
TIMES = ("setup_wall_s", "solve_wall_s", "steps_per_second")


def _sample(seed: int, **changes) -> dict:
    return {**CASE, "irregularity": {"spectrum": "fra-5", "seed": seed}, **changes}


def _result(scenario: dict) -> str:
    """The whole result as JSON, the wall times left out."""
    out = simulate(scenario).to_dict()
    out["run"] = {k: v for k, v in out["run"].items() if k not in TIMES}
    return json.dumps(out, sort_keys=True)


@pytest.fixture
def store():
    """The shared store, empty and on; its setting restored after the test."""
    previous = share.set_sharing(True)
    share.clear_cache()
    yield share.STORE
    share.clear_cache()
    share.set_sharing(previous)


def _delta(before: dict, after: dict, what: str) -> dict:
    kinds = ("track", "factor", "columns")
    return {k: after[what].get(k, 0) - before[what].get(k, 0) for k in kinds}


def test_samples_and_runs_of_a_window_share_its_track_bit_for_bit(store):
    scenarios = [_sample(1), _sample(2), _sample(1, speed_kmh=100.0)]
    share.set_sharing(False)
    unshared = [_result(s) for s in scenarios]
    share.set_sharing(True)
    first = _result(scenarios[0])
    stats = share.cache_stats()
    assert stats["hits"] == {} and stats["misses"]["factor"] > 1  # moving segments
    n_segments = stats["misses"]["factor"]

    second = _result(scenarios[1])  # another irregularity sample: everything shared
    after = share.cache_stats()
    assert _delta(stats, after, "hits") == {"track": 1, "factor": n_segments, "columns": n_segments}
    assert _delta(stats, after, "misses") == {"track": 0, "factor": 0, "columns": 0}

    third = _result(scenarios[2])  # another run (speed): the track's assembly shared
    last = share.cache_stats()
    assert _delta(after, last, "hits")["track"] == 1
    assert _delta(after, last, "misses")["track"] == 0
    assert [first, second, third] == unshared
    # no array the compiled kernel received was read-only (numba would compile it anew)
    for sig in kernel._integrate_steps.signatures:
        assert "readonly" not in str(sig)


def test_another_support_field_is_another_track(store):
    soft = {"parameter": "subgrade.stiffness_N_per_m", "chainage_m": [0.0, 100.0]}
    a = _sample(1, support_variation=[{**soft, "factor": [1.0, 0.8]}])
    b = _sample(1, support_variation=[{**soft, "factor": [1.0, 0.7]}])
    _result(a)
    before = share.cache_stats()
    out_b = _result(b)
    after = share.cache_stats()
    assert _delta(before, after, "hits") == {"track": 0, "factor": 0, "columns": 0}
    assert _delta(before, after, "misses")["track"] == 1
    assert out_b != _result(a)  # the other field does change the result


def test_the_store_is_bounded_read_only_and_thread_safe():
    s = share.PreparedStore(max_bytes=1000, max_entries=3)
    pieces = [share.freeze(np.arange(50.0)) for _ in range(5)]  # 400 bytes each
    for i, p in enumerate(pieces):
        s.put("x", str(i), p, p.nbytes)
    assert s.stats()["bytes"] <= 1000 and s.stats()["entries"] == 2
    assert s.get("x", "0") is None and s.get("x", "4") is pieces[4]
    s.put("x", "big", np.zeros(200), 1600)  # larger than the bound: not kept
    assert s.get("x", "big") is None
    with pytest.raises(ValueError):
        pieces[4][0] = 1.0

    def hammer(t: int) -> None:
        for i in range(300):
            s.put("y", f"{t}-{i % 7}", pieces[0], 100)
            s.get("y", f"{(t + 1) % 4}-{i % 7}")

    threads = [threading.Thread(target=hammer, args=(t,)) for t in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    st = s.stats()
    assert st["entries"] <= 3 and st["bytes"] == sum(n for _, n in s._items.values())


def test_a_studys_jobs_are_queued_window_by_window():
    planned = SimpleNamespace(
        scenarios={(w, r): (f"w{w}r{r}", {}) for w in range(3) for r in range(2)},
        samples=(0, 1, 2),
    )
    order = [(w, r, k) for (w, r), _, k in job_order(planned)]
    assert order == sorted(order) and len(order) == 18
    assert [o[0] for o in order[:6]] == [0] * 6  # a window's runs and samples in a row


def test_columns_solved_in_other_sets_are_the_same_bit_for_bit(store):
    """Another run over the same block asks for an overlapping set of columns: those already
    solved come from the store, the others are solved and added; every set is exactly
    ``inverse_columns``'s (and writeable: the kernel's own)."""
    n = 300
    main = np.full(n, 4.0)
    A = sp.diags([main, -np.ones(n - 1), -np.ones(n - 1), -0.3 * np.ones(n - 5)], [0, -1, 1, -5])
    factor = factorize(A + sp.diags([-0.3 * np.ones(n - 5)], [5]))
    for dofs in ([3, 10, 50], [3, 10, 60, 200], [5], [3, 5, 10, 50, 60, 200], []):
        d = np.array(dofs, dtype=np.int64)
        ref = compliance.inverse_columns(factor, d, n)
        got = compliance.shared_columns(factor, d, n, "a factor")
        for a, b in zip(ref, got, strict=True):
            assert a.dtype == b.dtype and np.array_equal(a, b) and b.flags.writeable
    stats = share.cache_stats()
    assert stats["misses"]["columns"] == 1 and stats["hits"]["columns"] == 4


def test_a_full_store_drops_columns_before_the_track():
    """A run's segments are stored after its track: when they fill the store, the track (which
    the window's next run shares) stays and the oldest columns go."""
    s = share.PreparedStore(max_bytes=1000, max_entries=10)
    s.put("track", "t", "a track", 300)
    s.put("factor", "f", "a factor", 300)
    for i in range(3):
        s.put("columns", str(i), "columns", 300)
    assert s.get("track", "t") == "a track" and s.get("factor", "f") == "a factor"
    assert s.get("columns", "0") is None and s.get("columns", "2") == "columns"


def test_a_full_store_drops_an_older_windows_track_before_the_shared_columns():
    """The windows of a study come one after another, each with its own track, while the
    factors and columns of equal stretches serve them all: a full store drops the older
    tracks (the least recently used first) and keeps the latest track and the columns."""
    s = share.PreparedStore(max_bytes=1000, max_entries=10)
    s.put("columns", "shared", "columns", 200)
    for w in range(3):
        s.put("track", f"w{w}", f"track {w}", 300)
        assert s.get("columns", "shared") == "columns"  # each window's segments use them
    s.put("factor", "f", "a factor", 300)
    assert s.get("track", "w0") is None and s.get("track", "w1") is None
    assert s.get("track", "w2") == "track 2" and s.get("columns", "shared") == "columns"
    assert s.get("factor", "f") == "a factor"


def test_the_whole_track_shares_its_factor_and_columns_too(store):
    """Without the moving window (the whole track integrated) the second sample takes the
    whole track's factor and compliance columns from the store, bit for bit."""
    whole = {"track_length_m": 60.0, "duration_s": 0.1, "solver": {"moving_window": "off"}}
    scenarios = [_sample(1, **whole), _sample(2, **whole)]
    share.set_sharing(False)
    unshared = [_result(s) for s in scenarios]
    share.set_sharing(True)
    shared = [_result(s) for s in scenarios]
    stats = share.cache_stats()
    assert stats["hits"] == {"track": 1, "factor": 1, "columns": 1}
    assert stats["misses"] == {"track": 1, "factor": 1, "columns": 1}
    assert shared == unshared


def test_equal_stretches_of_track_share_their_factors_bit_for_bit(store):
    """The segments of a uniform track, and of another window far along the line (87 km on,
    where the doubles' spacing is 1.5e-11 m), are equal blocks wherever they lie (element
    lengths to the nanometre: mesh.LENGTH_DECIMALS): they share a few factors and their
    compliance columns, and change no result."""
    run = {"track_length_m": 600.0, "duration_s": 6.0, "speed_kmh": 300.0, "time_step_s": 4e-4}
    further = {**run, "track_start_m": 87654.5, "monitored_points_m": [87714.5]}
    scenarios = [_sample(1, **run), _sample(1, **further)]
    share.set_sharing(False)
    unshared = [_result(s) for s in scenarios]
    share.set_sharing(True)
    first = _result(scenarios[0])
    stats = share.cache_stats()
    segments = stats["misses"]["factor"] + stats["hits"].get("factor", 0)
    assert segments >= 20
    assert stats["misses"]["factor"] <= segments // 3  # first, last and a few phases
    second = _result(scenarios[1])  # the same track 87 km further on: every block known
    after = share.cache_stats()
    assert _delta(stats, after, "misses")["factor"] == 0
    assert _delta(stats, after, "hits")["factor"] == segments
    assert [first, second] == unshared
