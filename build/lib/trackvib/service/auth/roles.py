"""Roles, lowest first. Each role can do everything the ones before it can."""

from __future__ import annotations

from typing import Literal

ROLES: tuple[str, ...] = ("viewer", "engineer", "admin")
Role = Literal["viewer", "engineer", "admin"]


# The dashboard's actions, each with the API operations ("METHOD /path" under /api/v1) it stands
# for. The role an action needs is not written here: it is read from those routes' own role
# checks (api/auth/role_routes.py) and served by GET /auth/roles; the app refuses to start when an
# operation named here does not exist or the operations of one action need different roles.
ACTIONS: dict[str, tuple[str, ...]] = {
    "validate": ("POST /scenarios/validate",),  # it runs the solver's checks
    "submit": (
        "POST /jobs",
        "POST /studies",
        "POST /studies/{study_id}/forecast",
        "POST /lines",
        "PUT /lines/{line_id}",
        "POST /lines/{line_id}/recordings",
        "DELETE /recordings/{recording_id}",
        "POST /lines/{line_id}/measurements",
        "DELETE /measurements/{measurement_id}",
        "POST /lines/{line_id}/calibrations",
        "POST /calibrations/{calibration_id}/apply",
    ),
    "cancel": ("POST /jobs/{job_id}/cancel", "POST /studies/{study_id}/cancel"),
    "acknowledge": ("POST /alerts/{alert_id}/acknowledge",),
    "resolve": ("POST /alerts/{alert_id}/resolve",),
    "recheck": ("POST /jobs/{job_id}/recheck",),
    "editLimits": ("POST /limit-sets", "PUT /limit-sets/{name}", "DELETE /limit-sets/{name}"),
    "deleteJob": ("DELETE /jobs/{job_id}", "DELETE /studies/{study_id}"),
    "archiveLine": ("POST /lines/{line_id}/archive", "POST /lines/{line_id}/unarchive"),
    "manageUsers": (
        "GET /users",
        "POST /users",
        "POST /users/{name}/role",
        "POST /users/{name}/disable",
        "POST /users/{name}/enable",
        "GET /tokens",
        "POST /tokens",
        "POST /tokens/{token_id}/revoke",
    ),
    "viewAudit": ("GET /audit",),
}


def rank(role: str) -> int:
    """Position of ``role`` in ``ROLES``; ValueError for an unknown role."""
    try:
        return ROLES.index(role)
    except ValueError:
        raise ValueError(f"unknown role {role!r}: one of {', '.join(ROLES)}") from None


def at_least(role: str, needed: str) -> bool:
    """True when ``role`` may do what ``needed`` may."""
    return rank(role) >= rank(needed)
