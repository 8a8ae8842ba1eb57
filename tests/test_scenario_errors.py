"""Invalid scenarios are rejected with the field and the reason; the CLI's exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from trackvib import ScenarioError, check_scenario

BASE = {
    "vehicle": "manchester-coach",
    "track": "zhai-2004",
    "track_length_m": 120.0,
    "speed_kmh": 100.0,
    "duration_s": 1.0,
}


def _errors(scenario: dict) -> list[dict]:
    with pytest.raises(ScenarioError) as info:
        check_scenario(scenario)
    return info.value.errors


@pytest.mark.parametrize(
    ("change", "loc", "words"),
    [
        ({"speed_mph": 3}, ["speed_mph"], "not permitted"),
        (
            {"vehicle": {"type": "consist", "cars": ["cc2600", "nope"]}},
            ["vehicle", "cars"],
            "car 1: unknown vehicle preset 'nope'",
        ),
        (
            {"track": {"preset": "zhai-2004", "ballast": {"stifness_N_per_m": 1}}},
            ["track", "ballast", "stifness_N_per_m"],
            "not permitted",
        ),
        (
            {"vehicle": {"preset": "cc2600", "car_body": {"mass_kg": -5}}},
            ["vehicle", "car_body", "mass_kg"],
            "greater than 0",
        ),
        (
            {"track": {"preset": "zhai-2004", "sleeper": {"mass_kg": -1}}},
            ["track", "sleeper", "mass_kg"],
            "greater than 0",
        ),
        (
            {"sections": [{"id": "A", "start_m": 100, "end_m": 130}]},
            ["sections", 0, "end_m"],
            "outside the track",
        ),
        (
            {
                "sections": [
                    {"id": "A", "start_m": 0, "end_m": 60},
                    {"id": "B", "start_m": 50, "end_m": 100},
                ]
            },
            ["sections", 1, "start_m"],
            "overlaps",
        ),
        ({"sections": [{"id": "A", "start_m": 50, "end_m": 40}]}, ["sections", 0], "greater"),
        ({"time_step_s": 0.005}, ["time_step_s"], "cannot resolve"),
        ({"track_length_m": 20.0}, ["vehicle"], "longer than the track"),
        ({"duration_s": 10.0}, ["duration_s"], "does not fit"),
        ({"vehicle": "tgv"}, ["vehicle", "preset"], "unknown vehicle preset"),
        ({"track": "slab"}, ["track", "preset"], "unknown track preset"),
        ({"speed_kmh": None}, ["speed_kmh"], "exactly one"),
        (
            {"vehicle": {"type": "moving_load", "loads_kN": [100, -1]}},
            ["vehicle", "loads_kN", 1],
            "greater than 0",
        ),
        (
            {"vehicle": {"type": "moving_load", "loads_kN": [100, 100], "offsets_m": [0]}},
            ["vehicle"],
            "one entry per load",
        ),
        (
            {
                "vehicle": {
                    "type": "single_wheel",
                    "mass_kg": 900,
                    "static_load_kN": 1,
                    "wheel_radius_m": 0.46,
                }
            },
            ["vehicle", "static_load_kN"],
            "own weight",
        ),
        ({"start_position_m": 5.0}, ["start_position_m"], "behind the start"),
        ({"monitored_points_m": [500.0]}, ["monitored_points_m", 0], "outside the track"),
        (
            {"duration_s": 100.0, "time_step_s": 1e-5, "track_length_m": 4000.0},
            ["time_step_s"],
            "more than the 1,000,000",
        ),
    ],
)
def test_invalid_scenario_names_field_and_reason(change, loc, words):
    scenario = {**BASE, **change}
    scenario = {k: v for k, v in scenario.items() if v is not None}
    errors = _errors(scenario)
    assert any(e["loc"] == loc and words in e["msg"] for e in errors), errors


def test_valid_scenario_is_accepted_and_normalised():
    s = check_scenario(BASE)
    assert s.track.preset == "zhai-2004"
    assert s.vehicle.preset == "manchester-coach"
    assert s.initial_state == "static_equilibrium"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trackvib.cli", *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow  # a CLI subprocess
def test_cli_invalid_scenario_exits_2_with_reasons(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({**BASE, "duration_s": -1, "speed_mph": 1}))
    proc = _cli("simulate", str(path))
    assert proc.returncode == 2
    assert "duration_s" in proc.stderr and "speed_mph" in proc.stderr
    assert proc.stdout == ""


@pytest.mark.slow  # a CLI subprocess
def test_cli_not_json_exits_2(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{not json")
    proc = _cli("simulate", str(path))
    assert proc.returncode == 2
    assert "not valid JSON" in proc.stderr


@pytest.mark.slow
def test_cli_solver_failure_exits_1(tmp_path):
    """A Newton iteration cap too small for a wheel landing after a deep dip fails the run,
    and the message says when and where."""
    scenario = {
        "vehicle": {
            "type": "single_wheel",
            "mass_kg": 500,
            "static_load_kN": 20,
            "wheel_radius_m": 0.46,
        },
        "track": "zhai-2004",
        "track_length_m": 40.0,
        "speed_kmh": 120.0,
        "duration_s": 0.3,
        "time_step_s": 1e-4,
        "start_position_m": 20.0,
        "defects": [
            {"type": "rail_dip", "position_m": 25.0, "length_m": 0.6, "depth_mm": 4.0, "shape": "v"}
        ],
        "solver": {"max_newton_iterations": 2},
    }
    path = tmp_path / "fails.json"
    path.write_text(json.dumps(scenario))
    proc = _cli("simulate", str(path))
    assert proc.returncode == 1
    assert "did not converge" in proc.stderr
    assert "t = " in proc.stderr and "leading wheel at x = " in proc.stderr
    assert proc.stdout == ""


@pytest.mark.slow
def test_cli_simulate_writes_result_file(tmp_path):
    scenario = {
        "vehicle": {"type": "moving_load", "loads_kN": [100]},
        "track": "zhai-2004",
        "track_length_m": 30.0,
        "speed_kmh": 50.0,
        "duration_s": 0.05,
        "time_step_s": 2.5e-4,
    }
    path = tmp_path / "s.json"
    path.write_text(json.dumps(scenario))
    out = tmp_path / "r.json"
    proc = _cli("simulate", str(path), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    result = json.loads(out.read_text())
    assert set(result) >= {"summary", "sections", "envelopes", "histories", "run", "inputs"}
    assert result["summary"]["static_wheel_loads_kN"] == [100.0]
    proc = _cli("simulate", str(path))  # to standard output
    assert proc.returncode == 0
    assert json.loads(proc.stdout)["run"]["steps"] == 200


@pytest.mark.slow  # a CLI subprocess
def test_cli_presets_lists_parameters():
    proc = _cli("presets")
    assert proc.returncode == 0
    data = json.loads(proc.stdout)
    assert set(data["vehicles"]) == {"cc2600", "manchester-coach"}
    assert set(data["tracks"]) == {"seed-ballasted", "zhai-2004", "uic60-b90"}
    assert data["tracks"]["zhai-2004"]["parameters"]["pad"]["stiffness_N_per_m"] == 6.5e7
