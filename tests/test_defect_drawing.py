"""What the result page draws of each defect is served in ``inputs.defects[i].drawing`` and
comes from the defect's own module: the sampled profile equals the defect's formula, and a new
type registered in the registry alone is drawn with no other change."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from trackvib.solver.mesh import sleeper_positions
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import load_scenario
from trackvib.solver.simulate import build_excitation

BACKEND = Path(__file__).resolve().parents[1] / "backend"
BASE = {"vehicle": "manchester-coach", "speed_kmh": 60, "duration_s": 0.5}


def _drawn(defects: list[dict]) -> tuple[list[dict], object]:
    res = resolve(load_scenario({**BASE, "defects": defects}))
    return build_excitation(res).inputs["defects"], res


@pytest.mark.parametrize("shape", ["cosine", "v"])
def test_rail_dip_profile_is_the_dip_formula(shape):
    dip = {"type": "rail_dip", "position_m": 20.0, "length_m": 1.2, "depth_mm": 2.5, "shape": shape}
    (reported,) = _drawn([dip])[0]
    # the existing keys stay, the drawing is added
    assert {k: reported[k] for k in dip} == dip
    d = reported["drawing"]
    assert d["label"] == "Rail dip"
    assert (d["start_m"], d["end_m"]) == pytest.approx((19.4, 20.6))
    p = d["profile"]
    assert p["unit"] == "mm" and p["quantity"] == "rail-top dip"
    x = np.array(p["chainage_m"])
    assert x.size > 20 and x.min() == pytest.approx(19.4) and x.max() == pytest.approx(20.6)
    u = np.abs(x - 20.0) / 0.6  # 0 at the centre, 1 at the ends
    expected = 2.5 * 0.5 * (1 + np.cos(math.pi * u)) if shape == "cosine" else 2.5 * (1 - u)
    expected = np.where(u < 1, expected, 0.0)
    assert np.array(p["value"]) == pytest.approx(expected, abs=1e-5)
    assert max(p["value"]) == pytest.approx(2.5, rel=1e-3)
    assert d["markers"] is None
    assert d["summary"] == f"position 20 m, length 1.2 m, depth 2.5 mm, shape {shape}"


def test_point_defects_are_markers_where_they_act():
    flat = {"type": "wheel_flat", "wheel": 2, "length_mm": 60, "first_impact_m": 1.0}
    void = {"type": "voided_sleeper", "sleeper": 30, "gap_mm": 2.0}
    reported, res = _drawn([flat, void])
    by_type = {r["type"]: r["drawing"] for r in reported}
    radius = float(res.vehicle.wheel_radius_m[1])
    first = float(res.wheel_positions_m()[0, 1]) + 1.0
    end = res.scenario.track_start_m + res.scenario.track_length_m
    n = math.floor((end - first) / (2 * math.pi * radius)) + 1
    m = by_type["wheel_flat"]["markers"]
    expected = [first + k * 2 * math.pi * radius for k in range(n)]
    assert m["chainage_m"] == pytest.approx(expected, abs=1e-4)
    assert m["unit"] == "mm" and by_type["wheel_flat"]["profile"] is None
    assert m["value"] == pytest.approx([(0.06**2 / (16 * radius)) * 1e3] * n, rel=1e-9)
    sleepers = sleeper_positions(res.scenario.track_length_m, list(res.regions))
    v = by_type["voided_sleeper"]
    assert v["markers"]["chainage_m"] == [pytest.approx(sleepers[29])]
    assert v["markers"]["value"] == [2.0]
    assert v["start_m"] == v["end_m"] == pytest.approx(sleepers[29])


def test_stretch_defects_carry_their_extent_and_profile():
    soft = {"type": "soft_spot", "start_m": 40.0, "end_m": 45.0, "stiffness_factor": 0.4}
    corr = {
        "type": "corrugation",
        "start_m": 10.0,
        "end_m": 12.0,
        "wavelength_m": 0.05,
        "amplitude_mm": 0.08,
    }
    reported, res = _drawn([soft, corr])
    by_type = {r["type"]: r["drawing"] for r in reported}
    s = by_type["soft_spot"]
    assert (s["start_m"], s["end_m"]) == (40.0, 45.0)
    sleepers = sleeper_positions(res.scenario.track_length_m, list(res.regions))
    inside = sleepers[(sleepers >= 40.0) & (sleepers <= 45.0)]
    assert s["profile"]["chainage_m"] == pytest.approx(inside.tolist())
    expected = [0.4 if x < 45.0 else 1.0 for x in inside]
    assert s["profile"]["value"] == pytest.approx(expected)
    c = by_type["corrugation"]
    assert (c["start_m"], c["end_m"]) == (10.0, 12.0)
    z = np.array(c["profile"]["value"])
    assert c["profile"]["unit"] == "mm" and np.abs(z).max() <= 0.08 * 2 + 1e-9
    assert np.ptp(z) > 0.08  # the waves are there, not a flat line


THROWAWAY = '''"""A throwaway defect type for a test: a parabolic bump of the rail surface."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..fields import Positive, Strict
from .base import DefectKind


class TestBump(Strict):
    """A parabolic bump of the rail surface (a test type)."""

    type: Literal["test_bump"]
    position_m: float = Field(description="centre, m")
    length_m: Positive = Field(description="total length, m")
    height_mm: Positive = Field(description="height at the centre, mm")


def _profile(d, x):
    u = (np.asarray(x, dtype=float) - d.position_m) / (d.length_m / 2)
    return np.where(np.abs(u) < 1, -d.height_mm / 1e3 * (1 - u**2), 0.0)


def _extent(report):
    half = report["length_m"] / 2
    return report["position_m"] - half, report["position_m"] + half


KIND = DefectKind(
    model=TestBump,
    label="Test bump",
    check=lambda d, ctx, loc, errors: None,
    rail_profile=_profile,
    rail_grid_step_m=lambda d: d.length_m / 50,
    extent_m=_extent,
)
'''

SCRIPT = """
import json, sys
from trackvib.solver import defects
from trackvib.solver.resolve import resolve
from trackvib.solver.scenario import load_scenario
from trackvib.solver.simulate import build_excitation
scenario = json.loads(sys.argv[1])
exc = build_excitation(resolve(load_scenario(scenario)))
import trackvib
print(json.dumps({"package": trackvib.__file__, "types": [k["type"] for k in defects.describe()],
                  "defects": exc.inputs["defects"]}))
"""


def test_a_new_type_registered_in_the_registry_alone_is_drawn(tmp_path):
    """The package copied, one module added to solver/defects/ and one line to ``KINDS``:
    nothing else changes, and the type is drawn in ``inputs.defects``."""
    pkg = tmp_path / "trackvib"
    shutil.copytree(BACKEND / "trackvib", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "solver" / "defects" / "test_bumps.py").write_text(THROWAWAY)
    init = pkg / "solver" / "defects" / "__init__.py"
    text = init.read_text()
    assert "    stiffness_transitions.KIND,\n)" in text
    last = "    stiffness_transitions"
    text = text.replace(f"{last},\n", f"{last},\n    test_bumps,\n")
    text = text.replace(f"{last}.KIND,\n)", f"{last}.KIND,\n    test_bumps.KIND,\n)")
    init.write_text(text)
    bump = {"type": "test_bump", "position_m": 25.0, "length_m": 2.0, "height_mm": 1.5}
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps({**BASE, "defects": [bump]})],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=300,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    answer = json.loads(out.stdout)
    assert Path(answer["package"]).is_relative_to(tmp_path)  # the copy, not the checkout
    assert answer["types"][-1] == "test_bump"
    (reported,) = answer["defects"]
    assert {k: reported[k] for k in bump} == bump
    d = reported["drawing"]
    assert d["label"] == "Test bump"
    assert (d["start_m"], d["end_m"]) == (24.0, 26.0)
    assert d["summary"] == "position 25 m, length 2 m, height 1.5 mm"
    x = np.array(d["profile"]["chainage_m"])
    u = (x - 25.0) / 1.0
    expected = np.where(np.abs(u) < 1, -1.5 * (1 - u**2), 0.0)
    assert np.array(d["profile"]["value"]) == pytest.approx(expected, abs=1e-5)
    assert min(d["profile"]["value"]) == pytest.approx(-1.5, rel=1e-3)


FRONTEND = Path(__file__).resolve().parents[1] / "frontend" / "js"
DRAWING_JS = [
    FRONTEND / "components" / "result" / "trackInputs.js",
    FRONTEND / "state" / "defectDrawing.js",
]


def test_the_page_names_no_defect_type():
    """The track plot draws defects from the served drawing: no type tag, no label, no formula."""
    from trackvib.solver import defects as registry

    for path in DRAWING_JS:
        text = path.read_text().lower()
        for kind in registry.KINDS:
            for name in (kind.type, kind.type.replace("_", " "), kind.label.lower()):
                assert name not in text, f"{path.name} names the defect type {name!r}"
        assert "math.cos" not in text and "math.pi" not in text, path.name


NODE_SCRIPT = """
import { readFileSync } from 'node:fs';
import { defectTraces } from %s;
const defects = JSON.parse(readFileSync(process.argv[2], 'utf8'));
console.log(JSON.stringify(defectTraces(defects)));
"""


def test_served_drawings_become_the_page_traces(tmp_path):
    """The solver's real inputs.defects through the page's drawing function: one trace per
    served profile and per served set of markers, with the served points."""
    node = shutil.which("node")
    assert node, "node is needed to run the page's drawing function"
    served, _ = _drawn(
        [
            {"type": "rail_dip", "position_m": 20.0, "length_m": 1.0, "depth_mm": 2.0},
            {"type": "wheel_flat", "wheel": 1, "length_mm": 50},
            {"type": "voided_sleeper", "sleeper": 10, "gap_mm": 1.0},
            {"type": "soft_spot", "start_m": 40.0, "end_m": 44.0},
        ]
    )
    data = tmp_path / "defects.json"
    data.write_text(json.dumps(served))
    script = tmp_path / "draw.mjs"
    script.write_text(NODE_SCRIPT % json.dumps((FRONTEND / "state" / "defectDrawing.js").as_uri()))
    out = subprocess.run(
        [node, str(script), str(data)], capture_output=True, text=True, timeout=120, check=False
    )
    assert out.returncode == 0, out.stderr
    drawn = json.loads(out.stdout)
    expected = []
    for d in served:
        for part in ("profile", "markers"):
            if d["drawing"][part] is not None:
                expected.append((d["drawing"][part]["chainage_m"], d["drawing"][part]["value"]))
    assert len(expected) == 4
    assert [(t["x"], t["y"]) for t in drawn["traces"]] == expected
    labels = [d["drawing"]["label"].lower() for d in served]
    names = [t["name"] for t in drawn["traces"]]
    assert all(
        n.startswith(f"{lab} {i + 1}") for i, (n, lab) in enumerate(zip(names, labels, strict=True))
    )
    assert [i["text"] for i in drawn["items"]] == [d["drawing"]["summary"] for d in served]
