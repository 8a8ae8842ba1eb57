"""The per-section table of a study as CSV (issue 18 item 13): `GET /studies/{id}/sections.csv`
has one row per line section with its id, its km+m range, the worst value over the runs of
every quantity `GET /quantities` lists for results, the worst level and the coverage note. The
test parses it and compares it with `GET /studies/{id}/sections` (the JSON), computing each
worst value from the JSON's runs itself."""

from __future__ import annotations

import csv
import io
import math

import pytest

from helpers import wait_for

pytestmark = pytest.mark.e2e  # the shared real `service`

LINE = {
    "id": "CSV-L",
    "name": "section table line",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "label": "firm, with a comma", "start_m": 0, "end_m": 60},
        {
            "id": "B",
            "label": "soft",
            "start_m": 60,
            "end_m": 120,
            "track": {"ballast": {"stiffness_N_per_m": 3e7}},
        },
    ],
}
RUNS = [
    {"vehicle": "manchester-coach", "speed_kmh": 60},
    {"vehicle": "manchester-coach", "speed_kmh": 100},
]


def _km(m: float) -> str:
    """km+m of a whole-metre chainage, written out here (not the service's formatter)."""
    whole = round(m)
    return f"{whole // 1000}+{whole % 1000:03d}"


def _worst(runs: list[dict], source: str, direction: str) -> float | None:
    vals = [r[source] for r in runs if r.get(source) is not None]
    if not vals:
        return None
    return max(vals) if direction == "above" else min(vals)


def test_sections_csv_is_the_json_table(service):
    c = service.client
    if c.get(f"/lines/{LINE['id']}").status_code == 404:
        assert c.post("/lines", json=LINE).status_code == 201
    r = c.post("/studies", json={"line_id": LINE["id"], "from_m": 0, "to_m": 120, "runs": RUNS})
    assert r.status_code == 202, r.text
    sid = r.json()["id"]
    wait_for(
        f"study {sid}",
        lambda: c.get(f"/studies/{sid}").json()["status"] in ("succeeded", "failed"),
        timeout=600,
    )
    assert c.get(f"/studies/{sid}").json()["status"] == "succeeded"
    items = c.get(f"/studies/{sid}/sections").json()["items"]
    quantities = [
        q for q in c.get("/quantities").json()["items"] if q.get("applies_to") == "response"
    ]
    assert len(quantities) >= 5 and len(items) == 2

    resp = c.get(f"/studies/{sid}/sections.csv")
    assert resp.status_code == 200, resp.text
    assert resp.headers["content-type"].startswith("text/csv")
    assert f"study-{sid}-sections.csv" in resp.headers.get("content-disposition", "")
    rows = list(csv.reader(io.StringIO(resp.text)))
    head = ["section_id", "label", "from", "to", "start_m", "end_m"]
    head += [q["name"] for q in quantities] + ["worst_level", "assessed", "coverage_note"]
    assert rows[0] == head
    body = [dict(zip(head, row, strict=True)) for row in rows[1:]]
    assert [b["section_id"] for b in body] == [i["section_id"] for i in items] == ["A", "B"]
    for item, row in zip(items, body, strict=True):
        assert row["label"] == item["label"]
        assert (row["from"], row["to"]) == (_km(item["start_m"]), _km(item["end_m"]))
        assert float(row["start_m"]) == item["start_m"] and float(row["end_m"]) == item["end_m"]
        assert len(item["runs"]) == 2
        for q in quantities:
            want = _worst(item["runs"], q["source"], q["direction"])
            assert item["values"][q["name"]] == want  # the JSON carries the same worst value
            if want is None:
                assert row[q["name"]] == ""
            else:
                assert math.isclose(float(row[q["name"]]), want, rel_tol=1e-12), q["name"]
        assert row["worst_level"] == (item["worst_level"] or "")
        assert row["assessed"] == ("true" if item["assessed"] else "false")
        assert row["coverage_note"] == item["coverage_note"]
        if item["assessed"]:
            assert item["coverage_note"] == "assessed"
        else:
            assert item["coverage_note"].startswith("not assessed")
    # the two runs differ, so a worst value is a real choice between them
    a = items[0]["runs"]
    assert a[0]["max_wheel_rail_force_kN"] != a[1]["max_wheel_rail_force_kN"]
    assert c.get("/studies/999999/sections.csv").status_code == 404
