"""The formation presets (issue 21 item 1): soil, strength and support stiffness from one
source, for the line editor."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from trackvib.forecast.formations import formations_to_dict
from trackvib.service.api.deps import AS_VIEWER
from trackvib.service.lines.schemas import FormationsOut

router = APIRouter(tags=["lines"], dependencies=AS_VIEWER)


@router.get(
    "/formations",
    response_model=FormationsOut,
    summary="Formation presets: soil type, static strength, layer and subgrade stiffness, sourced",
)
def formations() -> dict[str, Any]:
    """``items``: one preset each (``name``, ``label``, ``soil``, ``static_strength_kPa``,
    ``layer_thickness_m``, ``stiffness_N_per_m``, their ranges and ``sources`` per field);
    ``stiffness_formula`` how the stiffness follows from the modulus; ``sources``."""
    return formations_to_dict()
