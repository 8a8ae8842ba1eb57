"""The API's router assembly: every feature's routers, in the order the OpenAPI lists them.

A REST resource lives in its feature folder (``service/<feature>/routes.py``); adding one means
adding its router here (see docs/architecture.md, "Where a change goes")."""

from __future__ import annotations

from fastapi import APIRouter

from trackvib.service.alerts import routes as alerts
from trackvib.service.alerts import status_routes as statuses
from trackvib.service.audit import routes as audit
from trackvib.service.auth import role_routes as roles
from trackvib.service.auth import routes as auth
from trackvib.service.auth import user_routes as users
from trackvib.service.calibrations import routes as calibrations
from trackvib.service.core import health_routes as health
from trackvib.service.forecasts import formation_routes as formations
from trackvib.service.forecasts import routes as forecasts
from trackvib.service.jobs import routes as jobs
from trackvib.service.limits import quantity_routes as quantities
from trackvib.service.limits import routes as limit_sets
from trackvib.service.lines import routes as lines
from trackvib.service.lines import section_routes as sections
from trackvib.service.measurements import routes as measurements
from trackvib.service.recordings import routes as recordings
from trackvib.service.scenarios import defect_type_routes as defect_types
from trackvib.service.scenarios import preset_routes as presets
from trackvib.service.scenarios import routes as scenarios
from trackvib.service.studies import report_routes as reports
from trackvib.service.studies import routes as studies


def api_routers() -> list[APIRouter]:
    """Every router of the API, in the OpenAPI's order."""
    modules = (
        health,
        auth,
        users,
        roles,
        presets,
        scenarios,
        jobs,
        studies,
        reports,
        sections,
        alerts,
        limit_sets,
        audit,
        quantities,
        statuses,
        defect_types,
        lines,
        formations,
        recordings,
        measurements,
        calibrations,
        forecasts,
    )
    return [m.router for m in modules] + [studies.history_router]
