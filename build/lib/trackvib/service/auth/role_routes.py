"""GET /auth/roles (and its alias GET /roles): the roles of service/auth/roles.py, lowest first,
and the role each dashboard action and each API operation needs, read from the routes' own role
checks (``require_role`` dependencies), so the page retypes neither."""

from __future__ import annotations

from collections.abc import Iterable

from fastapi import APIRouter, Request
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute

from trackvib.service.api.deps import AS_VIEWER, get_principal
from trackvib.service.auth.roles import ACTIONS, ROLES, rank
from trackvib.service.auth.schemas import OperationRoleOut, RolesOut

router = APIRouter(tags=["users"], dependencies=AS_VIEWER)


def _checked_roles(dependant: Dependant) -> tuple[list[str], bool]:
    """The roles the ``require_role`` checks in ``dependant``'s tree need, and whether any
    dependency authenticates the caller (``get_principal``)."""
    roles: list[str] = []
    authenticated = False
    for dep in dependant.dependencies:
        role = getattr(dep.call, "role", None)
        if isinstance(role, str):
            roles.append(role)
        authenticated |= dep.call is get_principal
        more, auth = _checked_roles(dep)
        roles += more
        authenticated |= auth
    return roles, authenticated


def route_role(route: APIRoute) -> str | None:
    """The lowest role ``route`` allows: the highest of its role checks, the lowest role when it
    only needs a logged-in caller, None when nothing checks the caller."""
    roles, authenticated = _checked_roles(route.dependant)
    if roles:
        return max(roles, key=rank)
    return ROLES[0] if authenticated else None


def operation_roles(routers: Iterable[APIRouter]) -> list[OperationRoleOut]:
    """One entry per method and path of the API routers' documented routes (under /api/v1)."""
    return [
        OperationRoleOut(method=method, path=route.path, role=route_role(route))
        for r in routers
        for route in r.routes
        if isinstance(route, APIRoute) and route.include_in_schema
        for method in sorted(route.methods)
    ]


def action_roles(operations: list[OperationRoleOut]) -> dict[str, str]:
    """The role each of ``ACTIONS`` needs, from its operations; ValueError when an operation does
    not exist, needs no role, or the operations of one action need different roles."""
    by_operation = {f"{o.method} {o.path}": o.role for o in operations}
    out: dict[str, str] = {}
    for action, ops in ACTIONS.items():
        missing = [op for op in ops if op not in by_operation]
        if missing:
            raise ValueError(f"action {action!r} names operations the API lacks: {missing}")
        needed = {by_operation[op] for op in ops}
        if len(needed) != 1 or None in needed:
            roles = {op: by_operation[op] for op in ops}
            raise ValueError(f"the operations of action {action!r} need different roles: {roles}")
        (out[action],) = needed
    return out


def roles_answer(routers: Iterable[APIRouter]) -> RolesOut:
    """The answer of GET /auth/roles for the app made of ``routers`` (built once per app)."""
    operations = operation_roles(routers)
    return RolesOut(items=list(ROLES), actions=action_roles(operations), operations=operations)


@router.get(
    "/auth/roles",
    response_model=RolesOut,
    tags=["auth"],
    operation_id="auth_roles",
    summary="Roles, lowest first, and the role each dashboard action and API operation needs",
)
@router.get("/roles", response_model=RolesOut, summary="Roles, lowest first (as GET /auth/roles)")
def list_roles(request: Request) -> RolesOut:
    return request.app.state.roles_answer
