"""POST /auth/login (no token needed) and GET /auth/me."""

from __future__ import annotations

from datetime import timedelta

from fastapi import APIRouter

from trackvib.service.api.deps import PrincipalDep, SessionDep, SettingsDep, error
from trackvib.service.auth import store
from trackvib.service.auth.schemas import LoginIn, LoginOut, MeOut
from trackvib.service.schemas import ErrorOut

router = APIRouter(prefix="/auth", tags=["auth"])


@router.post(
    "/login",
    response_model=LoginOut,
    responses={401: {"model": ErrorOut, "description": "Wrong user name or password"}},
    summary="Log in with a user name and password: a token for the Bearer header",
)
def login(body: LoginIn, session: SessionDep, settings: SettingsDep) -> dict:
    if not settings.auth:
        return {
            "token": "auth-off",
            "token_type": "bearer",
            "user": {"name": "anonymous", "role": "admin"},
        }
    try:
        user, token = store.login(
            session, body.username, body.password, timedelta(hours=settings.login_token_hours)
        )
    except store.AuthError as err:
        raise error(401, str(err), ["body"], err.code) from None
    session.commit()
    return {"token": token, "token_type": "bearer", "user": {"name": user.name, "role": user.role}}


@router.get("/me", response_model=MeOut, summary="Who the token belongs to, and its role")
def me(principal: PrincipalDep) -> dict:
    return {"name": principal.name, "role": principal.role}
