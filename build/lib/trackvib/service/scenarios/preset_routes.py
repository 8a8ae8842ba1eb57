from __future__ import annotations

from typing import Any

from fastapi import APIRouter
from sqlalchemy import select

from trackvib.service.api.deps import AS_VIEWER, SessionDep, error
from trackvib.service.core import solver_adapter
from trackvib.service.core.models import LimitSetRow
from trackvib.service.limits.schemas import LimitSetOut

router = APIRouter(tags=["presets"], dependencies=AS_VIEWER)


@router.get(
    "/presets",
    summary="Vehicle and track presets (with parameters), irregularity spectra and limit sets",
)
def get_presets(session: SessionDep) -> dict[str, Any]:
    """``vehicles`` and ``tracks`` (name -> description, source, parameters), ``spectra``
    (``[{"name", "label", "family", "default_min_wavelength_m", "default_max_wavelength_m"}]``
    in the solver's order), ``choices`` (the parameters that take a name: ``{"beam": [...],
    "tread": [...]}``), ``run_in_profiles`` (what a study window meets beyond its recording:
    ``[{"name", "label", "default"}]``) and ``limit_sets``."""
    try:
        data = solver_adapter.presets()
        spectra = solver_adapter.spectra()
    except Exception as err:
        raise error(
            503,
            f"solver presets unavailable: {type(err).__name__}: {err}",
            type_="solver_unavailable",
        ) from err
    rows = session.scalars(
        select(LimitSetRow).order_by(LimitSetRow.is_default.desc(), LimitSetRow.name)
    ).all()
    return {
        "vehicles": data.get("vehicles", {}),
        "tracks": data.get("tracks", {}),
        "spectra": spectra,
        "choices": data.get("choices", {}),
        "run_in_profiles": solver_adapter.run_in_profile_choices(),
        "limit_sets": [LimitSetOut.model_validate(r) for r in rows],
    }
