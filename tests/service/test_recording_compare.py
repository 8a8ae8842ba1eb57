"""Compare two recordings of a line (issue 18 item 19): GET
/lines/{id}/recordings/compare?a=&b= gives both D1 traces on a common chainage grid over their
overlap, their difference b - a and the SD per window of both on the same windows. Recording b
is recording a plus a known dip, so the difference is the D1 filter of the dip alone, computed
here from the dip, and each SD is the population SD of each recording's own D1 on the windows."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from trackvib.geometry import d1_filter

LINE: dict[str, Any] = {
    "id": "CMP",
    "name": "Compare line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "start_m": 0, "end_m": 600},
        {"id": "B", "start_m": 600, "end_m": 1200},
    ],
}
DX = 0.25
DIP_MM, DIP_AT, DIP_LEN = 12.0, 450.0, 6.0  # the dip added to recording b


def _track(x: np.ndarray) -> np.ndarray:
    """The recorded level (mm) of recording a: two sines in the D1 band, stronger after 600 m."""
    amp = np.where(x < 600.0, 1.5, 2.5)
    return amp * np.sin(2 * np.pi * x / 10.0) + 0.8 * np.sin(2 * np.pi * x / 17.0 + 0.3)


def _dip(x: np.ndarray) -> np.ndarray:
    """A raised-cosine dip, negative (down), DIP_MM deep at DIP_AT, DIP_LEN long (mm)."""
    u = (x - DIP_AT) / DIP_LEN
    return -np.where(np.abs(u) <= 0.5, 0.5 * DIP_MM * (1 + np.cos(2 * np.pi * u)), 0.0)


def _upload(client, line_id: str, name: str, day: str, x: np.ndarray, y: np.ndarray) -> int:
    r = client.post(
        f"/lines/{line_id}/recordings",
        json={
            "name": name,
            "recorded_on": day,
            "chainage_m": x.tolist(),
            "longitudinal_level_mm": y.tolist(),
        },
    )
    assert r.status_code == 201, r.text
    return r.json()["id"]


@pytest.fixture
def two(client) -> tuple[int, int, np.ndarray]:
    assert client.post("/lines", json=LINE).status_code == 201
    x = np.arange(0.0, 1000.0 + DX / 2, DX)
    a = _upload(client, "CMP", "spring", "2026-03-01", x, _track(x))
    b = _upload(client, "CMP", "autumn", "2026-10-01", x, _track(x) + _dip(x))
    return a, b, x


def _detail(r) -> dict[str, Any]:
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    return item


def test_difference_is_the_d1_of_the_added_dip(client, two):
    a, b, x = two
    r = client.get("/lines/CMP/recordings/compare", params={"a": a, "b": b})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["a"]["id"] == a and body["b"]["id"] == b
    assert body["a"]["recorded_on"] == "2026-03-01" and body["b"]["recorded_on"] == "2026-10-01"
    assert (body["from_m"], body["to_m"]) == (0.0, 1000.0)
    assert body["grid_step_m"] == DX
    xs = np.asarray(body["chainage_m"])
    # 4001 samples: short enough to be returned whole (no decimation)
    assert body["display_step_m"] == DX and xs.size == x.size
    assert np.allclose(xs, x)
    want_a = d1_filter(x, _track(x) / 1000.0) * 1000.0
    want_dip = d1_filter(x, _dip(x) / 1000.0) * 1000.0
    assert np.allclose(body["d1_a_mm"], want_a, atol=2e-3)
    assert np.allclose(body["d1_b_mm"], want_a + want_dip, atol=2e-3)
    diff = np.asarray(body["difference_mm"])
    assert np.allclose(diff, want_dip, atol=2e-3)
    # the change reads as a dip at the dip's place, most of its depth kept by the D1 band
    k = int(np.argmax(np.abs(diff)))
    assert abs(xs[k] - DIP_AT) <= DX and diff[k] < -0.5 * DIP_MM
    big = body["largest_difference"]
    assert abs(big["chainage_m"] - DIP_AT) <= DX
    assert big["difference_mm"] == pytest.approx(float(want_dip.min()), abs=2e-3)
    # away from the dip nothing changed
    far = np.abs(xs - DIP_AT) > 100.0  # beyond the filter's ringing
    assert np.max(np.abs(diff[far])) < 0.01


def test_sd_windows_are_the_same_for_both_and_match(client, two):
    a, b, x = two
    body = client.get("/lines/CMP/recordings/compare", params={"a": a, "b": b}).json()
    assert body["window_m"] == 200.0
    sd = body["sd"]
    # the same fixed windows for both: the line's grid, every 200 m from each section's start
    assert [(w["from_m"], w["to_m"]) for w in sd] == [
        (i * 200.0, i * 200.0 + 200.0) for i in range(5)
    ]
    d1a = d1_filter(x, _track(x) / 1000.0) * 1000.0
    d1b = d1_filter(x, (_track(x) + _dip(x)) / 1000.0) * 1000.0
    for w in sd:
        # a window holds its samples from its start up to the next window's start (the line's
        # grid goes on to 1+200, so the sample at 1+000 belongs to a window without data)
        mask = (x >= w["from_m"]) & (x < w["to_m"])
        assert w["sd_a_mm"] == pytest.approx(float(np.std(d1a[mask])), abs=2e-4)
        assert w["sd_b_mm"] == pytest.approx(float(np.std(d1b[mask])), abs=2e-4)
    # the dip at 450 m raises the SD of the window 400-600 only
    grew = [w["from_m"] for w in sd if w["sd_b_mm"] - w["sd_a_mm"] > 0.01]
    assert grew == [400.0]


def test_partial_overlap_and_decimation(client):
    assert client.post("/lines", json=LINE).status_code == 201
    xa = np.arange(0.0, 1000.0 + DX / 2, DX)
    xb = np.arange(450.0, 1200.0 + 0.5 / 2, 0.5)  # coarser and shifted
    a = _upload(client, "CMP", "a", "2026-03-01", xa, _track(xa))
    b = _upload(client, "CMP", "b", "2026-10-01", xb, _track(xb))
    body = client.get(
        "/lines/CMP/recordings/compare", params={"a": a, "b": b, "max_points": 600}
    ).json()
    assert (body["from_m"], body["to_m"]) == (450.0, 1000.0)
    assert body["grid_step_m"] == 0.5  # the coarser of the two
    xs = np.asarray(body["chainage_m"])
    assert xs.size <= 600 and xs[0] >= 450.0 and xs[-1] <= 1000.0
    assert body["display_step_m"] > 0.5 and body["decimation"]
    assert len(body["d1_a_mm"]) == len(body["d1_b_mm"]) == len(body["difference_mm"]) == xs.size
    # the extremes survive decimation: the D1 amplitude of a's track is still reached
    d1a = d1_filter(xa, _track(xa) / 1000.0) * 1000.0
    inside = (xa >= 450.0) & (xa <= 1000.0)
    assert max(body["d1_a_mm"]) == pytest.approx(float(d1a[inside].max()), abs=0.05)
    # the windows are the line's fixed grid, not cut from the overlap's start at 0+450
    assert [(w["from_m"], w["to_m"]) for w in body["sd"]] == [
        (400.0, 600.0),
        (600.0, 800.0),
        (800.0, 1000.0),
    ]


def test_unknown_foreign_and_disjoint_recordings_are_422(client, two):
    a, b, x = two
    url = "/lines/CMP/recordings/compare"
    item = _detail(client.get(url, params={"a": 9999, "b": b}))
    assert item["loc"] == ["query", "a"] and "9999" in item["msg"]
    item = _detail(client.get(url, params={"a": a}))
    assert item["loc"] == ["query", "b"]
    item = _detail(client.get(url, params={"a": a, "b": a}))
    assert item["loc"] == ["query", "b"] and "same" in item["msg"]
    other = {**LINE, "id": "OTHER"}
    assert client.post("/lines", json=other).status_code == 201
    far = np.arange(2000.0, 2500.0 + DX / 2, DX)
    c = _upload(client, "OTHER", "other line", "2026-05-01", x, _track(x))
    item = _detail(client.get(url, params={"a": a, "b": c}))
    assert item["loc"] == ["query", "b"] and "OTHER" in item["msg"]
    d = _upload(client, "CMP", "far", "2026-05-01", far, _track(far))
    item = _detail(client.get(url, params={"a": d, "b": b}))
    assert item["loc"] == ["query", "b"] and "overlap" in item["msg"]
    assert client.get("/lines/NOPE/recordings/compare", params={"a": a, "b": b}).status_code == 404
