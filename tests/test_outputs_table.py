"""solver/outputs.py, the one table of the per-section outputs: a run reports exactly what it
lists (keys, envelopes, history channels, max or min), the threshold quantities name an output
of it and fail at import when that output has no envelope or unstated channel, and the service
serves it (GET /api/v1/outputs)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from auth_helpers import bearer, make_token
from helpers import share_openapi
from trackvib import simulate
from trackvib.service.core.migrate import upgrade
from trackvib.service.core.settings import Settings
from trackvib.service.limits import checks
from trackvib.service.main import create_app
from trackvib.solver import flatten_histories
from trackvib.solver.outputs import ENVELOPE_KEYS, OUTPUTS, SECTION_OUTPUTS, OutputSpec
from trackvib.study import stitch

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def coach() -> dict:
    return simulate(
        {
            "vehicle": "manchester-coach",
            "track": "zhai-2004",
            "track_length_m": 60.0,
            "speed_kmh": 50.0,
            "duration_s": 0.1,
            "monitored_points_m": [30.0, 35.5],
            "sections": [
                {"id": "A", "start_m": 0, "end_m": 30},
                {"id": "B", "start_m": 30, "end_m": 60},
            ],
        }
    ).to_dict()


def test_a_run_reports_every_output_of_the_table_and_no_other_envelope(coach):
    for sec in coach["sections"]:
        for key, o in SECTION_OUTPUTS.items():
            assert key in sec, key
            if o.at:
                assert o.at in sec, o.at
    for key, o in SECTION_OUTPUTS.items():
        assert (key in coach["summary"]) == o.summary, key
    assert set(coach["envelopes"]) == {"x_m", "section_id", *ENVELOPE_KEYS}
    channels = {name.split(".")[0] for name in flatten_histories(coach["histories"])}
    for o in OUTPUTS:
        assert o.channel is None or o.channel in channels, o.channel


def _rel(a: float, b: float) -> float:
    return 1e-6 * max(abs(a), abs(b), 1e-9)


def test_each_output_is_the_extreme_the_table_says_of_its_envelope_and_channel(coach):
    """A maximum is at least every envelope value over its section's sleepers (the solver's
    value is the true peak, which can lie between sleepers), a minimum at most; and the run's
    value bounds its history channel the same way (the channels are sampled: only bounded)."""
    env = coach["envelopes"]
    flat = flatten_histories(coach["histories"])
    for o in OUTPUTS:
        if o.key is None:
            continue
        sign = 1.0 if o.extreme == "max" else -1.0
        if o.envelope:
            for sec in coach["sections"]:
                col = [
                    v
                    for x, v in zip(env["x_m"], env[o.envelope], strict=True)
                    if sec["start_m"] <= x < sec["end_m"] and v is not None
                ]
                if col and sec[o.key] is not None:
                    worst = max(sign * v for v in col)
                    assert sign * sec[o.key] >= worst - _rel(sec[o.key], worst), (o.key, sec["id"])
        if o.channel and o.summary:
            series = [v for k, vals in flat.items() if k.split(".")[0] == o.channel for v in vals]
            worst = max(sign * v for v in series if v is not None and math.isfinite(v))
            value = coach["summary"][o.key]
            assert sign * value >= worst - _rel(value, worst), o.key


def test_stitch_takes_the_table_s_maxima_minima_and_envelopes():
    assert set(stitch.SECTION_MAXIMA) | set(stitch.SECTION_MINIMA) == set(SECTION_OUTPUTS)
    minima = {k for k, o in SECTION_OUTPUTS.items() if o.extreme == "min"}
    assert set(stitch.SECTION_MINIMA) == minima
    assert stitch.SECTION_MAXIMA["max_wheel_rail_force_kN"] == "max_wheel_rail_force_at_m"
    assert stitch.ENVELOPE_QUANTITIES == ENVELOPE_KEYS


def test_every_response_quantity_takes_envelope_and_channel_from_its_output():
    for q in checks.quantities_for("response").values():
        out = SECTION_OUTPUTS[q.source]
        got = (q.envelope, q.at, q.channel, q.unit)
        assert got == (out.envelope, out.at, out.channel, out.unit), q.name
    # the key that the issue found missing: the peak force's limits are drawn on its envelope
    assert checks.QUANTITIES["wheel_rail_force_kN"].envelope == "wheel_rail_force_max_kN"


def test_a_quantity_whose_output_lacks_an_envelope_or_its_channel_fails_at_import():
    # the largest static wheel load is an output with no envelope: no limit line could be drawn
    with pytest.raises(ValueError, match="no envelope"):
        checks.QuantitySpec("static_kN", "max_static_wheel_load_kN", "kN", "above", "static")
    # a channel neither given nor said to be absent
    with pytest.raises(ValueError, match="no_channel"):
        checks.QuantitySpec("p_kPa", "max_ballast_pressure_kPa", "kPa", "above", "p")
    with pytest.raises(ValueError, match="no_channel"):
        checks.QuantitySpec("r_mm", "max_rail_deflection_mm", "mm", "above", "r", no_channel=True)
    with pytest.raises(ValueError, match="no output"):
        checks.QuantitySpec("x_mm", "max_x_mm", "mm", "above", "x")
    with pytest.raises(ValueError, match="unit"):
        checks.QuantitySpec("r_m", "max_rail_deflection_mm", "m", "above", "r")
    with pytest.raises(ValueError, match="direction"):
        checks.QuantitySpec("r_mm", "max_rail_deflection_mm", "mm", "below", "r")
    # a geometry quantity reads a recording's quality, not a solver output
    checks.QuantitySpec("g_mm", "max_sd_mm", "mm", "above", "g", applies_to="geometry")


def test_the_table_refuses_a_key_that_contradicts_its_extreme():
    with pytest.raises(ValueError, match="starts with min_"):
        OutputSpec("max_x_kN", "kN", "x_kN", "min", "x", None)
    with pytest.raises(ValueError, match="extreme"):
        OutputSpec("max_x_kN", "kN", "x_kN", "peak", "x", None)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    url = f"sqlite:///{tmp_path_factory.mktemp('outputs') / 'o.db'}"
    upgrade(url)
    app = create_app(Settings(database_url=url, workers=0, auto_migrate=False))
    share_openapi(app)
    with TestClient(app, headers=bearer(make_token(url, "viewer", "viewer"))) as c:
        yield c


def test_served_outputs_equal_the_table(client):
    r = client.get("/api/v1/outputs")
    assert r.status_code == 200, r.text
    items = r.json()["items"]
    assert len(items) == len(OUTPUTS)
    for item, o in zip(items, OUTPUTS, strict=True):
        assert item == {
            "key": o.key,
            "unit": o.unit,
            "envelope": o.envelope,
            "extreme": o.extreme,
            "label": o.label,
            "channel": o.channel,
            "at": o.at,
            "summary": o.summary,
        }
    served = {q["name"]: q for q in client.get("/api/v1/quantities").json()["items"]}
    assert served["wheel_rail_force_kN"]["envelope"] == "wheel_rail_force_max_kN"
    assert served["wheel_rail_force_kN"]["channel"] == "wheel_rail_force_kN"
    assert served["ballast_pressure_kPa"]["channel"] is None


def test_the_result_section_model_lists_every_output(client):
    doc = client.get("/openapi.json").json()
    props = doc["components"]["schemas"]["ResultSection"]["properties"]
    for key, o in SECTION_OUTPUTS.items():
        assert key in props, key
        assert o.unit in props[key]["description"], key
    summary = doc["components"]["schemas"]["ResultSummary"]["properties"]
    assert {k for k, o in SECTION_OUTPUTS.items() if o.summary} <= set(summary)
    assert "max_static_wheel_load_kN" not in summary


def test_the_dashboard_s_fixtures_are_the_served_lists(client):
    """frontend/tests/outputs.test.mjs reads these files as GET /outputs and GET /quantities."""
    fixtures = REPO / "frontend" / "tests" / "fixtures"
    for name, path in (("outputs", "/api/v1/outputs"), ("quantities", "/api/v1/quantities")):
        served = client.get(path).json()
        assert json.loads((fixtures / f"{name}.json").read_text()) == served, name


# the dashboard modules that typed the output keys (issue 20); they read GET /outputs now
JS_READING_THE_TABLE = (
    "frontend/js/components/lines/sectionPanel.js",
    "frontend/js/ui.js",
    "frontend/js/components/result/envelopes.js",
)


def test_the_dashboard_types_no_output_key():
    names = {n for o in OUTPUTS for n in (o.key, o.envelope, o.channel, o.at) if n}
    assert "rail_deflection_min_mm" in names and "max_rail_deflection_at_m" in names
    for rel in JS_READING_THE_TABLE:
        text = (REPO / rel).read_text()
        typed = sorted(n for n in names if re.search(rf"(?<![\w]){re.escape(n)}(?![\w])", text))
        assert not typed, f"{rel} types {typed}: read them from GET /api/v1/outputs"
