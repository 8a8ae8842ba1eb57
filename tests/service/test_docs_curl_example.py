"""The "A job with curl" example of README.md and docs/service.md, run as written (issue 19
item 14): each curl command of the block is replayed against a real service (its method, path,
query and body taken from the text; the ids 1 of the job and of the alert mapped to the ones
the service gave), and the paragraph under it is checked against what the run gives: the track
modelled, the step, the duration (computed here from the README's run-in and run-out), both
sections assessed, the S2 figures, and two ``intervention`` alerts on S2 (level found here from
the installed default limits) and none on S1."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from importlib import resources
from typing import Any
from urllib.parse import parse_qsl, urlsplit

import pytest

from .conftest import REPO

pytestmark = pytest.mark.e2e  # the session server

DOCS = ("README.md", "docs/service.md")
LEVELS = ("alert", "intervention", "immediate_action")  # lowest first, as the docs name them
RUN_IN_M, RUN_OUT_M = 10.0, 5.0  # README "How long a track": the load starts 10 m in, ends 5 m on


def _example(doc: str) -> tuple[str, str]:
    """The ```sh block under the "A job with curl" heading and the paragraph after it."""
    text = (REPO / doc).read_text()
    m = re.search(r"^#+ A job with curl\n(.*?)^```sh\n(.*?)^```\n\n(.*?)\n\n", text, re.M | re.S)
    assert m, f"{doc}: no 'A job with curl' example"
    return m.group(2), m.group(3)


def _commands(block: str) -> list[dict[str, Any]]:
    """The block's curl commands as {method, path, query, body}, parsed as a shell would."""
    words = shlex.split(block.replace("\\\n", " "), comments=True)
    out: list[dict[str, Any]] = []
    for word in words:
        if word == "curl":
            out.append({"method": "GET", "body": None})
        elif out and out[-1].get("flag"):
            flag = out[-1].pop("flag")
            if flag == "-X":
                out[-1]["method"] = word
            elif flag == "-d":
                out[-1]["body"] = json.loads(word)
        elif out and word in ("-X", "-d", "-H"):
            out[-1]["flag"] = word
        elif out and word.startswith("http"):
            url = urlsplit(word)
            assert url.path.startswith("/api/v1/"), word
            out[-1]["path"] = url.path.removeprefix("/api/v1")
            out[-1]["query"] = dict(parse_qsl(url.query))
    assert all("path" in c and "flag" not in c for c in out), out
    return out


def _figure(pattern: str, text: str) -> float:
    m = re.search(pattern, text.replace("\n", " "))
    assert m, f"{pattern!r} not in {text!r}"
    return float(m.group(1))


def _level(value: float, limits: dict[str, float]) -> str | None:
    """The highest level whose limit ``value`` reaches (limits from above), written out here."""
    reached = [lvl for lvl in LEVELS if value >= limits[lvl]]
    return reached[-1] if reached else None


@pytest.mark.parametrize("doc", DOCS)
def test_the_curl_example_does_what_its_text_says(service, doc):
    block, claim = _example(doc)
    commands = _commands(block)
    assert [c["method"] for c in commands] == ["POST", "GET", "GET", "GET", "POST", "POST"]
    c = service.client
    submit = commands[0]
    assert submit["path"] == "/jobs"
    r = c.post("/jobs", json=submit["body"])
    assert r.status_code == 202, r.text  # "-> 202 {"id": 1, "status": "queued", ...}"
    assert r.json()["status"] == "queued"
    job_id = r.json()["id"]
    assert service.wait_done(job_id, timeout=900)["status"] == "succeeded"

    def call(cmd: dict[str, Any], alert_id: int | None = None):
        path = cmd["path"].replace("/jobs/1", f"/jobs/{job_id}")
        if alert_id is not None:
            path = path.replace("/alerts/1/", f"/alerts/{alert_id}/")
        r = c.request(cmd["method"], path, params=cmd["query"], json=cmd["body"])
        assert r.status_code == 200, (cmd, r.text)
        return r.json()

    assert call(commands[1])["id"] == job_id
    result = call(commands[2])
    sections = {s["id"]: s for s in result["sections"]}
    assert set(sections) == {"S1", "S2"}
    spec = submit["body"]["scenario"]

    # "models the track from -20 m to 45 m, picks a 2.5e-4 s step and runs until the load is
    # 5 m past S2 (3.24 s), so both sections are assessed"
    start = _figure(r"track from (-?[\d.]+) m to", claim)
    end = _figure(r"track from -?[\d.]+ m to (-?[\d.]+) m", claim)
    inputs, run = result["inputs"], result["run"]
    assert inputs["track_start_m"] == pytest.approx(start)
    assert inputs["track_start_m"] + inputs["track_length_m"] == pytest.approx(end)
    assert run["time_step_s"] == pytest.approx(_figure(r"picks a ([\d.e-]+) s step", claim))
    speed_m_per_s = spec["speed_kmh"] / 3.6
    s2_end = max(s["end_m"] for s in spec["sections"])
    travel_m = (s2_end + RUN_OUT_M) - (start + RUN_IN_M)
    duration = _figure(r"5 m past S2 \(([\d.]+) s\)", claim)
    assert run["duration_s"] == pytest.approx(travel_m / speed_m_per_s, abs=0.01)
    assert run["duration_s"] == pytest.approx(duration, abs=0.005)
    assert sections["S1"]["assessed"] and sections["S2"]["assessed"]

    # "about 7.0 mm of rail deflection and 6.7 mm of sleeper displacement"
    rail = _figure(r"about ([\d.]+) mm of rail deflection", claim)
    sleeper = _figure(r"and ([\d.]+) mm\s+of sleeper displacement", claim)
    assert sections["S2"]["max_rail_deflection_mm"] == pytest.approx(rail, abs=0.05)
    assert sections["S2"]["max_sleeper_displacement_mm"] == pytest.approx(sleeper, abs=0.05)

    # "two `intervention` alerts on S2 (default limits 5.0 / 6.4 / 8.0 mm), and none on S1"
    installed = json.loads(
        resources.files("trackvib").joinpath("data/default_limits.json").read_text("utf-8")
    )["quantities"]
    m = re.search(r"default limits ([\d.]+) / ([\d.]+) / ([\d.]+) mm", claim.replace("\n", " "))
    assert m, claim
    said = dict(zip(LEVELS, map(float, m.groups()), strict=True))
    expected = {}
    for quantity, key in (
        ("rail_deflection_mm", "max_rail_deflection_mm"),
        ("sleeper_displacement_mm", "max_sleeper_displacement_mm"),
    ):
        limits = {lvl: installed[quantity][lvl] for lvl in said}
        assert limits == said, quantity
        for sid, section in sections.items():
            level = _level(section[key], limits)
            if level:
                expected[(sid, quantity)] = level
    assert expected == {
        ("S2", "rail_deflection_mm"): "intervention",
        ("S2", "sleeper_displacement_mm"): "intervention",
    }
    n_alerts = {"two": 2, "one": 1, "three": 3}[
        re.search(r"(\w+) `intervention` alerts? on S2", claim).group(1)
    ]
    mine = [a for a in call(commands[3])["items"] if a["job_id"] == job_id]
    assert commands[3]["query"] == {"section": "S2", "status": "open"}
    assert len(mine) == n_alerts == len(expected)
    assert {(a["section_id"], a["quantity"]): a["level"] for a in mine} == expected
    every = c.get("/alerts", params={"job_id": job_id, "limit": 500}).json()["items"]
    assert {a["id"] for a in every} == {a["id"] for a in mine}  # none on S1

    # acknowledge, then resolve (the comment required) "alert 1": the job's first alert
    first = min(a["id"] for a in mine)
    assert call(commands[4], first)["status"] == "acknowledged"
    resolved = call(commands[5], first)
    assert resolved["status"] == "resolved"
    assert resolved["resolve_comment"] == commands[5]["body"]["comment"]


def _sh_block_after(doc: str, heading_text: str) -> str:
    """The first ```sh block after the line holding ``heading_text``."""
    text = (REPO / doc).read_text()
    m = re.search(re.escape(heading_text) + r".*?^```sh\n(.*?)^```\n", text, re.M | re.S)
    assert m, f"{doc}: no sh block after {heading_text!r}"
    return m.group(1)


def test_the_readme_token_example_runs_as_written(service):
    """README's Quick start: `TOKEN=$(trackvib token create ... | tail -n 1)` and curl of
    /auth/me, run by bash with the service's address and database, answer the admin."""
    block = _sh_block_after("README.md", "For tools and curl, make an API token")
    assert ".venv/bin/trackvib token create" in block and "/api/v1/auth/me" in block
    script = block.replace(".venv/bin/trackvib", f"{sys.executable} -m trackvib.cli").replace(
        "http://127.0.0.1:8000", service.url
    )
    env = {**os.environ, "TRACKVIB_DATABASE_URL": service.database_url}
    proc = subprocess.run(
        ["bash", "-e", "-c", script], capture_output=True, text=True, env=env, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    me = json.loads(proc.stdout)
    assert me == {"name": "admin", "role": "admin"}, me
