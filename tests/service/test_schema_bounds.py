"""The served OpenAPI document is whole and bounded (issue 19 items 4 and 13): every ``$ref``
resolves, every integer a request can carry (path, query, body) has a maximum the database's
64-bit integer holds, and 2^63 sent where an id or a version goes is a 422 naming the field
(never a 500, never a plain-text body)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from fastapi.testclient import TestClient

from .conftest import QUICK

DB_INT_MAX = 2**63 - 1  # SQLite's INTEGER and PostgreSQL's BIGINT: signed 64 bit
DB_INT_MIN = -(2**63)
TOO_BIG = 2**63
OPERATIONS = ("get", "put", "post", "delete", "patch")


@pytest.fixture
def openapi(module_client) -> dict[str, Any]:
    client = module_client  # reads only
    r = client.get("/openapi.json", headers={}, follow_redirects=False)
    if r.status_code == 404:  # the client's base URL is /api/v1; the document is at the root
        r = client.get("http://testserver/openapi.json")
    assert r.status_code == 200, r.text
    return r.json()


def _ops(doc: dict) -> Iterator[tuple[str, str, dict]]:
    for path, item in doc["paths"].items():
        for method, op in item.items():
            if method in OPERATIONS:
                yield path, method, op


def _resolve(doc: dict, ref: str) -> Any:
    """The node a local JSON pointer (``#/components/schemas/X``) names; KeyError if none."""
    assert ref.startswith("#/"), ref
    node: Any = doc
    for part in ref[2:].split("/"):
        part = part.replace("~1", "/").replace("~0", "~")
        node = node[part]
    return node


def _all_refs(node: Any, where: str = "") -> Iterator[tuple[str, str]]:
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str):
            yield where, ref
        for k, v in node.items():
            yield from _all_refs(v, f"{where}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _all_refs(v, f"{where}/{i}")


def _integers(doc: dict, node: Any, where: str, seen: set[str]) -> Iterator[tuple[str, dict]]:
    """Every integer schema reachable from ``node`` (following ``$ref`` once per component)."""
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str) and ref not in seen:
            seen.add(ref)
            yield from _integers(doc, _resolve(doc, ref), ref.rsplit("/", 1)[-1], seen)
        if node.get("type") == "integer":
            yield where, node
        for k, v in node.items():
            if k in ("examples", "example", "default", "$ref"):
                continue
            yield from _integers(doc, v, f"{where}.{k}", seen)
    elif isinstance(node, list):
        for v in node:
            yield from _integers(doc, v, where, seen)


def test_every_ref_of_the_served_schema_resolves(openapi):
    refs = list(_all_refs(openapi))
    assert len(refs) > 50  # the walk sees the document's references
    broken = []
    for where, ref in refs:
        try:
            _resolve(openapi, ref)
        except (KeyError, AssertionError):
            broken.append(f"{where}: {ref}")
    assert not broken, broken


def test_the_recording_upload_documents_both_bodies(openapi):
    body = openapi["paths"]["/api/v1/lines/{line_id}/recordings"]["post"]["requestBody"]
    content = body["content"]
    assert set(content) == {"application/json", "multipart/form-data"}
    json_schema = content["application/json"]["schema"]
    if "$ref" in json_schema:
        json_schema = _resolve(openapi, json_schema["$ref"])
    assert {"chainage_m", "longitudinal_level_mm"} <= set(json_schema["required"])
    assert json_schema["properties"]["chainage_m"]["type"] == "array"
    form = content["multipart/form-data"]["schema"]
    assert form["required"] == ["file"] and form["properties"]["file"]["format"] == "binary"


def test_every_integer_a_request_carries_fits_the_database(openapi):
    unbounded = []
    n = 0
    for path, method, op in _ops(openapi):
        sources: list[tuple[str, Any]] = [
            (f"{method} {path} {p['in']} {p['name']}", p.get("schema", {}))
            for p in op.get("parameters", [])
        ]
        for media, content in op.get("requestBody", {}).get("content", {}).items():
            sources.append((f"{method} {path} body {media}", content.get("schema", {})))
        for label, schema in sources:
            for where, node in _integers(openapi, schema, label, set()):
                n += 1
                hi, lo = node.get("maximum"), node.get("minimum")
                if node.get("exclusiveMaximum") is not None:
                    hi = node["exclusiveMaximum"] - 1
                if node.get("exclusiveMinimum") is not None:
                    lo = node["exclusiveMinimum"] + 1
                if hi is None or hi > DB_INT_MAX or lo is None or lo < DB_INT_MIN:
                    unbounded.append(f"{where}: minimum {lo}, maximum {hi}")
    assert n > 20  # the walk reaches the ids, versions, page sizes and the scenario's counts
    assert not unbounded, "\n".join(sorted(set(unbounded)))


def _names_field(r, field: str) -> None:
    assert r.status_code == 422, r.text
    assert r.headers["content-type"].startswith("application/json"), r.headers
    detail = r.json()["detail"]
    hit = [d for d in detail if d["loc"] and d["loc"][-1] == field]
    assert hit, detail
    assert str(DB_INT_MAX) in hit[0]["msg"] or "less than or equal" in hit[0]["msg"], hit


@pytest.mark.parametrize("field", ["line_version", "recording_id"])
def test_2_to_the_63_in_a_study_body_is_a_422_naming_the_field(client, field):
    line = {
        "id": "LX",
        "name": "line X",
        "sections": [{"id": "A1", "start_m": 0, "end_m": 100}],
    }
    assert client.post("/lines", json=line).status_code == 201
    body: dict[str, Any] = {
        "line_id": "LX",
        "from_m": 0,
        "to_m": 100,
        "runs": [{"vehicle": "manchester-coach", "speed_kmh": 80}],
        field: TOO_BIG,
    }
    for route in ("/studies/estimate", "/studies"):
        _names_field(client.post(route, json=body), field)


def test_2_to_the_63_as_a_viewer_is_a_json_422(make_client):
    viewer = make_client(token="viewer")
    body = {
        "line_id": "LX",
        "line_version": TOO_BIG,
        "from_m": 0,
        "to_m": 100,
        "runs": [{"vehicle": "manchester-coach", "speed_kmh": 80}],
    }
    _names_field(viewer.post("/studies/estimate", json=body), "line_version")


@pytest.mark.parametrize(
    ("path", "field"),
    [
        (f"/jobs/{TOO_BIG}", "job_id"),
        (f"/recordings/{TOO_BIG}", "recording_id"),
        (f"/studies/{TOO_BIG}", "study_id"),
        (f"/lines/L1?version={TOO_BIG}", "version"),
        (f"/jobs?offset={TOO_BIG}", "offset"),
        (f"/alerts?job_id={TOO_BIG}", "job_id"),
    ],
)
def test_2_to_the_63_in_a_path_or_query_is_a_422_naming_it(module_client, path, field):
    _names_field(module_client.get(path), field)  # a GET: nothing written


@pytest.mark.parametrize(
    ("defect", "field"),
    [
        ({"type": "wheel_flat", "wheel": TOO_BIG, "length_m": 0.05}, "wheel"),
        ({"type": "voided_sleeper", "sleeper": TOO_BIG, "gap_mm": 1}, "sleeper"),
    ],
)
def test_2_to_the_63_in_a_scenario_is_a_422_naming_the_field(client, defect, field):
    r = client.post("/jobs", json={"scenario": {**QUICK, "defects": [defect]}})
    assert r.status_code == 422, r.text
    detail = r.json()["detail"]
    assert any(field in [str(p) for p in d["loc"]] for d in detail), detail


def test_an_unexpected_error_is_a_json_500(make_client):
    """A bug anywhere (here a route that raises) answers in the error shape, not plain text."""
    client = make_client()

    def broken() -> None:
        raise OverflowError("Python int too large to convert to SQLite INTEGER")

    client.app.add_api_route("/api/v1/broken-for-test", broken, methods=["GET"])
    server = TestClient(client.app, base_url=str(client.base_url), raise_server_exceptions=False)
    r = server.get("/broken-for-test", headers=dict(client.headers))
    assert r.status_code == 500
    assert r.headers["content-type"].startswith("application/json"), r.headers
    assert r.json()["detail"][0]["type"] == "internal_error"
