"""Users and tokens in the database. Plain functions over a SQLAlchemy session; the caller
commits. Errors are ``AuthError`` with a short code (the API turns them into 4xx). Every change
of a user or token adds its audit event (``by``: who made it) to the same session."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import func, select
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from trackvib.service.audit import trail as audit
from trackvib.service.auth import hashing
from trackvib.service.auth.roles import ROLES, at_least
from trackvib.service.auth.schemas import user_name_problem
from trackvib.service.core.db import StorageUnavailableError, storage_reason
from trackvib.service.core.models import TokenRow, UserRow, utcnow

log = logging.getLogger("trackvib.service.auth")
# last_used_at is written at most this often per token (not a write on every request)
LAST_USED_RESOLUTION = timedelta(seconds=60)
FIRST_ADMIN = "admin"


class AuthError(Exception):
    def __init__(self, code: str, msg: str) -> None:
        super().__init__(msg)
        self.code = code


@dataclass(frozen=True)
class Principal:
    """Who is calling: a user through one of their tokens (token_id None when auth is off)."""

    name: str
    role: str
    user_id: int | None = None
    token_id: int | None = None


def _check_role(role: str) -> str:
    if role not in ROLES:
        raise AuthError("unknown_role", f"unknown role {role!r}: one of {', '.join(ROLES)}")
    return role


def get_user(session: Session, name: str) -> UserRow | None:
    return session.scalar(select(UserRow).where(UserRow.name == name))


def count_users(session: Session) -> int:
    return int(session.scalar(select(func.count()).select_from(UserRow)) or 0)


def list_users(session: Session, limit: int = 500, offset: int = 0) -> tuple[list[UserRow], int]:
    rows = session.scalars(select(UserRow).order_by(UserRow.id).limit(limit).offset(offset))
    return list(rows), count_users(session)


def user_state(row: UserRow) -> dict:
    """What an audit event keeps of a user (never the password hash)."""
    return {
        "name": row.name,
        "role": row.role,
        "disabled": bool(row.disabled),
        "can_log_in": bool(row.password_hash),
    }


def token_state(row: TokenRow) -> dict:
    """What an audit event keeps of a token (never the secret or its hash)."""
    return {
        "id": row.id,
        "name": row.name,
        "role": row.role,
        "user": row.user.name if row.user else None,
        "expires_at": row.expires_at.isoformat() if row.expires_at else None,
        "revoked_at": row.revoked_at.isoformat() if row.revoked_at else None,
    }


def create_user(
    session: Session, name: str, role: str, password: str | None = None, *, by: str | None = None
) -> UserRow:
    _check_role(role)
    problem = user_name_problem(name)
    if problem is not None:
        raise AuthError("bad_name", problem)
    if get_user(session, name) is not None:
        raise AuthError("exists", f"user {name!r} exists")
    row = UserRow(
        name=name,
        role=role,
        password_hash=hashing.hash_password(password) if password else None,
        disabled=False,
    )
    session.add(row)
    session.flush()
    audit.record(session, by, "user.create", "user", row.name, after=user_state(row))
    return row


def set_password(row: UserRow, password: str) -> None:
    row.password_hash = hashing.hash_password(password)


def disable_user(session: Session, name: str, *, by: str | None = None) -> UserRow:
    row = get_user(session, name)
    if row is None:
        raise AuthError("not_found", f"user {name!r} not found")
    before = user_state(row)
    row.disabled = True
    session.flush()
    audit.record(
        session, by, "user.disable", "user", row.name, before=before, after=user_state(row)
    )
    return row


def enable_user(session: Session, name: str, *, by: str | None = None) -> UserRow:
    """Let a disabled user's tokens work again (audited only when it changes anything)."""
    row = get_user(session, name)
    if row is None:
        raise AuthError("not_found", f"user {name!r} not found")
    if row.disabled:
        before = user_state(row)
        row.disabled = False
        session.flush()
        audit.record(
            session, by, "user.enable", "user", row.name, before=before, after=user_state(row)
        )
    return row


def set_role(session: Session, name: str, role: str, *, by: str | None = None) -> UserRow:
    """Give a user another role (audited when it changes). Their tokens keep at most it."""
    _check_role(role)
    row = get_user(session, name)
    if row is None:
        raise AuthError("not_found", f"user {name!r} not found")
    if row.role != role:
        before = user_state(row)
        row.role = role
        session.flush()
        audit.record(
            session, by, "user.role", "user", row.name, before=before, after=user_state(row)
        )
    return row


def create_token(
    session: Session,
    user: UserRow,
    role: str | None = None,
    name: str = "api",
    expires_at: datetime | None = None,
    *,
    by: str | None = None,
) -> tuple[TokenRow, str]:
    """A new token for ``user`` (role at most the user's); returns the row and the secret,
    which is not stored and cannot be shown again."""
    role = _check_role(role or user.role)
    if not at_least(user.role, role):
        raise AuthError(
            "role_above_user", f"a token's role ({role}) cannot exceed its user's ({user.role})"
        )
    secret = hashing.new_token()
    row = TokenRow(
        user_id=user.id,
        name=name,
        role=role,
        token_hash=hashing.token_hash(secret),
        expires_at=expires_at,
    )
    row.user = user
    session.add(row)
    session.flush()
    audit.record(session, by, "token.create", "token", row.id, after=token_state(row))
    return row, secret


def list_tokens(session: Session, limit: int = 500, offset: int = 0) -> tuple[list[TokenRow], int]:
    rows = session.scalars(select(TokenRow).order_by(TokenRow.id).limit(limit).offset(offset))
    total = int(session.scalar(select(func.count()).select_from(TokenRow)) or 0)
    return list(rows.unique()), total


def revoke_token(session: Session, token_id: int, *, by: str | None = None) -> TokenRow:
    row = session.get(TokenRow, token_id)
    if row is None:
        raise AuthError("not_found", f"token {token_id} not found")
    if row.revoked_at is None:
        before = token_state(row)
        row.revoked_at = utcnow()
        session.flush()
        audit.record(
            session, by, "token.revoke", "token", row.id, before=before, after=token_state(row)
        )
    return row


def authenticate_token(session: Session, secret: str) -> Principal:
    """The principal of a bearer token; AuthError (-> 401) when it is unknown, revoked,
    expired or its user is disabled. Updates last_used_at (at most once a minute)."""
    row = session.scalar(select(TokenRow).where(TokenRow.token_hash == hashing.token_hash(secret)))
    if row is None:
        raise AuthError("invalid_token", "invalid token")
    now = utcnow()
    if row.revoked_at is not None:
        raise AuthError("token_revoked", "token revoked")
    if row.expires_at is not None and row.expires_at <= now:
        raise AuthError("token_expired", "token expired: log in again")
    user = row.user
    if user.disabled:
        raise AuthError("user_disabled", f"user {user.name!r} is disabled")
    # a user demoted after the token was made: the token keeps at most the user's role
    role = row.role if at_least(user.role, row.role) else user.role
    principal = Principal(name=user.name, role=role, user_id=user.id, token_id=row.id)
    if row.last_used_at is None or now - row.last_used_at >= LAST_USED_RESOLUTION:
        row.last_used_at = now
        try:
            session.commit()
        except (SQLAlchemyError, StorageUnavailableError, OSError) as err:
            # bookkeeping only: a read-only, full or vanished database must not refuse reads
            session.rollback()
            log.info(
                "token %s: last_used_at not written (%s)", principal.token_id, storage_reason(err)
            )
    return principal


def password_hash_of(session: Session, name: str) -> str | None:
    """The hash a login of ``name`` is verified against: None for an unknown or token-only
    user (verified against a dummy hash all the same, hashing.verify_login). Ends the read
    transaction, so no database connection is held during the slow verification."""
    user = get_user(session, name)
    password_hash = user.password_hash if user else None
    session.rollback()
    return password_hash


def login_token(session: Session, name: str, lifetime: timedelta) -> tuple[UserRow, str]:
    """After the password of ``name`` was verified: a new token with the user's role, valid
    ``lifetime``. AuthError for a disabled (or meanwhile removed) user."""
    user = get_user(session, name)
    if user is None:
        raise AuthError("bad_credentials", "wrong user name or password")
    if user.disabled:
        raise AuthError("user_disabled", f"user {name!r} is disabled")
    _, secret = create_token(session, user, user.role, "login", utcnow() + lifetime, by=user.name)
    return user, secret


def record_lockouts(session: Session, lockouts: list) -> None:
    """One ``auth.lockout`` audit event per lockout (``throttle.Lockout``) that starts: target
    ``user`` (the name tried) or ``address``; made by the service itself."""
    for lock in lockouts:
        audit.record(
            session,
            audit.SYSTEM,
            "auth.lockout",
            lock.kind,
            lock.key,
            after={"failures": lock.failures, "locked_for_s": lock.seconds},
        )


def ensure_first_admin(session: Session) -> str | None:
    """When there is no user at all, create ``admin`` with a random password and return the
    password (else None)."""
    if count_users(session):
        return None
    password = hashing.new_password()
    create_user(session, FIRST_ADMIN, "admin", password, by=audit.SYSTEM)
    return password
