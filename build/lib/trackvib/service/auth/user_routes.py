"""Users and API tokens: admin only."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from trackvib.service.api.deps import (
    AS_ADMIN,
    AdminDep,
    PageDep,
    SessionDep,
    error,
    not_found,
)
from trackvib.service.auth import store
from trackvib.service.auth.schemas import (
    RoleIn,
    TokenCreated,
    TokenIn,
    TokenOut,
    UserIn,
    UserOut,
)
from trackvib.service.core.models import TokenRow, UserRow
from trackvib.service.core.schemas import DbId, ErrorOut, Page

router = APIRouter(tags=["users"], dependencies=AS_ADMIN)
ERRORS = {404: {"model": ErrorOut}, 409: {"model": ErrorOut}}
UserName = Annotated[str, Path(max_length=100)]
TokenId = Annotated[DbId, Path()]


def user_out(row: UserRow) -> UserOut:
    return UserOut.model_validate(row).model_copy(update={"can_log_in": bool(row.password_hash)})


def token_out(row: TokenRow, model: type[TokenOut] = TokenOut, **extra) -> TokenOut:
    return model(
        id=row.id,
        name=row.name,
        role=row.role,
        user=row.user.name,
        created_at=row.created_at,
        last_used_at=row.last_used_at,
        expires_at=row.expires_at,
        revoked_at=row.revoked_at,
        **extra,
    )


@router.get("/users", response_model=Page[UserOut], summary="Users")
def list_users(session: SessionDep, page: PageDep) -> dict:
    rows, total = store.list_users(session, page.limit, page.offset)
    return {
        "items": [user_out(r) for r in rows],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.post(
    "/users", status_code=201, response_model=UserOut, responses=ERRORS, summary="Add a user"
)
def create_user(body: UserIn, session: SessionDep, principal: AdminDep) -> UserOut:
    try:
        row = store.create_user(session, body.name, body.role, body.password, by=principal.name)
    except store.AuthError as err:
        raise error(409, str(err), ["body", "name"], err.code) from None
    session.commit()
    return user_out(row)


@router.post(
    "/users/{name}/disable",
    response_model=UserOut,
    responses=ERRORS,
    summary="Disable a user: their tokens stop working at once",
)
def disable_user(name: UserName, session: SessionDep, principal: AdminDep) -> UserOut:
    if principal.user_id is not None and name == principal.name:
        raise error(409, "you cannot disable yourself", ["path", "name"], "self_disable")
    try:
        row = store.disable_user(session, name, by=principal.name)
    except store.AuthError:
        raise not_found("user", repr(name), ["path", "name"]) from None
    session.commit()
    return user_out(row)


@router.post(
    "/users/{name}/enable",
    response_model=UserOut,
    responses=ERRORS,
    summary="Enable a disabled user: their tokens that are not revoked or expired work again",
)
def enable_user(name: UserName, session: SessionDep, principal: AdminDep) -> UserOut:
    try:
        row = store.enable_user(session, name, by=principal.name)
    except store.AuthError:
        raise not_found("user", repr(name), ["path", "name"]) from None
    session.commit()
    return user_out(row)


@router.post(
    "/users/{name}/role",
    response_model=UserOut,
    responses=ERRORS,
    summary="Change a user's role; each of their tokens keeps at most the new role",
)
def set_user_role(
    name: UserName, body: RoleIn, session: SessionDep, principal: AdminDep
) -> UserOut:
    if principal.user_id is not None and name == principal.name and body.role != principal.role:
        raise error(409, "you cannot change your own role", ["path", "name"], "self_role")
    try:
        row = store.set_role(session, name, body.role, by=principal.name)
    except store.AuthError:
        raise not_found("user", repr(name), ["path", "name"]) from None
    session.commit()
    return user_out(row)


@router.get("/tokens", response_model=Page[TokenOut], summary="API and login tokens (no secrets)")
def list_tokens(session: SessionDep, page: PageDep) -> dict:
    rows, total = store.list_tokens(session, page.limit, page.offset)
    return {
        "items": [token_out(r) for r in rows],
        "total": total,
        "limit": page.limit,
        "offset": page.offset,
    }


@router.post(
    "/tokens",
    status_code=201,
    response_model=TokenCreated,
    responses={**ERRORS, 422: {"model": ErrorOut}},
    summary="Create an API token for a user; the secret is in the answer only",
)
def create_token(body: TokenIn, session: SessionDep, principal: AdminDep) -> TokenCreated:
    user = store.get_user(session, body.user)
    if user is None:
        raise error(422, f"unknown user {body.user!r}", ["body", "user"], "unknown_user")
    try:
        row, secret = store.create_token(session, user, body.role, body.name, by=principal.name)
    except store.AuthError as err:
        raise error(422, str(err), ["body", "role"], err.code) from None
    session.commit()
    return token_out(row, TokenCreated, token=secret)


@router.post(
    "/tokens/{token_id}/revoke",
    response_model=TokenOut,
    responses=ERRORS,
    summary="Revoke a token: it stops working at once",
)
def revoke_token(token_id: TokenId, session: SessionDep, principal: AdminDep) -> TokenOut:
    try:
        row = store.revoke_token(session, token_id, by=principal.name)
    except store.AuthError:
        raise not_found("token", token_id, ["path", "token_id"]) from None
    session.commit()
    return token_out(row)
