"""Lines and geometry recordings through HTTP (issue 11): versions, 422s naming the field,
roles, recording upload (CSV multipart and JSON) with its EN 13848 quality, the profile, the
audit trail."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from auth_helpers import bearer
from trackvib.geometry import d1_response

SOFT = {"ballast": {"stiffness_N_per_m": 2.0e7}}
LINE: dict[str, Any] = {
    "id": "L1",
    "name": "Test line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "label": "cutting", "start_m": 0, "end_m": 600},
        {"id": "B", "label": "soft embankment", "start_m": 600, "end_m": 1000, "track": SOFT},
    ],
}
DX = 0.25
WAVELENGTH = 10.0  # m, inside the D1 band
A_LOW, A_HIGH = 3.0, 4.0  # mm, sine amplitude on [0, 600) and [600, 1000]
DIP_MM, DIP_AT, DIP_LEN = 25.0, 300.0, 8.0


def _detail(r) -> list[dict[str, Any]]:
    body = r.json()
    assert isinstance(body["detail"], list), body
    return body["detail"]


def _profile() -> tuple[np.ndarray, np.ndarray]:
    x = np.arange(0.0, 1000.0 + DX / 2, DX)
    amp = np.where(x < 600.0, A_LOW, A_HIGH)
    y = amp * np.sin(2 * np.pi * x / WAVELENGTH)
    u = (x - DIP_AT) / DIP_LEN
    y -= np.where(np.abs(u) <= 0.5, 0.5 * DIP_MM * (1 + np.cos(2 * np.pi * u)), 0.0)
    return x, y


def _csv(x, y, header="chainage_m,longitudinal_level_mm") -> bytes:
    return (
        header + "\n" + "\n".join(f"{a:.8g},{b:.4f}" for a, b in zip(x, y, strict=True))
    ).encode()


@pytest.fixture
def line(client):
    r = client.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return r.json()


@pytest.fixture(scope="module")
def line_module_client(make_module_client):
    """One client with line L1, for the module's tests that write nothing more to it."""
    c = make_module_client()
    r = c.post("/lines", json=LINE)
    assert r.status_code == 201, r.text
    return c


def test_create_get_list_and_replace_keep_versions(client, line):
    assert line["version"] == 1 and line["recordings"] == 0
    assert (line["start_m"], line["end_m"]) == (0, 1000)
    assert [s["id"] for s in line["sections"]] == ["A", "B"]
    assert line["sections"][1]["track"] == SOFT and line["track"] == "zhai-2004"
    assert line["created_by"] and line["created_at"]
    body = client.get("/lines").json()
    assert body["total"] == 1 and body["items"][0]["id"] == "L1"
    new = {
        **LINE,
        "id": None,
        "sections": [*LINE["sections"], {"id": "C", "start_m": 1000, "end_m": 1500}],
    }
    del new["id"]
    r = client.put("/lines/L1", json=new)
    assert r.status_code == 200, r.text
    assert r.json()["version"] == 2 and r.json()["end_m"] == 1500
    assert len(client.get("/lines/L1").json()["sections"]) == 3
    old = client.get("/lines/L1", params={"version": 1}).json()
    assert old["version"] == 1 and [s["id"] for s in old["sections"]] == ["A", "B"]
    versions = client.get("/lines/L1/versions").json()["items"]
    assert [(v["version"], v["sections"]) for v in versions] == [(2, 3), (1, 2)]
    assert client.get("/lines/L1", params={"version": 3}).status_code == 404
    r = client.put("/lines/L1", json={**LINE, "id": "L2"})
    assert r.status_code == 422 and _detail(r)[0]["loc"] == ["body", "id"]
    assert client.get("/lines/nope").status_code == 404
    events = client.get("/audit", params={"target_type": "line", "target_id": "L1"}).json()
    assert [e["action"] for e in events["items"]] == ["line.replace", "line.create"]
    assert events["items"][0]["before"]["version"] == 1
    assert events["items"][0]["after"]["version"] == 2


def test_duplicate_line_is_409(client, line):
    r = client.post("/lines", json=LINE)
    assert r.status_code == 409 and _detail(r)[0]["loc"] == ["body", "id"]


@pytest.mark.parametrize(
    ("change", "loc"),
    [
        (
            {
                "sections": [
                    {"id": "A", "start_m": 0, "end_m": 10},
                    {"id": "A", "start_m": 10, "end_m": 20},
                ]
            },
            ["body", "sections", 1, "id"],
        ),
        (
            {
                "sections": [
                    {"id": "A", "start_m": 0, "end_m": 10},
                    {"id": "B", "start_m": 5, "end_m": 20},
                ]
            },
            ["body", "sections", 1, "start_m"],
        ),
        (
            {
                "sections": [
                    {"id": "A", "start_m": 10, "end_m": 20},
                    {"id": "B", "start_m": 0, "end_m": 5},
                ]
            },
            ["body", "sections", 1, "start_m"],
        ),
        (
            {
                "sections": [
                    {
                        "id": "A",
                        "start_m": 0,
                        "end_m": 10,
                        "track": {"ballast": {"stiffness_N_per_m": -1}},
                    }
                ]
            },
            ["body", "sections", 0, "track", "ballast", "stiffness_N_per_m"],
        ),
        (
            {"sections": [{"id": "A", "start_m": 0, "end_m": 10, "track": {"balast": {}}}]},
            ["body", "sections", 0, "track", "balast"],
        ),
        ({"sections": [{"id": "A", "start_m": 10, "end_m": 10}]}, ["body", "sections", 0, "end_m"]),
        ({"track": "no-such-track"}, ["body", "track"]),
        ({"id": "bad id/with slash"}, ["body", "id"]),
        ({"id": "x" * 65}, ["body", "id"]),
    ],
)
def test_bad_lines_are_422_naming_the_field(module_client, change, loc):
    client = module_client  # writes nothing: one app for every case
    r = client.post("/lines", json={**LINE, **change})
    assert r.status_code == 422, r.text
    assert loc in [d["loc"] for d in _detail(r)], _detail(r)
    assert client.get("/lines").json()["total"] == 0  # nothing half-written


def test_viewer_cannot_write(client, line, viewer_token):
    v = bearer(viewer_token)
    assert client.get("/lines/L1", headers=v).status_code == 200
    assert client.post("/lines", json={**LINE, "id": "L9"}, headers=v).status_code == 403
    assert client.put("/lines/L1", json=LINE, headers=v).status_code == 403
    x, y = _profile()
    r = client.post(
        "/lines/L1/recordings",
        json={"name": "r", "chainage_m": x.tolist(), "longitudinal_level_mm": y.tolist()},
        headers=v,
    )
    assert r.status_code == 403
    assert client.get("/lines/L1/recordings", headers=v).json()["items"] == []
    r = client.post(  # the admin's upload; the viewer may read it but not delete it
        "/lines/L1/recordings",
        json={"name": "r", "chainage_m": x.tolist(), "longitudinal_level_mm": y.tolist()},
    )
    assert r.status_code == 201, r.text
    rid = r.json()["id"]
    assert client.get(f"/recordings/{rid}/profile", headers=v).status_code == 200
    assert client.delete(f"/recordings/{rid}", headers=v).status_code == 403
    assert client.get(f"/recordings/{rid}", headers=v).status_code == 200


def _default_rules(client) -> dict[str, Any]:
    return client.get("/limit-sets/default").json()["quantities"]


def _level(value: float, rule: dict[str, Any]) -> str | None:
    out = None
    for lv in ("alert", "intervention", "immediate_action"):
        if rule.get(lv) is not None and value >= rule[lv]:
            out = lv
    return out


def _check_quality(client, rec: dict[str, Any]) -> None:
    rules = _default_rules(client)
    q = rec["quality"]
    assert q["window_m"] == 200 and q["limit_set"] == "default" and q["limit_set_version"]
    gain = float(d1_response(WAVELENGTH, DX)[0])
    sd = {(w["from_m"], w["to_m"]): w for w in q["sd"] if w["rail"] == "left"}
    assert list(sd) == [(0, 200), (200, 400), (400, 600), (600, 800), (800, 1000)]
    for key, amp in (
        ((0, 200), A_LOW),
        ((400, 600), A_LOW),
        ((600, 800), A_HIGH),
        ((800, 1000), A_HIGH),
    ):
        expected = amp * gain / math.sqrt(2)  # SD of a sine, through the filter's gain
        assert sd[key]["sd_mm"] == pytest.approx(expected, rel=0.03), key
        assert sd[key]["level"] == _level(sd[key]["sd_mm"], rules["longitudinal_level_sd_mm"])
    assert sd[(200, 400)]["sd_mm"] > sd[(0, 200)]["sd_mm"]  # the dip adds to its window
    assert sd[(600, 800)]["level"] == "intervention"  # 4 mm sine: SD 2.8 mm > 2.7 mm
    dips = [
        d
        for d in q["isolated_defects"]
        if abs(d["chainage_m"] - DIP_AT) < 2 and d["rail"] == "left"
    ]
    assert len(dips) == 1, q["isolated_defects"]
    dip = dips[0]
    assert dip["signed_mm"] < 0 and dip["from_m"] < DIP_AT < dip["to_m"]
    assert 0.6 * DIP_MM < dip["value_mm"] < DIP_MM + A_LOW
    assert dip["level"] == _level(dip["value_mm"], rules["longitudinal_level_d1_mm"])
    secs = {s["section_id"]: s for s in q["sections"]}
    assert (secs["A"]["from_m"], secs["A"]["to_m"]) == (0, 600)
    assert (secs["B"]["from_m"], secs["B"]["to_m"]) == (600, 1000)
    assert secs["A"]["max_isolated_mm"] == pytest.approx(dip["value_mm"], abs=1e-3)
    assert secs["B"]["max_sd_mm"] == pytest.approx(A_HIGH * gain / math.sqrt(2), rel=0.03)
    assert secs["B"]["level"] == "intervention" and secs["A"]["level"] == dip["level"]
    assert q["worst_level"] == max(
        (secs["A"]["level"], secs["B"]["level"]),
        key=("alert", "intervention", "immediate_action").index,
    )


def test_csv_upload_computes_the_quality(client, line):
    x, y = _profile()
    r = client.post(
        "/lines/L1/recordings",
        files={"file": ("spring.csv", _csv(x, y), "text/csv")},
        data={"name": "spring run", "recorded_on": "2026-04-01"},
    )
    assert r.status_code == 201, r.text
    rec = r.json()
    assert (rec["line_id"], rec["line_version"], rec["name"]) == ("L1", 1, "spring run")
    assert rec["recorded_on"] == "2026-04-01" and rec["samples"] == x.size
    assert (rec["from_m"], rec["to_m"], rec["sample_interval_m"]) == (0, 1000, DX)
    _check_quality(client, rec)
    assert client.get(f"/recordings/{rec['id']}").json() == rec
    assert client.get("/lines/L1").json()["recordings"] == 1
    prof = client.get(f"/recordings/{rec['id']}/profile").json()
    assert len(prof["chainage_m"]) == len(prof["d1_mm"]) == x.size
    assert np.allclose(prof["longitudinal_level_mm"], np.round(y, 4), atol=1e-4)
    d1 = np.asarray(prof["d1_mm"])
    inner = (x > 420) & (x < 580)  # the 3 mm sine, away from the dip and the amplitude step
    gain = float(d1_response(WAVELENGTH, DX)[0])
    assert np.max(np.abs(d1[inner])) == pytest.approx(A_LOW * gain, rel=0.01)


def test_json_upload_with_the_right_rail_and_delete(client, line):
    x, y = _profile()
    body = {
        "name": "autumn",
        "recorded_on": "2026-10-01",
        "chainage_m": x.tolist(),
        "longitudinal_level_mm": y.tolist(),
        "longitudinal_level_right_mm": (0.5 * y).tolist(),
    }
    r = client.post("/lines/L1/recordings", json=body)
    assert r.status_code == 201, r.text
    rec = r.json()
    _check_quality(client, rec)
    assert {w["rail"] for w in rec["quality"]["sd"]} == {"left", "right"}
    prof = client.get(f"/recordings/{rec['id']}/profile").json()
    assert np.allclose(prof["d1_right_mm"], 0.5 * np.asarray(prof["d1_mm"]), atol=2e-4)
    items = client.get("/lines/L1/recordings").json()["items"]
    assert [i["id"] for i in items] == [rec["id"]]
    assert client.delete(f"/recordings/{rec['id']}").status_code == 204
    assert client.get(f"/recordings/{rec['id']}").status_code == 404
    assert client.get(f"/recordings/{rec['id']}/profile").status_code == 404
    actions = [
        e["action"]
        for e in client.get("/audit", params={"target_type": "recording"}).json()["items"]
    ]
    assert actions == ["recording.delete", "recording.create"]


def _bad_variants() -> list[tuple[str, np.ndarray, np.ndarray, str, str]]:
    x, y = _profile()
    back = x.copy()
    back[500] = back[499] - 0.1
    gap = x.copy()
    gap[2000:] += 30.0
    spike = y.copy()
    spike[1200] += 60.0
    return [
        ("non-monotonic", back, y, "chainage_m", "increase"),
        ("gap", gap, y, "chainage_m", "gap"),
        ("spike", x, spike, "longitudinal_level_mm", "spike"),
        ("metres", x, y / 1000.0, "longitudinal_level_mm", "metres"),
        ("km", x / 1000.0, y, "chainage_m", "km"),
    ]


@pytest.mark.parametrize("case", _bad_variants(), ids=lambda c: c[0])
@pytest.mark.parametrize("how", ["csv", "json"])
def test_bad_recordings_are_422_naming_the_line_and_the_column(line_module_client, case, how):
    client = line_module_client  # 422s: nothing written
    _, x, y, column, word = case
    if how == "csv":
        r = client.post(
            "/lines/L1/recordings",
            files={"file": ("bad.csv", _csv(x, y), "text/csv")},
            data={"name": "bad"},
        )
    else:
        r = client.post(
            "/lines/L1/recordings",
            json={"name": "bad", "chainage_m": x.tolist(), "longitudinal_level_mm": y.tolist()},
        )
    assert r.status_code == 422, r.text
    (item,) = _detail(r)
    assert item["loc"] == ["body", column]
    assert "'L1'" in item["msg"] and column in item["msg"] and word in item["msg"], item["msg"]
    assert client.get("/lines/L1/recordings").json()["items"] == []


def test_upload_shape_errors(client, line):
    x, y = _profile()
    r = client.post(
        "/lines/L1/recordings",
        json={"name": "r", "chainage_m": x.tolist(), "longitudinal_level_mm": y[:-1].tolist()},
    )
    assert r.status_code == 422 and _detail(r)[0]["loc"] == ["body", "longitudinal_level_mm"]
    r = client.post(
        "/lines/L1/recordings", json={"name": "r", "chainage_m": "abc", "longitudinal_level_mm": []}
    )
    assert r.status_code == 422 and _detail(r)[0]["loc"][:2] == ["body", "chainage_m"]
    assert "'L1'" in _detail(r)[0]["msg"]
    r = client.post("/lines/L1/recordings", files={"file": ("a.csv", b"chainage_m,level\n0,1\n")})
    assert r.status_code == 422 and _detail(r)[0]["loc"] == ["body", "level"]
    r = client.post(
        "/lines/L1/recordings", data={"name": "no file"}, files={"other": ("a.txt", b"x")}
    )
    assert r.status_code == 422 and _detail(r)[0]["loc"] == ["body", "file"]
    r = client.post("/lines/L1/recordings", content=b"x", headers={"content-type": "text/plain"})
    assert r.status_code == 415
    r = client.post(
        "/lines/NOPE/recordings",
        json={"name": "r", "chainage_m": x.tolist(), "longitudinal_level_mm": y.tolist()},
    )
    assert r.status_code == 404
    r = client.post(
        "/lines/L1/recordings",
        json={
            "name": "r",
            "chainage_m": x.tolist(),
            "longitudinal_level_mm": y.tolist(),
            "limit_set": "nope",
        },
    )
    assert r.status_code == 404 and _detail(r)[0]["loc"] == ["body", "limit_set"]


def test_quantities_and_limit_sets_know_the_geometry_quantities(client):
    items = {i["name"]: i for i in client.get("/quantities").json()["items"]}
    assert items["longitudinal_level_d1_mm"]["applies_to"] == "geometry"
    assert items["longitudinal_level_sd_mm"]["applies_to"] == "geometry"
    assert items["rail_deflection_mm"]["applies_to"] == "response"
    rules = _default_rules(client)
    assert rules["longitudinal_level_d1_mm"]["immediate_action"] is not None
    # a limit set made without the geometry quantities is still refused unless said so
    kept = {k: v for k, v in rules.items() if not k.startswith("longitudinal_level")}
    r = client.post("/limit-sets", json={"name": "no-geom", "quantities": kept})
    assert r.status_code == 422 and _detail(r)[0]["type"] == "missing_quantities"
    assert set(_detail(r)[0]["missing"]) == {"longitudinal_level_d1_mm", "longitudinal_level_sd_mm"}
