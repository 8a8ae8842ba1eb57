"""Issue 22, item 1: a line's measurements (loaded_deflection, axle_box_acceleration) uploaded
as CSV or JSON, listed, read, profiled and deleted; bad input is a 422 naming the line and
the column or field, and nothing is stored."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

LINE: dict[str, Any] = {
    "id": "M1",
    "name": "measured line",
    "track": "seed-ballasted",
    "sections": [{"id": "A", "start_m": 0, "end_m": 200}],
}
X = [0.5 * i for i in range(401)]
W = [round(0.7 + 0.1 * np.sin(i / 20), 4) for i in range(401)]


def _deflection(**over: Any) -> dict[str, Any]:
    return {
        "kind": "loaded_deflection",
        "name": "rsmv spring",
        "measured_on": "2026-04-01",
        "chainage_m": X,
        "deflection_mm": W,
        "axle_load_kN": 180.0,
        **over,
    }


@pytest.fixture
def line(client):
    r = client.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return r.json()


@pytest.fixture(scope="module")
def line_module_client(make_module_client):
    """One client with the line, for the module's tests that write nothing more to it."""
    c = make_module_client()
    r = c.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return c


def _count(client) -> int:
    return len(client.get(f"/lines/{LINE['id']}/measurements").json()["items"])


def test_json_and_csv_uploads_store_the_same_columns_and_fields(client, line):
    r = client.post(f"/lines/{LINE['id']}/measurements", json=_deflection(speed_kmh=60))
    assert r.status_code == 201, r.text
    a = r.json()
    assert a["kind"] == "loaded_deflection" and a["line_version"] == 1
    assert a["fields"] == {"axle_load_kN": 180.0, "speed_kmh": 60.0}
    assert (a["from_m"], a["to_m"], a["samples"]) == (0.0, 200.0, 401)
    assert a["columns"] == ["chainage_m", "deflection_mm"]

    text = "deflection_mm;chainage_m\n" + "".join(
        f"{str(w).replace('.', ',')};{str(x).replace('.', ',')}\n"
        for x, w in zip(X, W, strict=True)
    )
    r = client.post(
        f"/lines/{LINE['id']}/measurements",
        files={"file": ("run.csv", text.encode(), "text/csv")},
        data={"kind": "loaded_deflection", "axle_load_kN": "180"},
    )
    assert r.status_code == 201, r.text
    b = r.json()
    assert b["name"] == "run.csv" and b["fields"] == {"axle_load_kN": 180.0, "speed_kmh": None}
    for m in (a, b):
        prof = client.get(f"/measurements/{m['id']}/profile").json()
        assert prof["chainage_m"] == X
        assert prof["values"] == {"deflection_mm": W}
    listed = client.get(f"/lines/{LINE['id']}/measurements").json()["items"]
    assert [m["id"] for m in listed] == [b["id"], a["id"]]
    assert client.get(f"/measurements/{a['id']}").json() == a
    events = client.get("/audit", params={"limit": 10}).json()["items"]
    assert [e["action"] for e in events[:2]] == ["measurement.create"] * 2


def test_axle_box_acceleration_is_stored_with_its_fields(client, line):
    body = {
        "kind": "axle_box_acceleration",
        "name": "inframon",
        "chainage_m": X,
        "acceleration_m_per_s2": [0.1 * (i % 7) for i in range(401)],
        "vehicle": "manchester-coach",
        "speed_kmh": 120,
        "wheel": 0,
        "sample_rate_Hz": 250,
    }
    r = client.post(f"/lines/{LINE['id']}/measurements", json=body)
    assert r.status_code == 201, r.text
    assert r.json()["fields"] == {
        "vehicle": "manchester-coach",
        "speed_kmh": 120.0,
        "wheel": 0,
        "sample_interval_m": None,
        "sample_rate_Hz": 250.0,
    }
    # a wheel the coach does not have, and both samplings at once: 422 naming the field
    r = client.post(f"/lines/{LINE['id']}/measurements", json={**body, "wheel": 9})
    assert r.status_code == 422
    (item,) = r.json()["detail"]
    assert item["loc"] == ["body", "wheel"] and "'M1'" in item["msg"] and "4 wheels" in item["msg"]
    r = client.post(f"/lines/{LINE['id']}/measurements", json={**body, "sample_interval_m": 0.25})
    assert r.status_code == 422 and "exactly one" in r.text
    assert _count(client) == 1


@pytest.mark.parametrize(
    ("over", "loc", "words"),
    [
        ({"deflection_mm": W[:-1]}, ["body", "deflection_mm"], "400 samples"),
        ({"deflection_mm": [-0.1, *W[1:]]}, ["body", "deflection_mm"], "sample 0"),
        ({"chainage_m": [0.0, 0.0, *X[2:]]}, ["body", "chainage_m"], "increase strictly"),
        ({"axle_load_kN": 0}, ["body", "axle_load_kN"], "greater than 0"),
        ({"kind": "falling_weight"}, ["body", "kind"], "loaded_deflection"),
    ],
)
def test_bad_json_is_a_422_naming_line_and_column_and_stores_nothing(
    line_module_client, over, loc, words
):
    client = line_module_client
    r = client.post(f"/lines/{LINE['id']}/measurements", json=_deflection(**over))
    assert r.status_code == 422, r.text
    item = r.json()["detail"][0]
    assert item["loc"][: len(loc)] == loc, item
    assert words in r.text
    if loc[1] != "kind":
        assert f"line {LINE['id']!r}" in item["msg"]
    assert _count(client) == 0


def test_bad_csv_names_the_column_and_the_line(client, line):
    text = "chainage_m,deflection_mm\n0,0.7\n0.5,abc\n"
    r = client.post(
        f"/lines/{LINE['id']}/measurements",
        files={"file": ("run.csv", text.encode(), "text/csv")},
        data={"kind": "loaded_deflection", "axle_load_kN": "180"},
    )
    assert r.status_code == 422
    (item,) = r.json()["detail"]
    assert item["loc"] == ["body", "deflection_mm"] and "'M1'" in item["msg"]
    assert "'abc' is not a number" in item["msg"]
    text = "chainage_m,level_mm\n0,0.7\n0.5,0.8\n"
    r = client.post(
        f"/lines/{LINE['id']}/measurements",
        files={"file": ("run.csv", text.encode(), "text/csv")},
        data={"kind": "loaded_deflection", "axle_load_kN": "180"},
    )
    assert r.status_code == 422 and "unknown column 'level_mm'" in r.text
    assert _count(client) == 0


def test_delete_is_audited_and_a_viewer_may_not_write(client, make_client, line):
    m = client.post(f"/lines/{LINE['id']}/measurements", json=_deflection()).json()
    viewer = make_client("viewer")
    assert viewer.post(f"/lines/{LINE['id']}/measurements", json=_deflection()).status_code == 403
    assert client.delete(f"/measurements/{m['id']}").status_code == 204
    assert client.get(f"/measurements/{m['id']}").status_code == 404
    assert client.get(f"/measurements/{m['id']}/profile").status_code == 404
    ev = client.get("/audit", params={"limit": 1}).json()["items"][0]
    assert ev["action"] == "measurement.delete" and ev["before"]["samples"] == 401
    assert client.post("/lines/NOPE/measurements", json=_deflection()).status_code == 404
