"""Browser-facing hardening, one pure ASGI middleware outside everything else:

- **Trusted hosts:** a request whose ``Host`` is not in ``TRACKVIB_ALLOWED_HOSTS`` gets 400. A
  DNS-rebinding page (``evil.example`` re-pointed at 127.0.0.1) still sends ``Host:
  evil.example``, so it never reaches a route.
- **Cross-site requests:** a browser request from another site or another origin of the same
  site (another loopback port) is refused with 403 unless it is a plain top-level navigation
  (Fetch Metadata ``Sec-Fetch-Site``); a state-changing request whose ``Origin`` is not this
  origin is refused too (browsers without Fetch Metadata). Origins in ``TRACKVIB_CORS_ORIGINS``
  are let through, and only then is Starlette's CORS middleware installed at all.
- **Headers on every response** (API, static files, /docs, errors, even an unhandled 500):
  ``Content-Security-Policy``, ``X-Frame-Options: DENY``, ``X-Content-Type-Options: nosniff``,
  ``Referrer-Policy: no-referrer`` and ``Cross-Origin-Resource-Policy: same-origin``.

Refusals have the JSON shape of every other error: ``{"detail": [{"loc", "msg", "type"}]}``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from urllib.parse import urlsplit

from fastapi import FastAPI
from starlette.datastructures import Headers
from starlette.middleware.cors import CORSMiddleware

from trackvib.service.core.settings import Settings

# Plotly sets inline styles and adds <style> elements (style-src 'unsafe-inline'); its SVG/PNG
# export and Swagger UI's icons use data: images. No inline script anywhere (/docs' init script
# is served as a file, see api_docs.py).
CSP = "; ".join(
    (
        "default-src 'self'",
        "script-src 'self'",
        "style-src 'self' 'unsafe-inline'",
        "img-src 'self' data: blob:",
        "font-src 'self' data:",
        "connect-src 'self'",
        "object-src 'none'",
        "frame-ancestors 'none'",
        "base-uri 'self'",
        "form-action 'self'",
    )
)
SECURITY_HEADERS: tuple[tuple[bytes, bytes], ...] = (
    (b"content-security-policy", CSP.encode()),
    (b"x-frame-options", b"DENY"),
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"no-referrer"),
    (b"cross-origin-resource-policy", b"same-origin"),
)
_REPLACED = frozenset(name for name, _ in SECURITY_HEADERS)
SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
# Sec-Fetch-Site values of a request the page of this very origin (or the user) made
OWN_SITES = frozenset({"same-origin", "none"})


def host_name(host_header: str) -> str:
    """``Host`` header -> lower-case name without port or IPv6 brackets ("" when malformed)."""
    host = host_header.strip().lower()
    if host.startswith("["):  # [::1]:8000
        end = host.find("]")
        return host[1:end] if end > 0 else ""
    if host.count(":") == 1:
        host = host.split(":", 1)[0]
    return host.removesuffix(".")


def host_allowed(host_header: str, allowed: Iterable[str]) -> bool:
    name = host_name(host_header)
    if not name:
        return False
    for pattern in allowed:
        if pattern == "*" or pattern == name:
            return True
        if pattern.startswith("*.") and name.endswith(pattern[1:]):
            return True
    return False


def cross_site_refusal(
    method: str, headers: Headers, cors_origins: frozenset[str]
) -> tuple[str, str] | None:
    """``(header, reason)`` when a browser made this request for another site's page, else
    None. Tools (curl, httpx) send neither ``Sec-Fetch-Site`` nor ``Origin`` and pass."""
    origin = headers.get("origin")
    if origin is not None and origin.rstrip("/") in cors_origins:
        return None
    site = headers.get("sec-fetch-site")
    if site is not None and site not in OWN_SITES:
        navigation = (
            method in ("GET", "HEAD")
            and headers.get("sec-fetch-mode") == "navigate"
            and headers.get("sec-fetch-dest", "document") == "document"
        )
        if not navigation:
            return "sec-fetch-site", f"cross-origin request refused (Sec-Fetch-Site: {site})"
    if method not in SAFE_METHODS and origin is not None:
        own = headers.get("host", "").lower()
        if origin == "null" or urlsplit(origin).netloc.lower() != own:
            return "origin", f"cross-origin request refused (Origin: {origin})"
    return None


class BrowserSecurity:
    """Pure ASGI middleware: trusted hosts, cross-site refusal, security headers."""

    def __init__(self, app, allowed_hosts: Iterable[str], cors_origins: Iterable[str] = ()) -> None:
        self.app = app
        self.allowed_hosts = tuple(allowed_hosts)
        self.cors_origins = frozenset(cors_origins)

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return

        async def send_with_headers(message) -> None:
            if message["type"] == "http.response.start":
                kept = [(k, v) for k, v in message.get("headers", ()) if k.lower() not in _REPLACED]
                message = {**message, "headers": [*kept, *SECURITY_HEADERS]}
            await send(message)

        headers = Headers(scope=scope)
        host = headers.get("host", "")
        if not host_allowed(host, self.allowed_hosts):
            msg = (
                f"Host {host!r} is not served here; allowed: {', '.join(self.allowed_hosts)} "
                "(TRACKVIB_ALLOWED_HOSTS)"
            )
            await _reply(send_with_headers, 400, ["header", "host"], msg, "invalid_host")
            return
        refusal = cross_site_refusal(scope["method"], headers, self.cors_origins)
        if refusal is not None:
            header, msg = refusal
            await _reply(send_with_headers, 403, ["header", header], msg, "cross_site_request")
            return
        await self.app(scope, receive, send_with_headers)


async def _reply(send, status: int, loc: list[str], msg: str, type_: str) -> None:
    payload = json.dumps({"detail": [{"loc": loc, "msg": msg, "type": type_}]}).encode()
    await send(
        {
            "type": "http.response.start",
            "status": status,
            "headers": [
                (b"content-type", b"application/json"),
                (b"content-length", str(len(payload)).encode()),
            ],
        }
    )
    await send({"type": "http.response.body", "body": payload})


def install_security(app: FastAPI, settings: Settings) -> None:
    """Add CORS (only when origins are configured) and put ``BrowserSecurity`` outside the
    whole middleware stack, Starlette's ServerErrorMiddleware included, so that its 500 answers
    carry the headers too. Call it after every ``add_middleware``."""
    origins = settings.resolved_cors_origins()
    if origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=list(origins),
            allow_methods=["GET", "HEAD", "POST", "PUT", "PATCH", "DELETE"],
            allow_headers=["Authorization", "Content-Type"],
            allow_credentials=False,
            max_age=600,
        )
    build = app.build_middleware_stack
    hosts = settings.resolved_allowed_hosts()

    def build_with_security():
        return BrowserSecurity(build(), allowed_hosts=hosts, cors_origins=origins)

    app.build_middleware_stack = build_with_security  # type: ignore[method-assign]
