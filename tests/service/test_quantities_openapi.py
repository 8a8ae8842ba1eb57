"""The quantity registry (checks.QUANTITIES) and what is derived from it: the limit-set schema,
GET /api/v1/quantities, the default set on an installed database; and the typed OpenAPI
document (Scenario and result components, operationIds, where 400 / 413 are documented)."""

from __future__ import annotations

import re

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import select

from auth_helpers import bearer, make_token
from helpers import share_openapi
from trackvib.service.core.db import make_engine, make_sessionmaker, session_scope
from trackvib.service.core.migrate import upgrade
from trackvib.service.core.models import LimitSetRow
from trackvib.service.core.settings import Settings
from trackvib.service.jobs.schemas import ResultSection, ResultSummary
from trackvib.service.limits import checks
from trackvib.service.limits import defaults as limit_defaults
from trackvib.service.limits.schemas import LimitQuantities
from trackvib.service.main import BODYLESS_METHODS, create_app

OPERATIONS = ("get", "put", "post", "delete", "patch", "head", "options")


@pytest.fixture(scope="module")
def db_url(tmp_path_factory) -> str:
    url = f"sqlite:///{tmp_path_factory.mktemp('quantities') / 'q.db'}"
    upgrade(url)
    return url


@pytest.fixture(scope="module")
def client(db_url):
    app = create_app(Settings(database_url=db_url, workers=0, auto_migrate=False))
    share_openapi(app)
    headers = bearer(make_token(db_url, "admin", "admin"))
    with TestClient(app, headers=headers) as c:  # the lifespan runs: default limit set ensured
        yield c


@pytest.fixture(scope="module")
def openapi(client) -> dict:
    r = client.get("/openapi.json")
    assert r.status_code == 200
    return r.json()


def _ops(doc: dict):
    for path, item in doc["paths"].items():
        for method, op in item.items():
            if method in OPERATIONS:
                yield path, method, op


def _refs(node) -> set[str]:
    """Names of every component a JSON schema node refers to."""
    out: set[str] = set()
    if isinstance(node, dict):
        ref = node.get("$ref")
        if isinstance(ref, str):
            out.add(ref.rsplit("/", 1)[-1])
        for v in node.values():
            out |= _refs(v)
    elif isinstance(node, list):
        for v in node:
            out |= _refs(v)
    return out


# ---- the registry ------------------------------------------------------------------------


def test_quantities_route_serves_the_registry(client):
    r = client.get("/api/v1/quantities")
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["levels"] == list(checks.LEVELS)
    assert [i["name"] for i in body["items"]] == list(checks.QUANTITIES)
    for item in body["items"]:
        spec = checks.QUANTITIES[item["name"]]
        assert {"name", "label", "unit", "direction", "source", "modes"} <= set(item)
        assert (item["label"], item["unit"], item["direction"], item["source"]) == (
            spec.label,
            spec.unit,
            spec.direction,
            spec.source,
        )
        assert item["modes"] and set(item["modes"]) <= set(checks.MODES)
        assert item["direction"] in ("above", "below")
        assert item["applies_to"] == spec.applies_to in checks.APPLIES_TO
    geometry = {i["name"] for i in body["items"] if i["applies_to"] == "geometry"}
    assert geometry == {
        "longitudinal_level_d1_mm",
        "longitudinal_level_sd_mm",
        "profile_mco_62ft_mm",
    }


def test_limit_set_schema_and_defaults_follow_the_registry():
    assert list(LimitQuantities.model_fields) == list(checks.QUANTITIES)
    defaults = limit_defaults.load_default_limit_set()["quantities"]
    assert set(defaults) == set(checks.QUANTITIES)
    for name, rule in defaults.items():
        assert checks.rule_problems(name, rule) == [], name
    LimitQuantities.model_validate(defaults)  # the shipped set is a valid limit set
    section_fields = set(ResultSection.model_fields)
    summary_fields = set(ResultSummary.model_fields)
    for spec in checks.QUANTITIES.values():
        # response quantities are result keys; geometry ones are recording-quality keys
        in_result = spec.source in section_fields and spec.source in summary_fields
        assert in_result == (spec.applies_to == "response"), spec.name


def test_registry_rules_reject_a_mode_and_an_order_the_spec_forbids():
    assert checks.rule_problems("rail_deflection_mm", {"mode": "en14363"})
    assert checks.rule_problems("rail_deflection_mm", {"alert": 5, "intervention": 4})
    # "below" quantities go the other way
    assert not checks.rule_problems(
        "min_wheel_rail_force_kN", {"mode": "fraction_of_static", "alert": 0.6, "intervention": 0.4}
    )
    with pytest.raises(ValueError):
        checks.QuantitySpec("x_mm", "max_x_mm", "mm", "sideways", "x")
    with pytest.raises(ValueError):
        checks.QuantitySpec("x_mm", "max_x_mm", "mm", "above", "x", ("guessed",))


def test_default_set_gains_missing_quantities_and_keeps_edits(tmp_path):
    url = f"sqlite:///{tmp_path / 'old.db'}"
    upgrade(url)
    shipped = limit_defaults.load_default_limit_set()
    missing = "subgrade_pressure_kPa"
    edited = {**shipped["quantities"]["rail_deflection_mm"], "alert": 4.2, "note": "site rule"}
    old = {k: v for k, v in shipped["quantities"].items() if k != missing}
    old["rail_deflection_mm"] = edited
    old["ballast_pressure_kPa"] = {**old["ballast_pressure_kPa"], "enabled": False}
    engine = make_engine(url)
    factory = make_sessionmaker(engine)
    with session_scope(factory) as s:  # an installed database from before the quantity
        s.add(
            LimitSetRow(
                name="default",
                description="edited by the admin",
                sources=["admin"],
                quantities=old,
                is_default=True,
            )
        )
    with session_scope(factory) as s:
        limit_defaults.ensure_default_limit_set(s)
    with session_scope(factory) as s:
        row = s.scalar(select(LimitSetRow).where(LimitSetRow.is_default.is_(True)))
        assert row.quantities[missing] == shipped["quantities"][missing]
        assert row.quantities["rail_deflection_mm"] == edited
        assert row.quantities["ballast_pressure_kPa"]["enabled"] is False
        assert set(row.quantities) == set(shipped["quantities"])
        assert (row.description, row.sources) == ("edited by the admin", ["admin"])
        assert len(s.scalars(select(LimitSetRow)).all()) == 1
    with session_scope(factory) as s:  # a second start changes nothing
        again = limit_defaults.ensure_default_limit_set(s)
        assert again.quantities[missing] == shipped["quantities"][missing]
        assert again.quantities["rail_deflection_mm"]["alert"] == 4.2
    engine.dispose()


def test_merge_missing_never_overwrites():
    cur = {"a": {"alert": 1}, "b": {"alert": 2}}
    new = {"a": {"alert": 9}, "c": {"alert": 3}}
    assert limit_defaults.merge_missing(cur, new) == {
        "a": {"alert": 1},
        "b": {"alert": 2},
        "c": {"alert": 3},
    }


# ---- the OpenAPI document ----------------------------------------------------------------


def test_openapi_publishes_the_solver_scenario_with_its_defect_union(openapi):
    from trackvib.solver import Scenario

    comps = openapi["components"]["schemas"]
    assert "Scenario" in comps
    assert comps["JobCreate"]["properties"]["scenario"]["$ref"].endswith("/Scenario")
    body = openapi["paths"]["/api/v1/scenarios/validate"]["post"]["requestBody"]
    assert body["content"]["application/json"]["schema"]["$ref"].endswith("/Scenario")
    model_defects = Scenario.model_json_schema()["properties"]["defects"]
    published = comps["Scenario"]["properties"]["defects"]
    kinds = _refs(published)
    assert len(kinds) >= 2 and kinds == _refs(model_defects)
    for name in _refs(comps["Scenario"]):  # every referenced model is a component
        assert name in comps, name


def test_openapi_types_the_result_blocks(openapi):
    comps = openapi["components"]["schemas"]
    props = comps["ResultOut"]["properties"]
    assert props["summary"]["$ref"].endswith("/ResultSummary")
    assert props["sections"]["items"]["$ref"].endswith("/ResultSection")
    assert props["run"]["$ref"].endswith("/RunInfo")
    for name in ("ResultSummary", "ResultSection", "RunInfo"):
        assert comps[name].get("additionalProperties") is True, name  # the solver adds more
    for spec in checks.quantities_for("response").values():
        assert spec.source in comps["ResultSection"]["properties"]
    assert "warnings" in comps["RunInfo"]["properties"]


def test_operation_ids_are_short_unique_and_without_path_noise(openapi):
    ids = [op["operationId"] for _, _, op in _ops(openapi)]
    assert len(ids) == len(set(ids)), ids
    for path, _, op in _ops(openapi):
        oid = op["operationId"]
        assert re.fullmatch(r"[a-z]+(_[a-z]+)*", oid), oid
        assert "api" not in oid.split("_") and "v1" not in oid, oid
        params = {p["name"] for p in op.get("parameters", []) if p["in"] == "path"}
        assert not any(p in oid for p in params), (path, oid)
    expected = {"create_job", "list_jobs", "get_job", "list_alerts", "list_quantities"}
    assert expected <= set(ids)
    # short: a generated client's function and module name (tests/service/test_generated_client)
    assert max(map(len, ids)) <= 32, sorted(ids, key=len)[-3:]


def test_no_success_answer_claims_json_it_does_not_give(openapi):
    """A success answer documented as JSON has a schema; a CSV or HTML route documents only
    its own type (FastAPI adds an empty JSON one by default, which a generated client would
    try to parse: the sections CSV and the study report)."""
    claims = [
        (op["operationId"], code)
        for _, _, op in _ops(openapi)
        for code, answer in op["responses"].items()
        if code.startswith("2")
        and "application/json" in answer.get("content", {})
        and not answer["content"]["application/json"].get("schema")
    ]
    assert claims == []


def test_component_names_are_the_models_own(openapi):
    """Each component is named after its model, never FastAPI's module-qualified name for two
    models of one name (``trackvib__service__..._TrafficIn``): a client generator refuses
    such a pair as a duplicate and leaves out every operation using it."""
    names = list(openapi["components"]["schemas"])
    assert [n for n in names if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", n) or "__" in n] == []
    titles = [c.get("title") for c in openapi["components"]["schemas"].values()]
    twice = {t for t in titles if t is not None and titles.count(t) > 1}
    assert twice == set(), twice


def test_413_only_where_the_body_is_read_and_400_for_a_foreign_host_everywhere(openapi, client):
    bodyless = {m.lower() for m in BODYLESS_METHODS}
    seen_body = False
    for path, method, op in _ops(openapi):
        codes = set(op["responses"])
        assert "400" in codes, (method, path)  # the Host check answers every operation
        if method in bodyless:
            assert "413" not in codes, (method, path)
            assert "Content-Length" not in op["responses"]["400"]["description"], (method, path)
        else:
            seen_body = True
            assert {"400", "413"} <= codes, (method, path)
        has_input = bool(op.get("parameters") or op.get("requestBody"))
        assert ("422" in codes) == has_input, (method, path)
        if "422" in codes:
            schema = op["responses"]["422"]["content"]["application/json"]["schema"]
            assert schema["$ref"].endswith("/ErrorOut"), (method, path)
    assert seen_body
    # what is documented is what happens: a GET is never refused for its body's size
    big = b"x" * (client.app.state.settings.max_body_bytes + 1)
    assert client.request("GET", "/api/v1/quantities", content=big).status_code == 200
    assert client.post("/api/v1/scenarios/validate", content=big).status_code == 413
    r = client.post("/api/v1/limit-sets", content=b"{}", headers={"content-length": "x"})
    assert r.status_code == 400
    # and a GET with a Host the service does not serve gets the documented 400
    r = client.get("/api/v1/quantities", headers={"host": "evil.example"})
    assert r.status_code == 400 and r.json()["detail"][0]["type"] == "invalid_host"
