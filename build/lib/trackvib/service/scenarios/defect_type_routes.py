"""The solver's defect types with the JSON schema of each, for the scenario form."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from trackvib.service.api.deps import AS_VIEWER, error
from trackvib.service.core import solver_adapter

router = APIRouter(tags=["scenarios"], dependencies=AS_VIEWER)


@router.get(
    "/defect-types",
    summary="Defect types a scenario's `defects` may hold, each with its JSON schema",
    operation_id="list_defect_types",
)
def defect_types() -> dict[str, Any]:
    """``items``: one entry per defect type, in the solver's registry order: ``type`` (the
    ``type`` tag of a scenario defect), ``label``, ``description`` and ``schema`` (the JSON
    schema of that defect's fields, with units in the descriptions)."""
    try:
        items = solver_adapter.defect_types()
    except Exception as err:
        raise error(
            503,
            f"solver defect types unavailable: {type(err).__name__}: {err}",
            type_="solver_unavailable",
        ) from err
    return {"items": items}
