"""The one error type of the forecast package."""

from __future__ import annotations


class ForecastError(ValueError):
    """Forecast inputs that cannot be used; ``errors`` lists ``{"loc": [...], "msg": str}``.

    ``loc`` names the input (``["traffic", 0, "trains_per_day"]``, ``["params", "soil"]``), so
    the service can answer 422 with ``["body", *loc]``.
    """

    def __init__(self, errors: list[dict]):
        self.errors = [{"loc": list(e["loc"]), "msg": str(e["msg"])} for e in errors]
        lines = [
            f"{'.'.join(str(p) for p in e['loc']) or 'forecast'}: {e['msg']}" for e in self.errors
        ]
        super().__init__("invalid forecast input:\n  " + "\n  ".join(lines))


def fail(loc: list, msg: str) -> ForecastError:
    """One-item ``ForecastError``."""
    return ForecastError([{"loc": loc, "msg": msg}])
