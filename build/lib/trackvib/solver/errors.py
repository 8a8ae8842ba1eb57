"""Errors raised by the solver: invalid scenarios and failed runs."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario that cannot be run; ``errors`` lists ``{"loc": [...], "msg": str}`` items."""

    def __init__(self, errors: list[dict]):
        self.errors = [{"loc": list(e["loc"]), "msg": str(e["msg"])} for e in errors]
        lines = [
            f"{'.'.join(str(p) for p in e['loc']) or 'scenario'}: {e['msg']}" for e in self.errors
        ]
        super().__init__("invalid scenario:\n  " + "\n  ".join(lines))


class ErrorList:
    """Collects ``{"loc", "msg"}`` errors so that one pass reports every problem found."""

    def __init__(self):
        self.items: list[dict] = []

    def add(self, loc, msg):
        self.items.append({"loc": list(loc), "msg": msg})

    def raise_if_any(self):
        if self.items:
            raise ScenarioError(self.items)


class SolverError(RuntimeError):
    """A run that failed numerically; says when (``time_s``) and where (``position_m``)."""

    def __init__(self, message: str, time_s: float | None = None, position_m: float | None = None):
        self.time_s = time_s
        self.position_m = position_m
        where = []
        if time_s is not None:
            where.append(f"t = {time_s:.6g} s")
        if position_m is not None:
            where.append(f"leading wheel at x = {position_m:.3f} m")
        super().__init__(message + (f" ({', '.join(where)})" if where else ""))
