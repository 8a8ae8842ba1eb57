"""Lines on the map (issue 25 item 1): a line's `geometry` (a GeoJSON LineString in WGS84 with
`start_m` or `chainage_m` per vertex) is checked with shapely and the geodesic length, stored
per version, and `GET /lines/{id}/sections.geojson` cuts it by chainage. Lengths and points are
compared with tests/geo_helpers.py (each segment in its own tangent plane), not the service's
geodesic formulas."""

from __future__ import annotations

import json
import math

import geojson
import pytest

import geo_helpers as geo
from trackvib.service.lines import geometry as line_geometry

from .conftest import ROOT_URL

LON0, LAT0 = 4.35, 50.85  # assumed place for the tests (Brussels)
# a bent line of 1200 m: segments of 200-300 m (the helpers' tangent planes hold to mm there)
STEPS = [(250, 0), (200, 100), (0, 250), (-150, 200), (180, 140)]
COORDS = geo.polyline(LON0, LAT0, STEPS)
LENGTH = geo.length(COORDS)
SECTIONS = [
    {"id": "A", "label": "cutting", "start_m": 1000, "end_m": 1400},
    {"id": "B", "label": "bank", "start_m": 1400, "end_m": round(1000 + LENGTH, 3)},
]


def line(line_id: str = "G1", **geometry) -> dict:
    return {
        "id": line_id,
        "name": "line on the map",
        "track": "zhai-2004",
        "sections": SECTIONS,
        "geometry": {"type": "LineString", "coordinates": COORDS, **geometry},
    }


def loc_of(r) -> list[list]:
    return [d["loc"] for d in r.json()["detail"]]


def test_geodesic_length_is_the_tangent_plane_sum_within_a_centimetre():
    chain = line_geometry.vertex_chainages({"coordinates": COORDS, "start_m": 0.0})
    for k in range(1, len(COORDS)):
        assert chain[k] == pytest.approx(geo.length(COORDS[: k + 1]), abs=0.01)


def test_a_100_km_line_has_no_projection_error():
    """100 km diagonal then north at 50 degrees (a local map about the centroid would be
    off by tens of metres here): the geodesic sum matches 100 m tangent-plane steps."""
    steps = [(70.0, 70.0)] * 500 + [(0.0, 100.0)] * 300
    coords = geo.polyline(LON0, LAT0, steps)
    chain = line_geometry.vertex_chainages({"coordinates": coords, "start_m": 0.0})
    assert chain[-1] == pytest.approx(geo.length(coords), abs=0.05)
    assert chain[-1] == pytest.approx(500 * math.hypot(70, 70) + 300 * 100, rel=1e-6)


def test_a_line_with_geometry_is_stored_with_its_start(client):
    r = client.post("/lines", json=line())
    assert r.status_code == 201, r.text
    g = client.get("/lines/G1").json()["geometry"]
    assert g["type"] == "LineString" and g["coordinates"] == COORDS
    assert g["start_m"] == 1000  # default: the first section's start
    # a new version without geometry drops it; the old version keeps it
    body = {k: v for k, v in line().items() if k != "geometry"}
    assert client.put("/lines/G1", json=body).status_code == 200
    assert client.get("/lines/G1").json()["geometry"] is None
    assert client.get("/lines/G1", params={"version": 1}).json()["geometry"]["start_m"] == 1000


def test_self_crossing_line_is_422_naming_the_field(module_client):
    client = module_client  # a 422: nothing written
    crossing = geo.polyline(LON0, LAT0, [(400, 0), (0, 300), (-200, -400), (0, 400)])
    body = line("X1")
    body["geometry"]["coordinates"] = crossing
    body["geometry"]["chainage_m"] = [1000, 1400, 1500, 1600, 1637]  # no length check
    r = client.post("/lines", json=body)
    assert r.status_code == 422, r.text
    assert loc_of(r) == [["body", "geometry", "coordinates"]]
    assert r.json()["detail"][0]["type"] == "self_crossing"
    assert client.get("/lines/X1").status_code == 404


def test_zero_length_line_is_422(module_client):
    client = module_client  # a 422: nothing written
    body = line("Z1")
    body["geometry"]["coordinates"] = [[LON0, LAT0]] * 3
    r = client.post("/lines", json=body)
    assert r.status_code == 422, r.text
    assert loc_of(r) == [["body", "geometry", "coordinates"]]
    assert r.json()["detail"][0]["type"] == "zero_length"


@pytest.mark.parametrize(("stretch", "status"), [(1.005, 201), (0.995, 201), (1.02, 422)])
def test_length_must_match_the_sections_within_one_percent(client, stretch, status):
    body = line("LEN")
    body["sections"] = [
        {"id": "A", "start_m": 0, "end_m": 500},
        {"id": "B", "start_m": 500, "end_m": round(LENGTH / stretch, 3)},
    ]
    r = client.post("/lines", json=body)
    assert r.status_code == status, r.text
    if status == 422:
        assert loc_of(r) == [["body", "geometry"]]
        assert r.json()["detail"][0]["type"] == "length_mismatch"
        assert f"{LENGTH:.1f} m" in r.json()["detail"][0]["msg"]


def test_chainage_per_vertex_needs_no_matching_length_but_must_cover(client):
    # the vertices' chainages say 1.1 m of track per metre of map (e.g. a survey's chainage)
    chain = [1000 + 1.1 * geo.length(COORDS[: k + 1]) for k in range(len(COORDS))]
    body = line("CH", chainage_m=chain)
    body["sections"] = [
        {"id": "A", "start_m": 1000, "end_m": 1500},
        {"id": "B", "start_m": 1500, "end_m": round(chain[-1], 3)},
    ]
    assert client.post("/lines", json=body).status_code == 201
    short = line("CH2", chainage_m=chain[:-1])
    r = client.post("/lines", json=short)
    assert r.status_code == 422 and loc_of(r) == [["body", "geometry", "chainage_m"]]
    body["id"] = "CH3"
    body["sections"][1]["end_m"] = chain[-1] + 50
    r = client.post("/lines", json=body)
    assert r.status_code == 422 and loc_of(r) == [["body", "geometry", "chainage_m"]]
    assert r.json()["detail"][0]["type"] == "chainage_range"


def test_latitude_first_is_refused(module_client):
    client = module_client  # a 422: nothing written
    body = line("LL")
    body["geometry"]["coordinates"] = [[p[1], p[0] + 100] for p in COORDS]
    r = client.post("/lines", json=body)
    assert r.status_code == 422
    assert loc_of(r)[0] == ["body", "geometry", "coordinates", 0]


def cut_checks(fc: dict, coords: list, chain: list) -> None:
    """Each feature's ends at its chainages (within 1 cm) and on the line; inner vertices the
    line's own."""
    for f in fc["features"]:
        p = f["properties"]
        line_pts = f["geometry"]["coordinates"]
        for end, x in ((line_pts[0], p["start_m"]), (line_pts[-1], p["end_m"])):
            x = min(max(x, chain[0]), chain[-1])
            assert geo.distance_m(end, geo.point_at(coords, chain, x)) < 0.01, (p, end)
            assert geo.distance_to_line_m(end, coords) < 0.01
        lo, hi = max(p["start_m"], chain[0]) + 0.001, min(p["end_m"], chain[-1]) - 0.001
        inner = [c for c, x in zip(coords, chain, strict=True) if lo < x < hi]
        assert len(inner) >= 1  # each test section holds a bend
        drawn = [q for q in line_pts[1:-1] if geo.distance_m(q, line_pts[-1]) > 0.001]
        assert [pytest.approx(c, abs=1e-9) for c in inner] == drawn


def test_sections_geojson_is_valid_and_cut_by_chainage(client):
    assert client.post("/lines", json=line()).status_code == 201
    r = client.get("/lines/G1/sections.geojson")
    assert r.status_code == 200, r.text
    assert r.headers["content-type"].startswith("application/geo+json")
    parsed = geojson.loads(r.text)
    assert parsed.is_valid, parsed.errors()
    fc = r.json()
    assert [f["properties"]["section_id"] for f in fc["features"]] == ["A", "B"]
    a = fc["features"][0]["properties"]
    assert (a["km_from"], a["km_to"], a["worst_level"], a["alerts"]) == ("1+000", "1+400", None, [])
    chain = [1000 + geo.length(COORDS[: k + 1]) for k in range(len(COORDS))]
    cut_checks(fc, COORDS, chain)
    # the two pieces meet: A's end is B's start
    assert (
        fc["features"][0]["geometry"]["coordinates"][-1]
        == (fc["features"][1]["geometry"]["coordinates"][0])
    )


def test_sections_geojson_by_chainage_per_vertex(client):
    chain = [0, 100, 700, 800, 1000, 1200]  # uneven: each segment's own scale
    body = line("PV", chainage_m=chain)
    body["sections"] = [
        {"id": "A", "start_m": 50, "end_m": 750},
        {"id": "B", "start_m": 750, "end_m": 1200},
    ]
    assert client.post("/lines", json=body).status_code == 201, body
    fc = client.get("/lines/PV/sections.geojson").json()
    assert geojson.loads(json.dumps(fc)).is_valid
    cut_checks(fc, COORDS, chain)


def test_sections_geojson_refusals(client):
    plain = {k: v for k, v in line("NOGEO").items() if k != "geometry"}
    assert client.post("/lines", json=plain).status_code == 201
    r = client.get("/lines/NOGEO/sections.geojson")
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "no_geometry"
    assert client.get("/lines/NOPE/sections.geojson").status_code == 404
    assert client.post("/lines", json=line()).status_code == 201
    r = client.get("/lines/G1/sections.geojson", params={"study_id": 999})
    assert r.status_code == 404 and loc_of(r) == [["query", "study_id"]]
    r = client.get("/lines/G1/sections.geojson", params={"forecast_id": 999})
    assert r.status_code == 404 and loc_of(r) == [["query", "forecast_id"]]
    study = client.post(
        "/studies",
        json={
            "line_id": "NOGEO",
            "from_m": 1000,
            "to_m": 1400,
            "runs": [{"vehicle": "manchester-coach", "speed_kmh": 60}],
        },
    )
    assert study.status_code == 202, study.text
    r = client.get("/lines/G1/sections.geojson", params={"study_id": study.json()["id"]})
    assert r.status_code == 422 and loc_of(r) == [["query", "study_id"]]
    assert r.json()["detail"][0]["type"] == "study_of_another_line"


def test_route_is_documented_with_its_errors(module_client):
    op = module_client.get(f"{ROOT_URL}/openapi.json").json()["paths"][
        "/api/v1/lines/{line_id}/sections.geojson"
    ]["get"]
    assert op["operationId"] == "line_sections_geojson"
    assert {"200", "404", "409", "422"} <= set(op["responses"])
    assert list(op["responses"]["200"]["content"]) == ["application/geo+json"]
    for code in ("404", "409", "422"):  # the errors are the service's JSON error shape
        assert list(op["responses"][code]["content"]) == ["application/json"]
