"""Browser-facing hardening (service/core/security.py): trusted hosts, cross-site refusal, CORS only
when configured, security headers on every response. In-process (TestClient); the real-browser
checks are in tests/browser/test_security_browser.py."""

from __future__ import annotations

import pytest

from trackvib.service.core.security import CSP, host_allowed, host_name
from trackvib.service.core.settings import Settings

from .conftest import QUICK

HEADERS = {
    "content-security-policy": CSP,
    "x-frame-options": "DENY",
    "x-content-type-options": "nosniff",
    "referrer-policy": "no-referrer",
}
CSP_REQUIRED = (
    "default-src 'self'",
    "script-src 'self'",
    "object-src 'none'",
    "frame-ancestors 'none'",
    "base-uri 'self'",
)


def assert_security_headers(response) -> None:
    for name, value in HEADERS.items():
        assert response.headers.get(name) == value, (name, response.request.url)


def test_csp_has_the_required_directives_and_no_unsafe_script():
    directives = [d.strip() for d in CSP.split(";")]
    for d in CSP_REQUIRED:
        assert d in directives, d
    script = next(d for d in directives if d.startswith("script-src"))
    assert "unsafe" not in script


@pytest.mark.parametrize(
    ("header", "name"),
    [
        ("127.0.0.1:8000", "127.0.0.1"),
        ("LocalHost", "localhost"),
        ("[::1]:8000", "::1"),
        ("example.org.", "example.org"),
        ("::1", "::1"),
        ("", ""),
    ],
)
def test_host_name(header, name):
    assert host_name(header) == name


def test_host_patterns():
    assert host_allowed("a.example.org:8000", ["*.example.org"])
    assert not host_allowed("example.org.evil.example", ["*.example.org"])
    assert not host_allowed("evilexample.org", ["*.example.org"])
    assert host_allowed("anything", ["*"])
    assert not host_allowed("", ["*"])


def test_default_allow_list_is_the_bound_host_and_loopback(monkeypatch):
    monkeypatch.delenv("TRACKVIB_ALLOWED_HOSTS", raising=False)
    assert Settings().resolved_allowed_hosts() == ("127.0.0.1", "localhost", "::1")
    assert Settings(host="10.1.2.3").resolved_allowed_hosts() == (
        "10.1.2.3",
        "localhost",
        "127.0.0.1",
        "::1",
    )
    # a wildcard bind is no host name: only loopback until TRACKVIB_ALLOWED_HOSTS is set
    assert Settings(host="0.0.0.0").resolved_allowed_hosts() == ("localhost", "127.0.0.1", "::1")
    monkeypatch.setenv("TRACKVIB_ALLOWED_HOSTS", " Track.Example.org , [::1]")
    assert Settings().resolved_allowed_hosts() == ("track.example.org", "::1")


def test_foreign_host_gets_400_json_and_changes_nothing(make_client, monkeypatch):
    monkeypatch.delenv("TRACKVIB_ALLOWED_HOSTS", raising=False)  # the default list
    c = make_client()
    local = {"Host": "127.0.0.1:8000"}
    job = c.post("/jobs", json={"scenario": QUICK}, headers=local)
    assert job.status_code == 202, job.text
    job_id = job.json()["id"]
    for method, path in [
        ("GET", "/jobs"),
        ("DELETE", f"/jobs/{job_id}"),
        ("POST", f"/jobs/{job_id}/cancel"),
        ("GET", "/health"),
    ]:
        r = c.request(method, path, headers={"Host": "evil.example"})
        assert r.status_code == 400, (method, path, r.text)
        (item,) = r.json()["detail"]
        assert item["loc"] == ["header", "host"] and item["type"] == "invalid_host"
        assert "evil.example" in item["msg"]
        assert_security_headers(r)
    # the DNS-rebinding variant: the attacker's name with the service's port
    assert c.get("/jobs", headers={"Host": "evil.example:8000"}).status_code == 400
    assert c.get("/jobs", headers={"Host": "127.0.0.1.evil.example"}).status_code == 400
    for host in ("127.0.0.1:8000", "localhost:8000", "[::1]:8000", "localhost"):
        assert c.get("/health", headers={"Host": host}).status_code == 200, host
    # nothing changed
    assert c.get(f"/jobs/{job_id}", headers=local).json()["status"] == "queued"


def test_configured_hosts_replace_the_default(make_client):
    c = make_client(allowed_hosts="track.example.org")
    assert c.get("/health", headers={"Host": "track.example.org"}).status_code == 200
    assert c.get("/health", headers={"Host": "127.0.0.1:8000"}).status_code == 400


CROSS_SITE = [
    # a page on another loopback port: same site, other origin
    {"Origin": "http://127.0.0.1:9999", "Sec-Fetch-Site": "same-site", "Sec-Fetch-Mode": "no-cors"},
    {"Origin": "https://evil.example", "Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "cors"},
    # a browser without Fetch Metadata: the Origin alone
    {"Origin": "http://127.0.0.1:9999"},
    {"Origin": "null"},
    # a cross-site form post is a navigation, but not a GET
    {"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "navigate", "Sec-Fetch-Dest": "document"},
]


@pytest.mark.parametrize("headers", CROSS_SITE)
def test_cross_site_state_changes_get_403_and_change_nothing(client, headers):
    c = client
    job_id = c.post("/jobs", json={"scenario": QUICK}).json()["id"]
    for method, path, body in [
        ("POST", f"/jobs/{job_id}/cancel", None),
        ("DELETE", f"/jobs/{job_id}", None),
        ("POST", "/jobs", {"scenario": QUICK}),
        ("PUT", "/limit-sets/default", {"quantities": {}}),
    ]:
        r = c.request(method, path, json=body, headers=headers)
        assert r.status_code == 403, (method, path, headers, r.text)
        (item,) = r.json()["detail"]
        assert item["type"] == "cross_site_request" and item["loc"][0] == "header"
        assert_security_headers(r)
    assert c.get(f"/jobs/{job_id}").json()["status"] == "queued"
    assert [j["id"] for j in c.get("/jobs").json()["items"]] == [job_id]
    assert c.get("/limit-sets/default").json()["quantities"]


def test_cross_site_reads_are_refused_but_navigations_pass(module_client):
    c = module_client  # reads only
    fetch = {
        "Origin": "http://127.0.0.1:9999",
        "Sec-Fetch-Site": "same-site",
        "Sec-Fetch-Mode": "cors",
        "Sec-Fetch-Dest": "empty",
    }
    assert c.get("/jobs", headers=fetch).status_code == 403
    link = {
        "Sec-Fetch-Site": "cross-site",
        "Sec-Fetch-Mode": "navigate",
        "Sec-Fetch-Dest": "document",
    }
    assert c.get("/health", headers=link).status_code == 200
    frame = {**link, "Sec-Fetch-Dest": "iframe"}
    assert c.get("/health", headers=frame).status_code == 403


def test_same_origin_and_tool_requests_pass(client):
    c = client
    own = {"Origin": "http://testserver", "Sec-Fetch-Site": "same-origin", "Sec-Fetch-Mode": "cors"}
    r = c.post("/jobs", json={"scenario": QUICK}, headers=own)
    assert r.status_code == 202, r.text
    assert c.post(f"/jobs/{r.json()['id']}/cancel", headers=own).status_code == 200
    assert c.post("/jobs", json={"scenario": QUICK}).status_code == 202  # curl: no headers
    # typed into the address bar
    typed = {"Sec-Fetch-Site": "none", "Sec-Fetch-Mode": "navigate"}
    assert c.get("/jobs", headers=typed).status_code == 200


def test_no_cors_unless_configured(module_client):
    client = module_client  # reads and a preflight only
    headers = {"Origin": "https://tools.example.org"}
    r = client.get("/health", headers=headers)
    assert "access-control-allow-origin" not in r.headers
    pre = client.options("/jobs", headers={**headers, "Access-Control-Request-Method": "POST"})
    assert "access-control-allow-origin" not in pre.headers
    assert pre.status_code in (403, 405), pre.text


def test_cors_for_a_configured_origin_only(make_client):
    c = make_client(cors_origins="https://tools.example.org")
    origin = {"Origin": "https://tools.example.org"}
    r = c.get("/health", headers={**origin, "Sec-Fetch-Site": "cross-site"})
    assert r.status_code == 200
    assert r.headers["access-control-allow-origin"] == "https://tools.example.org"
    assert "access-control-allow-credentials" not in r.headers
    pre = c.options(
        "/jobs",
        headers={
            **origin,
            "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "authorization",
        },
    )
    assert pre.status_code == 200
    assert "POST" in pre.headers["access-control-allow-methods"]
    other = c.get(
        "/health", headers={"Origin": "https://evil.example", "Sec-Fetch-Site": "cross-site"}
    )
    assert other.status_code == 403
    assert "access-control-allow-origin" not in other.headers


def test_security_headers_on_every_kind_of_response(make_client):
    from .conftest import ROOT_URL

    c = make_client(max_body_bytes=1024)
    responses = [
        c.get("/health"),
        c.get("/jobs/999999"),  # 404
        c.post("/jobs", json={"scenario": {}}),  # 422
        c.post("/jobs", content=b"x" * 5000, headers={"Content-Type": "application/json"}),
        c.get(ROOT_URL + "/docs"),
        c.get(ROOT_URL + "/docs/init.js"),
        c.get(ROOT_URL + "/vendor/swagger-ui/swagger-ui.css"),
        c.get(ROOT_URL + "/vendor/plotly.min.js"),
        c.get(ROOT_URL + "/openapi.json"),
        c.get(ROOT_URL + "/"),
        c.get(ROOT_URL + "/static/js/app.js"),
        c.get(ROOT_URL + "/static/nothing-here.js"),
    ]
    assert [r.status_code for r in responses[:4]] == [200, 404, 422, 413]
    for r in responses:
        assert_security_headers(r)


def test_an_unhandled_500_carries_the_headers_too(migrated_db, tmp_path):
    import shutil

    from fastapi.testclient import TestClient

    from trackvib.service.main import create_app

    db = tmp_path / "t.db"
    shutil.copy(migrated_db, db)
    app = create_app(Settings(database_url=f"sqlite:///{db}", workers=0, auto_migrate=False))

    @app.get("/boom")
    def _boom() -> None:
        raise RuntimeError("boom")

    with TestClient(app, raise_server_exceptions=False) as c:
        r = c.get("/boom")
    assert r.status_code == 500
    assert_security_headers(r)


def test_docs_page_has_no_inline_script(module_client):
    client = module_client  # reads only
    from .conftest import ROOT_URL

    page = client.get(ROOT_URL + "/docs").text
    assert "<script>" not in page and 'src="/docs/init.js"' in page
    init = client.get(ROOT_URL + "/docs/init.js")
    assert init.headers["content-type"].startswith("text/javascript")
    assert "SwaggerUIBundle(" in init.text and '"/openapi.json"' in init.text
    redirect = client.get(ROOT_URL + "/docs/oauth2-redirect").text
    assert "<script>" not in redirect and 'src="/docs/oauth2-redirect.js"' in redirect
    assert "swaggerUIRedirectOauth2" in client.get(ROOT_URL + "/docs/oauth2-redirect.js").text
