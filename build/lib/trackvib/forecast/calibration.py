"""Calibration of a model's track-specific parameters to a section's recorded SD, and bands.

The SD of a section is a closed form of the model's coefficients (``ForecastModel.terms``):
with ``B_k`` the model's bases per sleeper and time and ``D1(B_k)`` their D1-band parts,

    sd(t)**2 = sd0**2 + c' C(t) c + (r c . m(t))**2

``C(t)`` the covariance over the section's sleepers of the ``D1(B_k)`` (the D1 SD of the
modelled profile), ``m(t)`` the section mean of the ``B_k`` (the mean settlement, whose
``r = differential_ratio`` part is the random sleeper-to-sleeper settlement, see
``models/differential.py``) and ``sd0`` the SD before the settlement counted from the origin.

**Calibration** (``calibrate``): ``scipy.optimize.least_squares`` (trust-region reflective,
with bounds) on the relative residuals ``(sd_model - sd_recorded) / sd_recorded`` of the
recordings, over the logarithms of the model's ``spec.calibrated`` parameters (bounds a tenth
of the parameter's range low to ten times its high) and of ``sd0`` when there are at least
two more recordings than parameters (else ``sd0`` is the section's first recorded SD). A
section needs recordings on one more date than the parameters (the first sets ``sd0``). The
covariance of the fitted logarithms is ``s**2 (J'J)**-1`` with ``J`` the Jacobian at the
optimum and ``s**2`` the residual variance ``SSR / (n - p)``, at least ``NOISE_REL**2`` (the
repeatability of a recorded SD, 5 %, assumed: with one or two degrees of freedom the residuals
alone cannot tell the scatter). Standard errors of the parameters follow by the delta method
(``value x std of its logarithm``).

**Bands** (``band_years``): the years to each level of many parameter samples (seeded):
for a calibrated section the fitted logarithms drawn from their normal distribution with that
covariance; otherwise each varied parameter (``Parameter.varied``) drawn log-uniformly over its
``range`` (scaled by the value used over the default, so an override moves the band with it;
independent draws, assumed). ``p10``/``p50``/``p90`` are the samples' 10/50/90 % quantiles
(a sample not reaching the level within the horizon counts as later than any that does; a
quantile there is None).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from trackvib.forecast.models import ForecastModel

NOISE_REL = 0.05  # assumed repeatability of a recording's SD (relative): floor of the scale
BAND_SAMPLES = 200  # issue 21: at least 200 samples
QUANTILES = {"p10": 0.1, "p50": 0.5, "p90": 0.9}
SD0 = "sd0_mm"  # the fitted starting SD's name among the calibration's parameters
BOUND_FACTOR = 10.0  # bounds: range low / 10 to range high x 10 (assumed)
SD0_MIN_MM = 1e-3


@dataclass(frozen=True)
class SectionBasis:
    """A section's basis statistics at some times: ``mean`` (k, times) the section mean of
    each basis, ``cov`` (k, k, times) the covariance over its sleepers of their D1 parts."""

    mean: np.ndarray
    cov: np.ndarray

    def variance(self, coefs: np.ndarray, ratio: np.ndarray | float) -> np.ndarray:
        """``c' C c + (r c . m)**2`` (mm^2): per time for ``coefs`` (k,), per sample and time
        for ``coefs`` (samples, k) with ``ratio`` (samples,)."""
        c = np.atleast_2d(coefs)
        r = np.broadcast_to(np.asarray(ratio, dtype=float), (c.shape[0],))
        profile = np.einsum("sk,klt,sl->st", c, self.cov, c)
        mean = c @ self.mean
        out = np.maximum(profile, 0.0) + (r[:, None] * mean) ** 2
        return out[0] if np.ndim(coefs) == 1 else out

    def mean_mm(self, coefs: np.ndarray) -> np.ndarray:
        return np.asarray(coefs) @ self.mean

    def at(self, idx) -> SectionBasis:
        return SectionBasis(self.mean[:, idx], self.cov[:, :, idx])


def section_basis(bases: np.ndarray, bases_d1: np.ndarray, inside: np.ndarray) -> SectionBasis:
    """From the bases (k, sleepers, times) and their D1 parts over the sleepers ``inside``
    (population covariance, as ``numpy.std``)."""
    d = bases_d1[:, inside, :]
    d = d - d.mean(axis=1, keepdims=True)
    cov = np.einsum("knt,lnt->klt", d, d) / d.shape[1]
    return SectionBasis(bases[:, inside, :].mean(axis=1), cov)


@dataclass(frozen=True)
class Group:
    """One section's recordings for a fit: its basis at the recordings' times and the SDs."""

    section_id: str
    basis: SectionBasis
    sd_mm: np.ndarray


@dataclass(frozen=True)
class Calibration:
    """The outcome of a fit (``calibrated`` False: ``why_not`` says why, the defaults stay)."""

    calibrated: bool
    why_not: str | None
    recordings_used: int
    values: Mapping[str, float | str]  # every model parameter, the fitted ones replaced
    sd0_mm: Mapping[str, float] = field(default_factory=dict)  # per section id
    names: tuple[str, ...] = ()  # the fitted logarithms' names (model parameters, then sd0)
    x: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    residual_rms_mm: float | None = None

    def std_errors(self) -> dict[str, float]:
        """Delta method: value x standard deviation of its logarithm."""
        sd = np.sqrt(np.clip(np.diag(self.cov), 0.0, None))
        return {n: float(np.exp(x) * s) for n, x, s in zip(self.names, self.x, sd, strict=True)}

    def to_dict(self) -> dict:
        """``{"calibrated", "why_not"?, "recordings_used", "parameters": {name: {"value",
        "std_error"}}, "residual_rms_mm"}``."""
        out: dict = {"calibrated": self.calibrated}
        if self.why_not:
            out["why_not"] = self.why_not
        errs = self.std_errors()
        out["recordings_used"] = self.recordings_used
        out["parameters"] = {
            n: {"value": _round(float(np.exp(x))), "std_error": _round(errs[n])}
            for n, x in zip(self.names, self.x, strict=True)
        }
        out["residual_rms_mm"] = (
            None if self.residual_rms_mm is None else _round(self.residual_rms_mm)
        )
        return out

    def draw(
        self, model: ForecastModel, n: int, seed: int, section_id: str
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``n`` samples from the fit: coefficients (n, k), ratio (n,) and sd0 (n,) of the
        section ``section_id``."""
        rng = np.random.default_rng(seed)
        xs = rng.multivariate_normal(self.x, self.cov, size=n, method="eigh")
        coefs, ratios = [], []
        for row in xs:
            vals = dict(self.values)
            vals.update({k: float(np.exp(v)) for k, v in zip(self.names, row, strict=True)})
            coefs.append(model.coefficients(vals))
            ratios.append(float(vals["differential_ratio"]))
        if SD0 in self.names:
            sd0 = np.exp(xs[:, self.names.index(SD0)])
        else:
            sd0 = np.full(n, self.sd0_mm[section_id])
        return np.asarray(coefs), np.asarray(ratios), sd0


def uncalibrated(model: ForecastModel, values: Mapping, why_not: str, used: int) -> Calibration:
    return Calibration(False, why_not, used, dict(values))


def _why_not(model: ForecastModel, names: list[str], groups: Sequence[Group]) -> str | None:
    """Why the groups cannot be fitted (nothing to fit, too few dates, an SD of 0), or None."""
    if not names or model.coefficients is None:
        return f"model {model.name!r} has nothing to calibrate"
    need = len(names) + 1  # the first date sets sd0 (nothing has settled since the origin)
    if any(g.sd_mm.size < need for g in groups):
        return (
            f"needs recordings on at least {need} dates covering the section "
            f"({', '.join(names)} fitted), has {min(g.sd_mm.size for g in groups)}"
        )
    if any(np.any(g.sd_mm <= 0) for g in groups):
        return "a recorded SD of 0 mm cannot be fitted"
    return None


def _start_and_bounds(
    model: ForecastModel,
    values: Mapping,
    names: list[str],
    groups: Sequence[Group],
    fit_sd0: bool,
) -> tuple[list[float], np.ndarray, np.ndarray]:
    """The start (the values used) and the bounds of the fitted logarithms, sd0 last."""
    by_name = {p.name: p for p in model.spec.parameters}
    lo = [np.log(by_name[k].range[0] / BOUND_FACTOR) for k in names]
    hi = [np.log(by_name[k].range[1] * BOUND_FACTOR) for k in names]
    x0 = [np.log(float(values[k])) for k in names]
    if fit_sd0:
        g = groups[0]
        lo.append(np.log(SD0_MIN_MM))
        hi.append(np.log(10.0 * float(g.sd_mm.max())))
        x0.append(np.log(float(g.sd_mm[0])))
    return x0, np.array(lo), np.array(hi)


def _sd_of(
    model: ForecastModel,
    values: Mapping,
    names: list[str],
    groups: Sequence[Group],
    fit_sd0: bool,
):
    """``(x -> [sd (mm) per recording of each group])`` and ``(x -> {section id: sd0})`` for
    the fitted logarithms ``x``."""
    first = {g.section_id: float(g.sd_mm[0]) for g in groups}
    ratio = float(values["differential_ratio"])

    def sd0_of(x: np.ndarray) -> dict[str, float]:
        return {
            gr.section_id: (float(np.exp(x[-1])) if fit_sd0 else first[gr.section_id])
            for gr in groups
        }

    def model_sd(x: np.ndarray) -> list[np.ndarray]:
        vals = {**values, **{k: float(np.exp(v)) for k, v in zip(names, x, strict=False)}}
        c = model.coefficients(vals)
        out = []
        for gr in groups:
            sd0 = float(np.exp(x[-1])) if fit_sd0 else first[gr.section_id]
            out.append(np.sqrt(sd0**2 + gr.basis.variance(c, ratio)))
        return out

    return model_sd, sd0_of


def _best_of_starts(residuals, x0: list[float], lo_a: np.ndarray, hi_a: np.ndarray, n_names: int):
    """The lowest-cost ``least_squares`` fit from three starts (the model parameters' logs
    shifted by 0, -1.5 and +1.5; sd0 not shifted)."""
    n_sd0 = len(x0) - n_names
    best = None
    for shift in (0.0, -1.5, 1.5):  # a few starts (the N**0.2 and N terms trade off)
        start = np.clip(np.array(x0) + np.r_[[shift] * n_names, [0.0] * n_sd0], lo_a, hi_a)
        start = np.minimum(np.maximum(start, lo_a + 1e-9), hi_a - 1e-9)
        res = least_squares(residuals, start, bounds=(lo_a, hi_a), method="trf", x_scale=1.0)
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    return best


def _covariance(best, n: int) -> np.ndarray | None:
    """``s**2 (J'J)**-1`` of the fitted logarithms (s**2 at least ``NOISE_REL**2``), None when
    J'J is singular."""
    jac = best.jac
    jtj = jac.T @ jac
    p = jtj.shape[0]
    if np.linalg.matrix_rank(jtj, tol=1e-10 * max(1.0, float(np.abs(jtj).max()))) < p:
        return None
    ssr = float(best.fun @ best.fun)
    s2 = max(ssr / (n - p) if n > p else 0.0, NOISE_REL**2)
    return s2 * np.linalg.inv(jtj)


def calibrate(model: ForecastModel, values: Mapping, groups: Sequence[Group]) -> Calibration:
    """Fit the model's ``spec.calibrated`` parameters to the groups' recorded SDs (one
    section: per section; several: one set for the line, each section with its first SD as
    sd0). See the module docstring."""
    names = list(model.spec.calibrated)
    n = int(sum(g.sd_mm.size for g in groups))
    why_not = _why_not(model, names, groups)
    if why_not is not None:
        return uncalibrated(model, values, why_not, n)
    fit_sd0 = len(groups) == 1 and n >= len(names) + 2
    x0, lo_a, hi_a = _start_and_bounds(model, values, names, groups, fit_sd0)
    model_sd, sd0_of = _sd_of(model, values, names, groups, fit_sd0)

    def residuals(x: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [(s - gr.sd_mm) / gr.sd_mm for s, gr in zip(model_sd(x), groups, strict=True)]
        )

    best = _best_of_starts(residuals, x0, lo_a, hi_a, len(names))
    cov = _covariance(best, n)
    if cov is None:
        return uncalibrated(
            model,
            values,
            f"the recordings do not determine {', '.join(names)} (singular Jacobian)",
            n,
        )
    fitted = dict(values)
    fitted.update({k: float(np.exp(v)) for k, v in zip(names, best.x, strict=False)})
    abs_res = np.concatenate(
        [s - gr.sd_mm for s, gr in zip(model_sd(best.x), groups, strict=True)]
    )
    return Calibration(
        calibrated=True,
        why_not=None,
        recordings_used=n,
        values=fitted,
        sd0_mm=sd0_of(best.x),
        names=(*names, *([SD0] if fit_sd0 else [])),
        x=np.asarray(best.x, dtype=float),
        cov=cov,
        residual_rms_mm=float(np.sqrt(np.mean(abs_res**2))),
    )


def draw_ranges(
    model: ForecastModel, values: Mapping, n: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` samples of the coefficients (n, k) and the ratio (n,) with each varied
    parameter log-uniform over its range x (value used / default)."""
    rng = np.random.default_rng(seed)
    varied = [p for p in model.spec.parameters if p.varied]
    u = rng.random((n, len(varied)))
    coefs, ratios = [], []
    for row in u:
        vals = dict(values)
        for p, ui in zip(varied, row, strict=True):
            scale = float(values[p.name]) / float(p.value)
            lo, hi = np.log(p.range[0] * scale), np.log(p.range[1] * scale)
            vals[p.name] = float(np.exp(lo + ui * (hi - lo)))
        coefs.append(model.coefficients(vals))
        ratios.append(float(vals["differential_ratio"]))
    return np.asarray(coefs), np.asarray(ratios)


def band_years(
    t: np.ndarray,
    basis: SectionBasis | Sequence[SectionBasis],
    coefs: np.ndarray,
    ratios: np.ndarray,
    sd0_mm: np.ndarray,
    limits: Mapping[str, float | None],
) -> dict[str, dict[str, float | None]]:
    """``{level: {"p10", "p50", "p90"}}``: quantiles of the samples' years to each level on
    the time grid ``t`` (linear interpolation between samples, as ``crossing_time``). With
    several bases (a probabilistic study's samples' pressures), draw ``i`` takes basis
    ``i mod len(basis)``."""
    sd = np.sqrt(sd0_mm[:, None] ** 2 + mixed_variance(basis, coefs, ratios))
    out: dict[str, dict[str, float | None]] = {}
    for level, lim in limits.items():
        if lim is None:
            out[level] = dict.fromkeys(QUANTILES)
            continue
        years = _crossings(t, sd, lim)
        q = {
            k: float(np.quantile(years, v, method="inverted_cdf")) for k, v in QUANTILES.items()
        }
        out[level] = {k: (v if np.isfinite(v) else None) for k, v in q.items()}
    return out


def mixed_variance(
    basis: SectionBasis | Sequence[SectionBasis], coefs: np.ndarray, ratios: np.ndarray
) -> np.ndarray:
    """Per draw and time the variance (mm^2) of ``SectionBasis.variance``, draw ``i`` (of
    ``coefs`` (draws, k), ``ratios`` (draws,)) on basis ``i mod len(basis)``."""
    bases = (basis,) if isinstance(basis, SectionBasis) else tuple(basis)
    if len(bases) == 1:
        return bases[0].variance(coefs, ratios)
    which = np.arange(coefs.shape[0]) % len(bases)
    out = np.empty((coefs.shape[0], bases[0].mean.shape[1]))
    for j, b in enumerate(bases):
        rows = which == j
        if rows.any():
            out[rows] = b.variance(coefs[rows], ratios[rows])
    return out


def _crossings(t: np.ndarray, sd: np.ndarray, lim: float) -> np.ndarray:
    """First time each row of ``sd`` reaches ``lim`` (inf: never), interpolated."""
    hit = sd >= lim
    any_hit = hit.any(axis=1)
    i = np.argmax(hit, axis=1)
    rows = np.arange(sd.shape[0])
    prev = np.maximum(i - 1, 0)
    v0, v1 = sd[rows, prev], sd[rows, i]
    frac = np.where(v1 > v0, (lim - v0) / np.where(v1 > v0, v1 - v0, 1.0), 0.0)
    years = np.where(i == 0, t[0], t[prev] + frac * (t[i] - t[prev]))
    return np.where(any_hit, years, np.inf)


def _round(v: float | None) -> float | None:
    if v is None or not np.isfinite(v):
        return None
    return float(f"{v:.6g}")
