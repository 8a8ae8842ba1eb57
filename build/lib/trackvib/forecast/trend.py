"""The measured trend of the D1 standard deviation of a section, and the model set beside it.

From two or more recordings of a section (``x`` = cumulative tonnage in MGT, or time in
years, at each recording; ``sd_mm`` its D1 SD) fit

* linear:       ``sd = sd0 + rate x``            (least squares on sd)
* exponential:  ``sd = sd0 exp(rate x)``         (least squares on ln sd)

the two common forms of track-geometry degradation against tonnage (the choice of the two
forms is assumed, no single source; both are returned and the engineer picks per section, the
``rms_residual_mm`` helps). ``compare`` puts the measured and the
modelled forecast side by side on one time axis with the difference.

**Band** (issue 21: every year has its band): with three or more distinct ``x`` the fit's
two parameters (``sd0`` and ``rate``, or ``ln sd0`` and ``rate`` for the exponential) have the
least-squares covariance ``s**2 (X^T X)**-1``, ``s**2`` the residual variance over ``n - 2``
degrees of freedom; ``BAND_SAMPLES`` seeded draws of them give the p10, p50 and p90 of the
years to each level (``TrendFit.band``). Through two points the line is exact and has no
covariance: the band is None and ``band_note`` says why.

A trend is a weak claim when it rests on few points or is read far beyond them:
``TrendFit.warnings`` names a fit through fewer than ``MIN_POINTS`` distinct ``x`` and a
read more than ``MAX_EXTRAPOLATION`` times the span of its data beyond that span (both
thresholds assumed, trackvib's choice).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from trackvib.forecast.crossing import level_fields, years_to_levels
from trackvib.forecast.errors import ForecastError

KINDS = ("linear", "exponential")
MIN_POINTS = 3  # a trend through fewer distinct x carries a warning (assumed)
MAX_EXTRAPOLATION = 3.0  # read beyond its data by more than this x its span: warning (assumed)
BAND_SAMPLES = 400  # draws of the fit's parameters for the band of its years (assumed)
QUANTILES = {"p10": 0.10, "p50": 0.50, "p90": 0.90}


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
    # covariance of (sd0, rate), or (ln sd0, rate) when exponential; None through two points
    cov: tuple[tuple[float, float], tuple[float, float]] | None = None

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

    def band_note(self) -> str | None:
        """Why the years of this fit have no band (None: they have one)."""
        if self.cov is not None:
            return None
        n = len(set(self.x))
        return (
            f"no band: the trend is a line through {n} points, it has no residual to give "
            f"its parameters an uncertainty (a band needs {MIN_POINTS} or more dates)"
        )

    def band(
        self,
        limit: float | None,
        x_now: float,
        x_per_year: float,
        horizon_years: float,
        samples: int = BAND_SAMPLES,
        seed: int = 0,
    ) -> dict[str, float | None]:
        """``{"p10", "p50", "p90"}`` of the years to ``limit`` over ``samples`` seeded draws of
        the fit's parameters (as :func:`years_to_limit`; None: beyond the horizon); every
        value None without a covariance or a limit."""
        if self.cov is None or limit is None:
            return dict.fromkeys(QUANTILES)
        centre = [self.sd0_mm if self.kind == "linear" else math.log(self.sd0_mm), self.rate]
        rng = np.random.default_rng(seed)
        a, b = rng.multivariate_normal(centre, np.asarray(self.cov), size=samples).T
        target = limit if self.kind == "linear" else math.log(limit)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = np.where(b > 0, (target - a) / b, np.where(a >= target, -np.inf, np.inf))
        years = np.maximum(0.0, (xc - x_now) / x_per_year)
        years = np.where(years <= horizon_years, years, np.inf)
        q = {k: float(np.quantile(years, v, method="inverted_cdf")) for k, v in QUANTILES.items()}
        return {k: (round(v, 4) if np.isfinite(v) else None) for k, v in q.items()}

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
    return replace(fit, rms_residual_mm=res, cov=_covariance(xa, ya, fit))


def _covariance(xa: np.ndarray, ya: np.ndarray, fit: TrendFit):
    """Least-squares covariance of the fit's (intercept, rate) in the space it was fitted in
    (sd, or ln sd): ``s**2 (X^T X)**-1`` with ``n - 2`` degrees of freedom; None when there
    are fewer than three distinct x (no residual)."""
    if np.unique(xa).size < MIN_POINTS:
        return None
    y = ya if fit.kind == "linear" else np.log(ya)
    centre = fit.sd0_mm if fit.kind == "linear" else math.log(fit.sd0_mm)
    resid = y - (centre + fit.rate * xa)
    s2 = float(resid @ resid) / (xa.size - 2)
    design = np.column_stack([np.ones_like(xa), xa])
    c = s2 * np.linalg.inv(design.T @ design)
    return ((float(c[0, 0]), float(c[0, 1])), (float(c[1, 0]), float(c[1, 1])))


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
    # {level: {"p10", "p50", "p90"}}: the trend's band (TrendFit.band) and the model's
    measured_band: Mapping[str, Mapping[str, float | None]] = field(default_factory=dict)
    modelled_band: Mapping[str, Mapping[str, float | None]] = field(default_factory=dict)
    band_note: str | None = None  # why the measured years have no band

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
            "measured": {**level_fields(self.measured_years_to), **_bands(self.measured_band)},
            "modelled": {**level_fields(self.modelled_years_to), **_bands(self.modelled_band)},
            "measured_band_note": self.band_note,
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
    modelled_band: Mapping[str, Mapping[str, float | None]] | None = None,
) -> Comparison:
    """Measured trend beside a modelled SD forecast, each year with its band: the trend's
    from its fit (``TrendFit.band``), the model's as given (``modelled_band``, the
    SectionForecast's ``band``).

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
        measured_band={
            lv: fit.band(lim, x_now, x_per_year, horizon) for lv, lim in limits.items()
        },
        modelled_band=dict(modelled_band or {}),
        band_note=fit.band_note(),
    )


def _bands(band: Mapping[str, Mapping[str, float | None]]) -> dict[str, float | None]:
    """``{"years_to_<level>_<q>": value}`` of a ``{level: {q: value}}`` band."""
    return {
        f"years_to_{lv}_{q}": (None if v is None else round(v, 4))
        for lv, qs in band.items()
        for q, v in qs.items()
    }
