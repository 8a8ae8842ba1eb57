"""Archiving a line (issue 18): admin only, audited, reversible; an archived line is left out of
``GET /lines`` unless ``?include_archived=true``, cannot be changed, and a study of it (or its
estimate) is refused with a 409 naming the reason."""

from __future__ import annotations

import pytest

from auth_helpers import bearer

LINE = {
    "id": "AR-1",
    "name": "to archive",
    "track": "zhai-2004",
    "sections": [{"id": "A", "start_m": 0, "end_m": 60}, {"id": "B", "start_m": 60, "end_m": 120}],
}
OTHER = {**LINE, "id": "AR-2", "name": "stays"}
STUDY = {
    "line_id": "AR-1",
    "from_m": 0,
    "to_m": 120,
    "runs": [{"vehicle": "manchester-coach", "speed_kmh": 100}],
}


@pytest.fixture
def lines_client(client):
    for body in (LINE, OTHER):
        assert client.post("/lines", json=body).status_code == 201
    return client


def _ids(c, **params) -> list[str]:
    r = c.get("/lines", params=params)
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["total"] == len(body["items"])
    return [line["id"] for line in body["items"]]


@pytest.mark.parametrize("role", ["viewer", "engineer"])
def test_only_an_admin_archives(lines_client, role, request):
    token = request.getfixturevalue(f"{role}_token")
    for action in ("archive", "unarchive"):
        r = lines_client.post(f"/lines/AR-1/{action}", headers=bearer(token))
        assert r.status_code == 403, r.text
        assert r.json()["detail"][0]["type"] == "forbidden"
    assert lines_client.get("/lines/AR-1").json()["archived"] is False
    assert (
        lines_client.get("/audit", params={"target_type": "line", "action": "line.archive"}).json()[
            "total"
        ]
        == 0
    )


def test_archive_hides_the_line_is_audited_and_reversible(lines_client):
    c = lines_client
    assert _ids(c) == ["AR-1", "AR-2"]
    r = c.post("/lines/AR-1/archive")
    assert r.status_code == 200, r.text
    out = r.json()
    assert out["archived"] is True and out["archived_by"] == "admin" and out["archived_at"]
    assert _ids(c) == ["AR-2"]
    assert _ids(c, include_archived="true") == ["AR-1", "AR-2"]
    assert c.get("/lines/AR-1").json()["archived"] is True  # still readable by its id
    events = c.get("/audit", params={"target_type": "line", "target_id": "AR-1"}).json()["items"]
    archive = [e for e in events if e["action"] == "line.archive"]
    assert len(archive) == 1 and archive[0]["user"] == "admin"
    assert archive[0]["before"]["archived"] is False and archive[0]["after"]["archived"] is True
    # again: nothing changes, no second event
    assert c.post("/lines/AR-1/archive").json()["archived_at"] == out["archived_at"]
    events = c.get("/audit", params={"action": "line.archive"}).json()["items"]
    assert len(events) == 1
    # back
    r = c.post("/lines/AR-1/unarchive")
    assert r.status_code == 200 and r.json()["archived"] is False
    assert r.json()["archived_at"] is None and r.json()["archived_by"] is None
    assert _ids(c) == ["AR-1", "AR-2"]
    events = c.get("/audit", params={"action": "line.unarchive"}).json()["items"]
    assert len(events) == 1 and events[0]["after"]["archived"] is False


def test_a_study_of_an_archived_line_is_refused(lines_client):
    c = lines_client
    assert c.post("/studies/estimate", json=STUDY).status_code == 200
    assert c.post("/lines/AR-1/archive").status_code == 200
    for path in ("/studies/estimate", "/studies"):
        r = c.post(path, json=STUDY)
        assert r.status_code == 409, r.text
        item = r.json()["detail"][0]
        assert item["type"] == "line_archived" and item["loc"] == ["body", "line_id"]
        assert "archived" in item["msg"] and "unarchive" in item["msg"]
    assert c.get("/studies").json()["total"] == 0  # nothing half-written
    # nor can it be changed
    r = c.put("/lines/AR-1", json={k: v for k, v in LINE.items() if k != "id"})
    assert r.status_code == 409 and r.json()["detail"][0]["type"] == "line_archived"
    assert c.post("/lines/AR-1/unarchive").status_code == 200
    assert c.post("/studies/estimate", json=STUDY).status_code == 200


def test_archive_of_an_unknown_line_is_404(lines_client):
    assert lines_client.post("/lines/NOPE/archive").status_code == 404
    assert lines_client.get("/lines", params={"include_archived": "maybe"}).status_code == 422


def _recording(name: str) -> dict:
    x = [0.25 * i for i in range(481)]  # 0 to 120 m
    return {"name": name, "chainage_m": x, "longitudinal_level_mm": [0.5] * len(x)}


def test_a_recording_upload_to_an_archived_line_is_refused_and_nothing_stored(lines_client):
    """JSON and CSV uploads alike answer 409 on an archived line: no recording, no alert."""
    c = lines_client
    assert c.post("/lines/AR-1/archive").status_code == 200
    alerts_before = c.get("/alerts").json()["total"]
    csv = "chainage_m,longitudinal_level_mm\n" + "".join(f"{0.25 * i},0.5\n" for i in range(481))
    uploads = [
        {"json": _recording("json upload")},
        {"files": {"file": ("r.csv", csv, "text/csv")}, "data": {"name": "csv upload"}},
    ]
    for kwargs in uploads:
        r = c.post("/lines/AR-1/recordings", **kwargs)
        assert r.status_code == 409, r.text
        item = r.json()["detail"][0]
        assert item["type"] == "line_archived" and item["loc"] == ["path", "line_id"]
        assert "unarchive" in item["msg"]
    assert c.get("/lines/AR-1/recordings").json()["items"] == []
    assert c.get("/alerts").json()["total"] == alerts_before
    assert c.get("/audit", params={"action": "recording.create"}).json()["items"] == []
    # brought back, the same upload is stored
    assert c.post("/lines/AR-1/unarchive").status_code == 200
    r = c.post("/lines/AR-1/recordings", json=_recording("json upload"))
    assert r.status_code == 201, r.text
    assert len(c.get("/lines/AR-1/recordings").json()["items"]) == 1
