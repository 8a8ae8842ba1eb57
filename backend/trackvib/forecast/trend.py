"""The measured trend of the D1 standard deviation of a section, and the model set beside it.

From two or more recordings of a section (``x`` = cumulative tonnage in MGT, or time in
years, at each recording; ``sd_mm`` its D1 SD) fit

* linear:       ``sd = sd0 + rate x``            (least squares on sd)
* exponential:  ``sd = sd0 exp(rate x)``         (least squares on ln sd)

the two common forms of track-geometry degradation against tonnage (the choice of the two
forms is assumed, no single source; both are returned and the engineer picks per section, the
``rms_residual_mm`` helps). ``compare`` puts the measured and the
modelled forecast side by side on one time axis with the difference.

A trend is a weak claim when it rests on few points or is read far beyond them:
``TrendFit.warnings`` names a fit through fewer than ``MIN_POINTS`` distinct ``x`` and a
read more than ``MAX_EXTRAPOLATION`` times the span of its data beyond that span (both
thresholds assumed, trackvib's choice).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from trackvib.forecast.crossing import level_fields, years_to_levels
from trackvib.forecast.errors import ForecastError

KINDS = ("linear", "exponential")
MIN_POINTS = 3  # a trend through fewer distinct x carries a warning (assumed)
MAX_EXTRAPOLATION = 3.0  # read beyond its data by more than this x its span: warning (assumed)


@dataclass(frozen=True)
class TrendFit:
    """A fitted trend ``sd(x)``; ``x_unit`` is "MGT" or "years"."""

    kind: str
    sd0_mm: float
    rate: float  # mm per x_unit (linear) or 1 per x_unit (exponential)
    x_unit: str
    x: tuple[float, ...]
    sd_mm: tuple[float, ...]
    rms_residual_mm: float

    def predict(self, x) -> np.ndarray:
        """Fitted SD at ``x``, mm."""
        x = np.asarray(x, dtype=float)
        if self.kind == "linear":
            return self.sd0_mm + self.rate * x
        return self.sd0_mm * np.exp(self.rate * x)

    def crossing(self, limit: float | None) -> float | None:
        """``x`` at which the fitted SD reaches ``limit`` (closed form); None if it never does
        (not growing and below it), or ``limit`` is None."""
        if limit is None:
            return None
        if self.kind == "linear":
            if self.rate <= 0:
                return None if self.sd0_mm < limit else -math.inf
            return (limit - self.sd0_mm) / self.rate
        if self.rate <= 0:
            return None if self.sd0_mm < limit else -math.inf
        return math.log(limit / self.sd0_mm) / self.rate

    def warnings(self, x_from: float, x_to: float) -> list[str]:
        """What makes the fit weak when read over ``x_from``..``x_to`` (its x unit): fewer
        than ``MIN_POINTS`` distinct points, or a read more than ``MAX_EXTRAPOLATION`` times
        the data's span beyond it."""
        out = []
        n = len(set(self.x))
        if n < MIN_POINTS:
            out.append(
                f"the measured trend is fitted through {n} points (fewer than {MIN_POINTS}): "
                "it is a line through them, not a measured rate"
            )
        lo, hi = min(self.x), max(self.x)
        span = hi - lo
        beyond = max(0.0, x_to - hi, lo - x_from)
        if span > 0 and beyond > MAX_EXTRAPOLATION * span * (1 + 1e-12):
            out.append(
                f"the measured trend is extrapolated {beyond / span:.3g} times the span of "
                f"its data ({span:.3g} {self.x_unit}) beyond it (more than "
                f"{MAX_EXTRAPOLATION:g}): the far years are a guess"
            )
        return out

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "sd0_mm": self.sd0_mm,
            "rate": self.rate,
            "rate_unit": ("mm/" if self.kind == "linear" else "1/") + self.x_unit,
            "x_unit": self.x_unit,
            "x": list(self.x),
            "sd_mm": list(self.sd_mm),
            "rms_residual_mm": self.rms_residual_mm,
        }


def fit_trend(
    x: Sequence[float], sd_mm: Sequence[float], kind: str = "linear", x_unit: str = "MGT"
) -> TrendFit:
    """Least-squares trend of the SD over two or more recordings at distinct ``x``."""
    if kind not in KINDS:
        raise ForecastError([{"loc": ["kind"], "msg": f"kind must be one of {', '.join(KINDS)}"}])
    xa = np.asarray(x, dtype=float)
    ya = np.asarray(sd_mm, dtype=float)
    if xa.ndim != 1 or xa.shape != ya.shape or xa.size < 2:
        raise ForecastError(
            [{"loc": ["recordings"], "msg": "a trend needs two or more recordings (x and sd_mm)"}]
        )
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya))) or np.unique(xa).size < 2:
        raise ForecastError(
            [
                {
                    "loc": ["recordings"],
                    "msg": "the recordings need finite values at two or more distinct x",
                }
            ]
        )
    if kind == "linear":
        rate, sd0 = np.polyfit(xa, ya, 1)
    else:
        if np.any(ya <= 0):
            raise ForecastError(
                [{"loc": ["sd_mm"], "msg": "an exponential trend needs every SD > 0 mm"}]
            )
        rate, ln0 = np.polyfit(xa, np.log(ya), 1)
        sd0 = math.exp(ln0)
    fit = TrendFit(
        kind, float(sd0), float(rate), x_unit, tuple(xa.tolist()), tuple(ya.tolist()), 0.0
    )
    res = float(np.sqrt(np.mean((fit.predict(xa) - ya) ** 2)))
    return TrendFit(kind, fit.sd0_mm, fit.rate, x_unit, fit.x, fit.sd_mm, res)


def fit_trends(
    x: Sequence[float], sd_mm: Sequence[float], x_unit: str = "MGT"
) -> dict[str, TrendFit]:
    """Both kinds: ``{"linear": ..., "exponential": ...}`` (exponential only if every SD > 0)."""
    out = {"linear": fit_trend(x, sd_mm, "linear", x_unit)}
    if np.all(np.asarray(sd_mm, dtype=float) > 0):
        out["exponential"] = fit_trend(x, sd_mm, "exponential", x_unit)
    return out


def years_to_limit(
    fit: TrendFit, limit: float | None, x_now: float, x_per_year: float, horizon_years: float
) -> float | None:
    """Years after ``x_now`` until the fitted SD reaches ``limit`` (closed form): 0 if already
    reached, None beyond ``horizon_years`` or never.
    ``x_per_year``: MGT per year (or 1 for years)."""
    xc = fit.crossing(limit)
    if xc is None:
        return None
    yrs = max(0.0, (xc - x_now) / x_per_year)
    return yrs if yrs <= horizon_years else None


@dataclass(frozen=True)
class Comparison:
    """Measured trend and modelled SD of one section on one time axis (years from now)."""

    section_id: str
    kind: str
    years: np.ndarray
    measured_sd_mm: np.ndarray
    modelled_sd_mm: np.ndarray
    measured_years_to: Mapping[str, float | None]
    modelled_years_to: Mapping[str, float | None]
    warnings: tuple[str, ...] = ()

    @property
    def difference_mm(self) -> np.ndarray:
        """Modelled minus measured SD, mm."""
        return self.modelled_sd_mm - self.measured_sd_mm

    def to_dict(self) -> dict:
        r = lambda a: [round(float(v), 6) for v in a]  # noqa: E731
        diff = {
            lv: (None if a is None or b is None else round(b - a, 4))
            for lv, a, b in (
                (lv, self.measured_years_to[lv], self.modelled_years_to[lv])
                for lv in self.measured_years_to
            )
        }
        return {
            "section_id": self.section_id,
            "kind": self.kind,
            "years": r(self.years),
            "measured_sd_mm": r(self.measured_sd_mm),
            "modelled_sd_mm": r(self.modelled_sd_mm),
            "difference_mm": r(self.difference_mm),
            "measured": level_fields(self.measured_years_to),
            "modelled": level_fields(self.modelled_years_to),
            "difference_years": {f"years_to_{lv}": v for lv, v in diff.items()},
            "warnings": list(self.warnings),
        }


def compare(
    section_id: str,
    fit: TrendFit,
    years,
    modelled_sd_mm,
    limits: Mapping[str, float | None],
    x_now: float,
    x_per_year: float,
) -> Comparison:
    """Measured trend beside a modelled SD forecast.

    ``years`` (from now, i.e. from the last recording) and ``modelled_sd_mm`` are a
    SectionForecast's ``years`` and ``sd_mm``; the trend is evaluated at
    ``x_now + x_per_year * years`` (``x_per_year`` the forecast traffic's MGT per year when the
    trend is against tonnage, 1 when against years).
    """
    if not x_per_year > 0:
        raise ForecastError([{"loc": ["x_per_year"], "msg": "x_per_year must be > 0"}])
    t = np.asarray(years, dtype=float)
    modelled = np.asarray(modelled_sd_mm, dtype=float)
    if modelled.shape != t.shape:
        raise ForecastError(
            [{"loc": ["modelled_sd_mm"], "msg": "one modelled SD per year of the grid"}]
        )
    x_read = x_now + x_per_year * t
    measured = fit.predict(x_read)
    horizon = float(t[-1])
    return Comparison(
        section_id=section_id,
        kind=fit.kind,
        years=t,
        measured_sd_mm=measured,
        modelled_sd_mm=modelled,
        measured_years_to={
            lv: years_to_limit(fit, lim, x_now, x_per_year, horizon) for lv, lim in limits.items()
        },
        modelled_years_to=years_to_levels(t, modelled, limits),
        warnings=tuple(fit.warnings(float(x_read.min()), float(x_read.max()))),
    )
