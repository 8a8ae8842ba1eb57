"""POST /auth/login (no token needed) and GET /auth/me."""

from __future__ import annotations

import logging
from datetime import timedelta

from fastapi import APIRouter, HTTPException, Request
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from trackvib.service.api.deps import PrincipalDep, SessionDep, SettingsDep, error
from trackvib.service.auth import store
from trackvib.service.auth.schemas import LoginIn, LoginOut, MeOut
from trackvib.service.auth.throttle import Lockout, retry_after_header
from trackvib.service.core.db import is_storage_error, storage_reason
from trackvib.service.core.schemas import ErrorOut

router = APIRouter(prefix="/auth", tags=["auth"])
log = logging.getLogger("trackvib.service.auth")


def too_many_failed_logins(wait_s: float) -> HTTPException:
    """429 while the user name or the client address is locked out (auth/throttle.py)."""
    retry = retry_after_header(wait_s)
    exc = error(
        429,
        f"too many failed logins for this user name or from this address: try again in {retry} s",
        ["body"],
        "too_many_failed_logins",
    )
    exc.headers = {"Retry-After": retry}
    return exc


def _audit_lockouts(session: Session, lockouts: list[Lockout]) -> None:
    """Audit the lockouts that start; a storage outage skips it (the lockout holds anyway)."""
    try:
        store.record_lockouts(session, lockouts)
        session.commit()
    except Exception as err:
        session.rollback()
        if not is_storage_error(err):
            raise
        log.warning("login lockout not audited: %s", storage_reason(err))
    for lock in lockouts:
        log.warning("login lockout: %s %r for %g s", lock.kind, lock.key, lock.seconds)


@router.post(
    "/login",
    response_model=LoginOut,
    responses={
        401: {"model": ErrorOut, "description": "Wrong user name or password"},
        429: {
            "model": ErrorOut,
            "description": "Too many failed logins for the user name or from the address: "
            "locked out for the Retry-After seconds (TRACKVIB_LOGIN_*)",
        },
    },
    summary="Log in with a user name and password: a token for the Bearer header",
)
async def login(
    body: LoginIn, request: Request, session: SessionDep, settings: SettingsDep
) -> dict:
    """Async: the argon2 verification is awaited on its own bounded pool
    (``app.state.password_pool``), and the database work runs on the usual thread pool, so a
    flood of logins holds no thread other routes need."""
    if not settings.auth:
        return {
            "token": "auth-off",
            "token_type": "bearer",
            "user": {"name": "anonymous", "role": "admin"},
        }
    throttle = request.app.state.login_throttle
    address = request.client.host if request.client else "unknown"
    wait_s = throttle.begin(body.username, address)
    if wait_s > 0:
        raise too_many_failed_logins(wait_s)
    try:
        password_hash = await run_in_threadpool(store.password_hash_of, session, body.username)
        pool = request.app.state.password_pool
        ok = await pool.verify_login(password_hash, body.password)
    except BaseException:
        throttle.cancel(body.username, address)  # not an answer on the password: not counted
        raise
    lockouts = throttle.end(body.username, address, ok)
    if lockouts:
        await run_in_threadpool(_audit_lockouts, session, lockouts)
    if not ok:
        raise error(401, "wrong user name or password", ["body"], "bad_credentials")
    lifetime = timedelta(hours=settings.login_token_hours)
    try:
        user, token = await run_in_threadpool(store.login_token, session, body.username, lifetime)
    except store.AuthError as err:
        raise error(401, str(err), ["body"], err.code) from None
    await run_in_threadpool(session.commit)
    return {"token": token, "token_type": "bearer", "user": {"name": user.name, "role": user.role}}


@router.get("/me", response_model=MeOut, summary="Who the token belongs to, and its role")
def me(principal: PrincipalDep) -> dict:
    return {"name": principal.name, "role": principal.role}
