"""The printable report at a stable URL (issue 18 item 14): ``GET /studies/{id}/report-link``
gives a logged-in caller a read-only link ``/api/v1/studies/{id}/report?key=...`` that opens in
a plain browser tab with no Authorization header. The key is signed for that one study and
that one token, expires, and dies with the token; anything else is refused."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest

from auth_helpers import bearer

from .conftest import ROOT_URL

LINE = {
    "id": "RL-1",
    "name": "report link line",
    "track": "zhai-2004",
    "sections": [{"id": "A", "start_m": 0, "end_m": 60}, {"id": "B", "start_m": 60, "end_m": 120}],
}
STUDY = {
    "line_id": "RL-1",
    "from_m": 0,
    "to_m": 120,
    "runs": [{"vehicle": "manchester-coach", "speed_kmh": 100}],
}


@pytest.fixture
def two_studies(client):
    """Two studies (queued; this client runs no worker) and the client without its header."""
    assert client.post("/lines", json=LINE).status_code == 201
    ids = []
    for label in ("first", "second"):
        r = client.post("/studies", json={**STUDY, "label": label})
        assert r.status_code == 202, r.text
        ids.append(r.json()["id"])
    admin = client.headers.pop("Authorization")
    yield client, ids, {"Authorization": admin}


def _link(c, study_id: int, token: str) -> dict:
    r = c.get(f"/studies/{study_id}/report-link", headers=bearer(token))
    assert r.status_code == 200, r.text
    return r.json()


def _refused(r, code: str) -> None:
    assert r.status_code == 401, r.text
    assert r.json()["detail"][0]["type"] == code, r.text


def test_the_link_opens_the_report_without_a_header(two_studies, viewer_token):
    c, (sid, _), _ = two_studies
    before = datetime.now(UTC)
    link = _link(c, sid, viewer_token)
    assert link["url"].startswith(f"/api/v1/studies/{sid}/report?key=")
    expires = datetime.fromisoformat(link["expires_at"])
    # a report link lives as long as a login (TRACKVIB_LOGIN_TOKEN_HOURS, 12 h by default)
    assert before + timedelta(hours=11.9) < expires <= before + timedelta(hours=12, minutes=1)
    r = c.get(ROOT_URL + link["url"])  # no Authorization header
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert f"Study {sid}: line RL-1" in r.text
    assert "no-store" in r.headers["cache-control"]
    assert r.headers["referrer-policy"] == "no-referrer"  # the key never leaves in a Referer


def test_without_a_valid_key_the_report_is_refused(two_studies, viewer_token):
    c, (sid, other), admin = two_studies
    key = _link(c, sid, viewer_token)["url"].split("key=")[1]
    _refused(c.get(f"/studies/{sid}/report"), "not_authenticated")
    _refused(c.get(f"/studies/{sid}/report", params={"key": key[:-2] + "xx"}), "invalid_report_key")
    _refused(c.get(f"/studies/{sid}/report", params={"key": "garbage"}), "invalid_report_key")
    # signed for another study
    _refused(c.get(f"/studies/{other}/report", params={"key": key}), "invalid_report_key")
    # a key opens the report only: not the study, nor a new link
    _refused(c.get(f"/studies/{sid}", params={"key": key}), "not_authenticated")
    _refused(c.get(f"/studies/{sid}/report-link", params={"key": key}), "not_authenticated")
    # the Bearer header still opens it
    assert c.get(f"/studies/{sid}/report", headers=bearer(viewer_token)).status_code == 200
    # a browser asking for HTML gets a page saying where to get a new link
    r = c.get(f"/studies/{sid}/report", params={"key": "garbage"}, headers={"Accept": "text/html"})
    assert r.status_code == 401 and r.headers["content-type"].startswith("text/html")
    assert f'href="/#/studies/{sid}"' in r.text and "not valid" in r.text
    assert admin  # the fixture's admin header, unused here


def test_the_key_expires(two_studies, viewer_token, monkeypatch):
    from trackvib.service.auth import report_links

    c, (sid, _), _ = two_studies
    url = _link(c, sid, viewer_token)["url"]
    assert c.get(ROOT_URL + url).status_code == 200
    later = datetime.now(UTC) + timedelta(hours=12, minutes=2)
    monkeypatch.setattr(report_links, "now", lambda: later)
    _refused(c.get(ROOT_URL + url), "report_link_expired")


def test_the_key_dies_with_its_token(two_studies):
    c, (sid, _), admin = two_studies
    created = c.post("/tokens", json={"user": "viewer", "name": "share"}, headers=admin).json()
    url = _link(c, sid, created["token"])["url"]
    assert c.get(ROOT_URL + url).status_code == 200
    assert c.post(f"/tokens/{created['id']}/revoke", headers=admin).status_code == 200
    _refused(c.get(ROOT_URL + url), "token_revoked")


def test_a_key_of_a_disabled_user_is_refused(two_studies, viewer_token):
    c, (sid, _), admin = two_studies
    url = _link(c, sid, viewer_token)["url"]
    assert c.post("/users/viewer/disable", headers=admin).status_code == 200
    _refused(c.get(ROOT_URL + url), "user_disabled")


def test_link_of_an_unknown_study_is_404(two_studies, viewer_token):
    c, _, _ = two_studies
    r = c.get("/studies/999/report-link", headers=bearer(viewer_token))
    assert r.status_code == 404, r.text
