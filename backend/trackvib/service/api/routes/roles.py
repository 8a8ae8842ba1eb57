"""GET /roles: the roles of service/auth/roles.py, lowest first (the dashboard's user screen
offers these; none is retyped in the page)."""

from __future__ import annotations

from fastapi import APIRouter

from trackvib.service.api.deps import AS_VIEWER
from trackvib.service.auth.roles import ROLES
from trackvib.service.auth.schemas import RolesOut

router = APIRouter(tags=["users"], dependencies=AS_VIEWER)


@router.get("/roles", response_model=RolesOut, summary="Roles, lowest first")
def list_roles() -> RolesOut:
    return RolesOut(items=list(ROLES))
