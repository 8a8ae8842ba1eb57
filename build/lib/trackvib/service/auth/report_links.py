"""Read-only report links: ``/api/v1/studies/{id}/report?key=KEY`` opens one study's printable
report in a plain browser tab, where the dashboard's Bearer header is not sent (the token lives
in one tab's sessionStorage and no cookie is ever set, so a new tab or a bookmark carries no
credential).

``KEY`` is ``{token_id}.{expires}.{signature}``: the id of the token that asked for the link
(``GET /studies/{id}/report-link``, Bearer), a Unix expiry time and an HMAC-SHA256 of the study
id, the token id and the expiry, keyed with that token's stored hash. So a key

- opens that one study's report, and nothing else (every other route still needs the header);
- expires: at most ``TRACKVIB_LOGIN_TOKEN_HOURS`` after it was made, never after its token;
- dies with its token: revoking the token (or disabling its user) refuses every link it made;
- cannot be forged without the token's hash, which only the database holds (the secret itself
  is never stored); no server secret to configure or rotate, and nothing is written per link.

The key sits in the URL, so it may be kept in a browser's history or a proxy's log: that is
why it is read-only, scoped to one study and short-lived. Responses carry
``Referrer-Policy: no-referrer`` (service/core/security.py), so it never leaves in a Referer."""

from __future__ import annotations

import base64
import hashlib
import hmac
from datetime import UTC, datetime, timedelta

from sqlalchemy.orm import Session

from trackvib.service.auth.roles import at_least
from trackvib.service.auth.store import AuthError, Principal
from trackvib.service.core.models import TokenRow

PURPOSE = "trackvib-report-link-v1"


def now() -> datetime:
    """The current time (UTC); a function so that tests can move the clock."""
    return datetime.now(UTC)


def _aware(t: datetime) -> datetime:
    return t if t.tzinfo is not None else t.replace(tzinfo=UTC)


def signature(token_hash: str, token_id: int, study_id: int, expires: int) -> str:
    """The URL-safe HMAC-SHA256 of one link, keyed with the token's stored hash."""
    message = f"{PURPOSE}|study={study_id}|token={token_id}|expires={expires}".encode()
    digest = hmac.new(token_hash.encode(), message, hashlib.sha256).digest()
    return base64.urlsafe_b64encode(digest).rstrip(b"=").decode()


def make_key(token: TokenRow, study_id: int, lifetime: timedelta) -> tuple[str, datetime]:
    """A key for ``study_id``'s report made by ``token``, and when it expires (at most
    ``lifetime`` from now, never after the token)."""
    expires_at = now() + lifetime
    if token.expires_at is not None:
        expires_at = min(expires_at, _aware(token.expires_at))
    expires = int(expires_at.timestamp())
    key = f"{token.id}.{expires}.{signature(token.token_hash, token.id, study_id, expires)}"
    return key, datetime.fromtimestamp(expires, UTC)


def check_key(session: Session, key: str, study_id: int) -> Principal:
    """The principal a key stands for, on ``study_id``'s report only; AuthError (-> 401) when
    it is malformed, signed for something else, expired, or its token is revoked, expired or
    its user disabled."""
    parts = key.split(".")
    if len(parts) != 3 or not parts[0].isdigit() or not parts[1].isdigit():
        raise AuthError("invalid_report_key", "this report link is not valid")
    token_id, expires, given = int(parts[0]), int(parts[1]), parts[2]
    token = session.get(TokenRow, token_id) if token_id < 2**63 else None
    if token is None or not hmac.compare_digest(
        signature(token.token_hash, token_id, study_id, expires).encode(), given.encode()
    ):
        raise AuthError("invalid_report_key", "this report link is not valid")
    if now().timestamp() >= expires:
        raise AuthError("report_link_expired", "this report link has expired")
    if token.revoked_at is not None:
        raise AuthError("token_revoked", "the login that made this report link was revoked")
    if token.expires_at is not None and _aware(token.expires_at) <= now():
        raise AuthError("token_expired", "the login that made this report link has expired")
    user = token.user
    if user.disabled:
        raise AuthError("user_disabled", f"user {user.name!r} is disabled")
    role = token.role if at_least(user.role, token.role) else user.role
    return Principal(name=user.name, role=role, user_id=user.id, token_id=token.id)
