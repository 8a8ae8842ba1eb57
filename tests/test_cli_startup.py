"""The command line imports only what a command needs; `trackvib warmup` fills numba's cache."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

BACKEND = Path(__file__).resolve().parents[1] / "backend"
SMALL = {
    "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
    "track": "zhai-2004",
    "track_length_m": 30,
    "speed_kmh": 50,
    "duration_s": 0.05,
    "time_step_s": 2e-4,
}

pytestmark = pytest.mark.slow  # every test runs the CLI or Python in a subprocess


def _python(code: str, *args: str) -> str:
    path = os.pathsep.join([str(BACKEND), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "PYTHONPATH": path}
    proc = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()[-1]


def test_parser_does_not_import_the_solver_or_the_service():
    out = _python(
        "import sys, json; from trackvib.cli import build_parser; build_parser(); "
        "print(json.dumps([m for m in ('trackvib.solver', 'numba', 'scipy', 'fastapi', "
        "'sqlalchemy') if m in sys.modules]))"
    )
    assert json.loads(out) == []


def test_simulate_does_not_import_the_service_stack(tmp_path):
    path = tmp_path / "s.json"
    path.write_text(json.dumps(SMALL))
    out = _python(
        "import sys, json; from trackvib.cli import main; "
        "code = main(['simulate', sys.argv[1], '--out', sys.argv[2]]); "
        "print(json.dumps([code, [m for m in ('fastapi', 'sqlalchemy', 'plotly', 'uvicorn', "
        "'trackvib.service.main') if m in sys.modules]]))",
        str(path),
        str(tmp_path / "r.json"),
    )
    assert json.loads(out) == [0, []]
    assert json.loads((tmp_path / "r.json").read_text())["run"]["steps"] == 250


def test_warmup_command_runs_the_kernels():
    out = _python("from trackvib.cli import main; raise SystemExit(main(['warmup']))")
    assert "numba kernels" in out
