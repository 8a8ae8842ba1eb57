"""What every accumulation model is: a described spec plus its closed form for constant loading.

Several runs (trains) with different loads are combined by **equivalent cycles at a reference
load** (the strain-hardening / equivalent-number-of-cycles rule, as Li & Selig 1996 treat
changing stress levels (section not checked against the paper here), applied to a steady
traffic mix): at each sleeper the reference pressure is the
largest pressure of the runs with traffic, ``p*``, and one passage of pressure ``p`` counts as
``(p / p*)**k`` passages at ``p*``, ``k`` the model's own load exponent (the exponent that makes
the model's closed form ``f(p) N**b`` invariant: ``k = (d ln f / d ln p) / b``). The settlement
after ``N_i`` cycles of each run is the closed form at ``p*`` and ``N_eq = sum_i N_i (p_i/p*)**k``.
For one run it is the closed form itself; it grows with every added passage (monotone).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from trackvib.forecast.errors import ForecastError

DRIVERS = ("ballast_pressure_kPa", "subgrade_pressure_kPa")  # the study envelopes a model reads


@dataclass(frozen=True)
class Parameter:
    """One model parameter: its value, unit, source (citation with table and page, or "assumed")."""

    name: str
    value: float | str
    unit: str
    source: str
    description: str
    choices: tuple[str, ...] = ()  # for a parameter naming a table row (a soil type)
    # the plausible range (low, high) the uncalibrated band samples (log-uniform), with its
    # source or "assumed"; low == high: held (the model's form); a choice parameter is held
    range: tuple[float, float] | None = None
    range_source: str = ""

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("name", "value", "unit", "source", "description")}
        if self.choices:
            d["choices"] = list(self.choices)
        d["range"] = {
            "low": None if self.range is None else self.range[0],
            "high": None if self.range is None else self.range[1],
            "source": self.range_source,
        }
        return d

    @property
    def varied(self) -> bool:
        """Whether the band samples this parameter (a numeric range with low < high)."""
        return not self.choices and self.range is not None and self.range[0] < self.range[1]


@dataclass(frozen=True)
class ModelSpec:
    """The description of a model, served at GET /api/v1/forecast-models."""

    name: str
    label: str
    kind: str  # "empirical" or "mechanistic"
    driver: str  # which pressure drives it: one of DRIVERS
    formula: str
    description: str
    parameters: tuple[Parameter, ...]
    sources: tuple[str, ...]
    tables: Mapping[str, Mapping[str, Mapping[str, float]]] = field(default_factory=dict)
    combination: str = (
        "equivalent cycles at the largest run pressure, load exponent k (see docs/forecast.md)"
    )
    calibrated: tuple[str, ...] = ()  # the track-specific parameters fitted to recordings

    def defaults(self) -> dict[str, float | str]:
        return {p.name: p.value for p in self.parameters}

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "label": self.label,
            "kind": self.kind,
            "driver": self.driver,
            "formula": self.formula,
            "description": self.description,
            "combination": self.combination,
            "parameters": [p.to_dict() for p in self.parameters],
            "tables": {k: {r: dict(v) for r, v in t.items()} for k, t in self.tables.items()},
            "sources": list(self.sources),
            "calibrated": list(self.calibrated),
        }


@dataclass(frozen=True)
class ForecastModel:
    """A registered model: ``constant_load_mm(p_kPa, N, params)`` is its closed form for a
    constant pressure ``p_kPa`` (broadcast against ``N`` cycles), ``load_exponent(params)`` its
    ``k`` for combining runs."""

    spec: ModelSpec
    constant_load_mm: Callable[[np.ndarray, np.ndarray, Mapping], np.ndarray]
    load_exponent: Callable[[Mapping], float]
    check: Callable[[np.ndarray, Mapping], list[str]] = lambda p, params: []
    # the closed form as a sum of terms: ``coefficients(params)`` (k,) times ``bases(p, N,
    # params)`` (k, ...), the bases depending only on the parameters the band holds (not
    # ``Parameter.varied``) and on the load exponent: what calibration and bands vary. With
    # ``combined_mm`` the bases take the raw (runs, sleepers) pressures and (runs, times)
    # cycles, as ``combined_mm`` does; else the reference pressure and the equivalent cycles
    coefficients: Callable[[Mapping], np.ndarray] | None = None
    bases: Callable[[np.ndarray, np.ndarray, Mapping], np.ndarray] | None = None
    # a model with its own rule for several runs (varandas): (runs, sleepers) pressures,
    # (runs, times) cycles, params -> (sleepers, times); None: equivalent cycles
    combined_mm: Callable[[np.ndarray, np.ndarray, Mapping], np.ndarray] | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    def params(self, overrides: Mapping | None = None) -> dict[str, float | str]:
        """The parameter values: defaults with ``overrides`` (ForecastError naming a bad one)."""
        out = self.spec.defaults()
        errors = []
        by_name = {p.name: p for p in self.spec.parameters}
        for k, v in (overrides or {}).items():
            p = by_name.get(k)
            if p is None:
                errors.append(
                    {"loc": ["params", k], "msg": f"model {self.name!r} has no parameter {k!r}"}
                )
            elif p.choices:
                if v not in p.choices:
                    errors.append(
                        {"loc": ["params", k], "msg": f"{k} must be one of {', '.join(p.choices)}"}
                    )
                else:
                    out[k] = v
            elif (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not np.isfinite(v)
                or v <= 0
            ):
                errors.append({"loc": ["params", k], "msg": f"{k} must be a number > 0 ({p.unit})"})
            else:
                out[k] = float(v)
        if errors:
            raise ForecastError(errors)
        return out

    def settlement_mm(self, pressure_kPa, cycles, params: Mapping | None = None) -> np.ndarray:
        """Settlement per sleeper and time, mm.

        ``pressure_kPa``: (runs, sleepers) one passage's peak pressure of the model's driver;
        ``cycles``: (runs, times) load cycles of each run up to each time.
        Returns (sleepers, times).
        """
        values = self.params(params)
        p, n = self._inputs(pressure_kPa, cycles)
        if self.combined_mm is not None:
            return self.combined_mm(p, n, values)
        p_ref, n_eq = equivalent_cycles(p, n, self.load_exponent(values))
        return self.constant_load_mm(p_ref[:, None], n_eq, values)

    def terms(
        self, pressure_kPa, cycles, params: Mapping | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The settlement as ``sum_k coefficients[k] * bases[k]``: ``(coefficients (k,),
        bases (k, sleepers, times))``, mm; the sum is ``settlement_mm`` (tested)."""
        if self.coefficients is None or self.bases is None:
            raise ForecastError([{"loc": ["model"], "msg": f"{self.name!r} has no terms"}])
        values = self.params(params)
        p, n = self._inputs(pressure_kPa, cycles)
        if self.combined_mm is not None:
            bases = self.bases(p, n, values)
        else:
            p_ref, n_eq = equivalent_cycles(p, n, self.load_exponent(values))
            bases = self.bases(p_ref[:, None], n_eq, values)
        return (
            np.asarray(self.coefficients(values), dtype=float),
            np.asarray(bases, dtype=float),
        )

    def _inputs(self, pressure_kPa, cycles) -> tuple[np.ndarray, np.ndarray]:
        """The (runs, sleepers) pressures and (runs, times) cycles, checked."""
        p = np.atleast_2d(np.asarray(pressure_kPa, dtype=float))
        n = np.atleast_2d(np.asarray(cycles, dtype=float))
        if p.shape[0] != n.shape[0]:
            raise ForecastError(
                [{"loc": ["cycles"], "msg": "one row of cycles per run of pressures"}]
            )
        if not np.all(np.isfinite(p)) or np.any(p < 0):
            raise ForecastError(
                [{"loc": [self.spec.driver], "msg": "pressures must be finite and >= 0 kPa"}]
            )
        return p, n


def equivalent_cycles(
    pressure_kPa: np.ndarray, cycles: np.ndarray, k: float
) -> tuple[np.ndarray, np.ndarray]:
    """Reference pressure per sleeper (the largest of the runs with traffic) and equivalent
    cycles there.

    ``pressure_kPa`` (runs, sleepers), ``cycles`` (runs, times) -> ``p*`` (sleepers,),
    ``N_eq`` (sleepers, times) with ``N_eq = sum_i N_i (p_i / p*)**k``.
    """
    active = cycles.max(axis=1) > 0  # runs without traffic neither settle nor set the reference
    p_ref = np.where(active[:, None], pressure_kPa, 0.0).max(axis=0)
    safe = np.where(p_ref > 0, p_ref, 1.0)
    weight = np.where((p_ref > 0) & active[:, None], np.minimum(pressure_kPa / safe, 1.0) ** k, 0.0)
    return p_ref, weight.T @ cycles
