"""The accumulation models: ``MODELS`` is the one list (served at GET /api/v1/forecast-models).

Add a model: a module with ``SPEC`` (base.ModelSpec), its closed form, its load exponent and
``MODEL = ForecastModel(...)``, and one entry here.
"""

from __future__ import annotations

from trackvib.forecast.errors import ForecastError
from trackvib.forecast.models import li_selig, shenton, varandas
from trackvib.forecast.models.base import DRIVERS, ForecastModel, ModelSpec, Parameter

MODELS: dict[str, ForecastModel] = {
    m.name: m for m in (shenton.MODEL, li_selig.MODEL, varandas.MODEL)
}


def get_model(name: str) -> ForecastModel:
    """The registered model called ``name``; ForecastError at ``["model"]`` otherwise."""
    try:
        return MODELS[name]
    except (KeyError, TypeError):
        raise ForecastError(
            [{"loc": ["model"], "msg": f"unknown model {name!r}; one of {', '.join(MODELS)}"}]
        ) from None


def models_to_dict() -> dict:
    """``{"items": [spec.to_dict(), ...]}`` for GET /api/v1/forecast-models."""
    return {"items": [m.spec.to_dict() for m in MODELS.values()]}


__all__ = [
    "DRIVERS",
    "MODELS",
    "ForecastModel",
    "ModelSpec",
    "Parameter",
    "get_model",
    "models_to_dict",
]
