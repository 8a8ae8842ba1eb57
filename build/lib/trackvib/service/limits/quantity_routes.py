from __future__ import annotations

from fastapi import APIRouter

from trackvib.service.api.deps import AS_VIEWER
from trackvib.service.limits.checks import quantities_catalogue
from trackvib.service.limits.schemas import OutputsOut, QuantitiesOut
from trackvib.solver.outputs import outputs_catalogue

router = APIRouter(tags=["limit sets"], dependencies=AS_VIEWER)


@router.get(
    "/quantities",
    response_model=QuantitiesOut,
    summary="The threshold quantities a limit set can hold, and the level names",
)
def list_quantities() -> dict:
    return quantities_catalogue()


@router.get(
    "/outputs",
    response_model=OutputsOut,
    summary="The solver's per-section outputs: key, unit, envelope, max or min, label, channel",
)
def list_outputs() -> dict:
    return outputs_catalogue()
