"""Every FastAPI dependency of the API, in one place."""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Annotated, Any

from fastapi import Depends, HTTPException, Query, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from trackvib.service.auth import store
from trackvib.service.auth.roles import at_least
from trackvib.service.auth.store import Principal
from trackvib.service.core.errors import detail_item
from trackvib.service.core.queue import JobQueue
from trackvib.service.core.schemas import DB_INT_MAX, DbCount
from trackvib.service.core.settings import Settings

MAX_INT = DB_INT_MAX  # the largest id, version or offset a parameter takes


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_session(request: Request) -> Iterator[Session]:
    """A session per request. Routes that write commit explicitly before answering; anything
    not committed is rolled back here."""
    session: Session = request.app.state.session_factory()
    try:
        yield session
    except BaseException:
        session.rollback()
        raise
    finally:
        session.rollback()
        session.close()


def get_queue(request: Request) -> JobQueue:
    return request.app.state.queue


@dataclass
class Pagination:
    limit: int
    offset: int


def get_pagination(
    limit: Annotated[int, Query(ge=1, le=500, description="Page size")] = 50,
    offset: Annotated[DbCount, Query(description="Items to skip")] = 0,
) -> Pagination:
    return Pagination(limit=limit, offset=offset)


SettingsDep = Annotated[Settings, Depends(get_settings)]
SessionDep = Annotated[Session, Depends(get_session)]
QueueDep = Annotated[JobQueue, Depends(get_queue)]
PageDep = Annotated[Pagination, Depends(get_pagination)]

# auto_error=False: a missing header gets the service's own 401 body, not FastAPI's 403
bearer = HTTPBearer(
    auto_error=False,
    description="An API token (`trackvib token create`) or the token of POST /auth/login.",
)
ANONYMOUS = Principal(name="anonymous", role="admin")  # TRACKVIB_AUTH=off
UNAUTHORIZED_HEADERS = {"WWW-Authenticate": "Bearer"}


def get_principal(
    settings: SettingsDep,
    session: SessionDep,
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)],
) -> Principal:
    """The caller, from ``Authorization: Bearer TOKEN``; 401 when missing or not valid."""
    if not settings.auth:
        return ANONYMOUS
    if credentials is None or not credentials.credentials:
        raise unauthorized(
            "missing bearer token (Authorization: Bearer TOKEN)", "not_authenticated"
        )
    try:
        return store.authenticate_token(session, credentials.credentials)
    except store.AuthError as err:
        raise unauthorized(str(err), err.code) from None


PrincipalDep = Annotated[Principal, Depends(get_principal)]


def require_role(role: str):
    """A dependency that answers 403 unless the caller's role is at least ``role``."""

    def check(principal: PrincipalDep) -> Principal:
        if not at_least(principal.role, role):
            raise error(
                403,
                f"needs role {role} or above (you are {principal.name}, {principal.role})",
                ["header", "Authorization"],
                "forbidden",
            )
        return principal

    check.__name__ = f"require_{role}"
    check.role = role  # read by GET /auth/roles (api/auth/role_routes.py)
    return check


require_viewer = require_role("viewer")
require_engineer = require_role("engineer")
require_admin = require_role("admin")
ViewerDep = Annotated[Principal, Depends(require_viewer)]
EngineerDep = Annotated[Principal, Depends(require_engineer)]
AdminDep = Annotated[Principal, Depends(require_admin)]
# for APIRouter(dependencies=...) / route decorators, where the principal is not needed
AS_VIEWER = [Depends(require_viewer)]
AS_ENGINEER = [Depends(require_engineer)]
AS_ADMIN = [Depends(require_admin)]


def error(
    status: int, msg: str, loc: list[str | int] | None = None, type_: str = "error", **extra: Any
) -> HTTPException:
    """An HTTPException whose body is FastAPI-style: {"detail": [{"loc", "msg", "type"}]}."""
    return HTTPException(status_code=status, detail=[detail_item(msg, loc, type_, **extra)])


def unauthorized(msg: str, type_: str) -> HTTPException:
    exc = error(401, msg, ["header", "Authorization"], type_)
    exc.headers = UNAUTHORIZED_HEADERS
    return exc


def not_found(what: str, ident: Any, loc: list[str | int] | None = None) -> HTTPException:
    return error(404, f"{what} {ident!s} not found", loc or ["path"], "not_found")


def single_valued_query(request: Request) -> None:
    """Refuse a query parameter given more than once (every one of the API's is a single
    value; FastAPI would silently keep the last): a 422 naming it."""
    counts = Counter(k for k, _ in request.query_params.multi_items())
    repeated = sorted(k for k, n in counts.items() if n > 1)
    if repeated:
        raise HTTPException(
            status_code=422,
            detail=[
                detail_item(
                    f"query parameter {k!r} is given {counts[k]} times; give it once",
                    ["query", k],
                    "repeated_query_parameter",
                )
                for k in repeated
            ],
        )


# for app.include_router(dependencies=...): every API route
API_DEPENDENCIES = [Depends(single_valued_query)]
