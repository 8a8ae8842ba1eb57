"""Settlement forecast per sleeper and per section from a study's pressures and the traffic.

``forecast_sections`` is the entry point: the model's settlement per sleeper over the years,
then per section the mean and maximum settlement, the largest differential settlement over a
3 m base, the growth of the longitudinal level's standard deviation and the years to each
limit-set level.

SD growth (method, assumed): the settlement profile along the chainage is a new level
irregularity; its D1-band part (``band_filter``, EN 13848-1 3-25 m, the geometry package's
``d1_filter``) and the random sleeper-to-sleeper part (``differential_ratio`` x the mean
settlement, models/differential.py) have together the standard deviation ``sd_settlement``
over the section, added in quadrature to the recorded SD (taken as uncorrelated):
``sd(t) = sqrt(sd_recorded**2 + sd_settlement(t)**2)``.

Calibration (calibration.py): with ``history`` (the section's recorded SDs at earlier times),
the model's track-specific parameters are fitted per section (or once for the line) and the
section's curves and years use them, the settlement counted from the line's first recording
(assumed: the track settles from then as the model says, e.g. after a tamping). Every year
gets a band (``years_to_<level>_p10/_p50/_p90``) from the fit's covariance or, uncalibrated,
from the parameters' ranges. With recordings on three or more dates, ``holdout`` calibrates on
all but the latest and predicts it.

Formations (formation_settlement.py): li-selig takes each formation's soil parameters per group
of sleepers (one block of terms per group); a ballast model adds the formation's own li-selig
subgrade settlement as one more term with the fixed coefficient 1 (not calibrated, not
sampled), so it is in the settlement, the D1 SD and the random part. Without formations the
terms are the model's alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from trackvib.forecast import calibration as cal
from trackvib.forecast import formation_settlement as fs
from trackvib.forecast.crossing import level_fields, years_to_levels
from trackvib.forecast.errors import ForecastError
from trackvib.forecast.models import ForecastModel, get_model
from trackvib.forecast.traffic import RunTraffic, annual_traffic, parse_traffic, total_mgt_per_year

BASE_M = 3.0  # differential settlement base, m (issue 13: "over a 3 m base")
MAX_YEARS = 100.0  # assumed horizon cap
BandFilter = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (chainage_m, level_m) -> level_m
CALIBRATE = ("per_section", "line", "none")  # issue 21's values of "calibrate"
SAME_TIME_YEARS = 1e-6  # recordings closer than this count as one date (mean of their SDs)


@dataclass(frozen=True)
class Section:
    """A stretch of the line: ``start_m <= chainage < end_m``."""

    id: str
    start_m: float
    end_m: float


@dataclass(frozen=True)
class SectionForecast:
    """Per section, each array over ``years``; ``years_to[level]`` None beyond the horizon."""

    section_id: str
    start_m: float
    end_m: float
    sleepers: int
    years: np.ndarray
    mean_settlement_mm: np.ndarray
    max_settlement_mm: np.ndarray
    max_differential_settlement_mm: np.ndarray
    sd_settlement_mm: np.ndarray  # SD of the D1-band settlement profile over the section
    recorded_sd_mm: float | None
    sd_mm: np.ndarray  # estimated longitudinal level SD: recorded and settlement in quadrature
    years_to: Mapping[str, float | None]
    calibration: cal.Calibration | None = None
    band: Mapping[str, Mapping[str, float | None]] = field(default_factory=dict)
    history: tuple[dict, ...] = ()  # recorded SDs: {"years" (<= 0), "sd_mm", "model_sd_mm"}

    def to_dict(self) -> dict:
        r = _rounded
        calibrated = self.calibration is not None and self.calibration.calibrated
        bands = {
            f"years_to_{level}_{q}": (None if v is None else round(v, 4))
            for level, qs in self.band.items()
            for q, v in qs.items()
        }
        return {
            "section_id": self.section_id,
            "start_m": self.start_m,
            "end_m": self.end_m,
            "sleepers": self.sleepers,
            "years": r(self.years),
            "mean_settlement_mm": r(self.mean_settlement_mm),
            "max_settlement_mm": r(self.max_settlement_mm),
            "max_differential_settlement_mm": r(self.max_differential_settlement_mm),
            "sd_settlement_mm": r(self.sd_settlement_mm),
            "recorded_sd_mm": self.recorded_sd_mm,
            "longitudinal_level_sd_mm": r(self.sd_mm),
            **level_fields(self.years_to),
            **bands,
            "parameters_basis": "calibrated" if calibrated else "uncalibrated",
            "calibration": None if self.calibration is None else self.calibration.to_dict(),
            "history": list(self.history),
        }


@dataclass(frozen=True)
class Forecast:
    """The whole forecast: settlement per sleeper (sleepers, times) and the section items."""

    model: str
    params: Mapping[str, float | str]
    years: np.ndarray
    chainage_m: np.ndarray
    settlement_mm: np.ndarray
    traffic: tuple[RunTraffic, ...]
    mgt_per_year: float
    items: tuple[SectionForecast, ...]
    warnings: tuple[str, ...] = field(default_factory=tuple)
    calibrate: str = "none"
    holdout: Mapping | None = None

    def profiles_to_dict(self, every_years: float = 1.0) -> dict:
        """Settlement along the chainage at every ``every_years`` (for a time slider):
        ``{"chainage_m", "years", "settlement_mm": [[per sleeper] per year]}``."""
        step = max(1, round(float(every_years / (self.years[1] - self.years[0]))))
        idx = list(range(0, self.years.size, step))
        if idx[-1] != self.years.size - 1:
            idx.append(self.years.size - 1)
        return {
            "chainage_m": _rounded(self.chainage_m),
            "years": _rounded(self.years[idx]),
            "settlement_mm": [_rounded(self.settlement_mm[:, j]) for j in idx],
        }

    def to_dict(self) -> dict:
        return {
            "model": self.model,
            "params": dict(self.params),
            "traffic": [t.to_dict() for t in self.traffic],
            "mgt_per_year": round(self.mgt_per_year, 6),
            "items": [s.to_dict() for s in self.items],
            "warnings": list(self.warnings),
            "calibrate": self.calibrate,
            "holdout": None if self.holdout is None else dict(self.holdout),
        }


def forecast_sections(
    model: str,
    *,
    chainage_m: Sequence[float],
    ballast_pressure_kPa: Sequence[Sequence[float]] | None = None,
    subgrade_pressure_kPa: Sequence[Sequence[float]] | None = None,
    traffic: Sequence[Mapping],
    axle_load_kN: Sequence[float],
    years: float,
    sections: Sequence[Section | Mapping],
    limits: Mapping[str, float | None],
    recorded_sd_mm: Mapping[str, float] | None = None,
    params: Mapping | None = None,
    steps_per_year: int = 12,
    band_filter: BandFilter | None = None,
    history: Mapping[str, Sequence[Sequence[float]]] | None = None,
    calibrate: str = "per_section",
    band_samples: int = cal.BAND_SAMPLES,
    seed: int = 0,
    formations: Mapping | None = None,
    pressure_samples: Sequence[Mapping[str, Sequence[Sequence[float]] | None]] | None = None,
) -> Forecast:
    """Forecast the settlement of every sleeper and summarise it per section.

    Pressures are (runs, sleepers) arrays, one passage's peak per run (the study envelopes
    ``ballast_pressure_kPa`` / ``subgrade_pressure_kPa`` along ``chainage_m``); only the one
    the model is driven by is needed. ``axle_load_kN[run]`` is the static axle load of each run.
    ``limits`` maps each level (mildest first, as the limit set orders them) to its
    ``longitudinal_level_sd_mm`` value (None: not set). ``recorded_sd_mm`` is the recorded
    D1 SD per section id (0 where absent). ``band_filter`` defaults to the geometry package's
    ``d1_filter``. ``history`` gives per section id its recorded SDs as ``(years, sd_mm)``
    pairs, ``years`` <= 0 counted from the forecast's start (the traffic taken as steady since
    then); ``calibrate`` one of ``CALIBRATE``; bands from ``band_samples`` samples (``seed``).
    ``formations``: the formation in effect per section id (key None: the line's, elsewhere),
    see ``formation_settlement`` (its subgrade settlement under a ballast model: a term with
    the fixed coefficient 1). ``pressure_samples``: a probabilistic study's samples, each
    ``{"ballast_pressure_kPa", "subgrade_pressure_kPa"}`` as the pressures above (same runs and
    sleepers); the bands' draw ``i`` then takes sample ``i mod len(pressure_samples)``'s
    pressures (at least one draw per sample), the central curve staying the given pressures'.
    """
    m = get_model(model)
    values = m.params(params)
    given = {
        "ballast_pressure_kPa": ballast_pressure_kPa,
        "subgrade_pressure_kPa": subgrade_pressure_kPa,
    }
    x, p = _check_inputs(m, chainage_m, given, years, steps_per_year, calibrate)
    _check_levels(limits, recorded_sd_mm)
    hist = _history(history)
    yearly = annual_traffic(parse_traffic(traffic, p.shape[0]), axle_load_kN)
    t = np.linspace(0.0, float(years), max(2, math.ceil(years * steps_per_year) + 1))
    secs = _sections(sections)
    formed = fs.formation_terms(m, values, x, secs, {**given, m.spec.driver: p}, formations)
    filt = band_filter or _default_band_filter()
    line = _Line(m, values, x, p, _cycles_per_year(yearly, p.shape[0]), filt, formed)
    warnings = list(m.check(p, values)) if formed is None else formed.check(values)
    fits = _Fits(line, secs, hist, calibrate, t) if hist and calibrate != "none" else None
    recorded = dict(recorded_sd_mm or {})
    samples = _sample_bases(line, secs, pressure_samples, formations, t, fits, tuple(given))
    band_samples = max(band_samples, len(pressure_samples or ()))
    shared = _Shared(
        m, line, t, *line.terms(t), fits, hist, calibrate, recorded, limits, band_samples, seed,
        samples,
    )
    settlement, items = _section_items(shared, secs, warnings)
    return Forecast(
        model=m.name,
        params=values,
        years=t,
        chainage_m=x,
        settlement_mm=settlement,
        traffic=yearly,
        mgt_per_year=total_mgt_per_year(yearly),
        items=tuple(items),
        warnings=tuple(warnings),
        calibrate=calibrate,
        holdout=None if fits is None else fits.holdout(),
    )


def _check_inputs(
    m: ForecastModel,
    chainage_m: Sequence[float],
    given: Mapping[str, Sequence[Sequence[float]] | None],
    years: float,
    steps_per_year: int,
    calibrate: str,
) -> tuple[np.ndarray, np.ndarray]:
    """The chainage (m) and the model's driving pressure (runs, sleepers; kPa) as arrays;
    ForecastError on a bad chainage, pressure, horizon, step or ``calibrate``."""
    x = np.asarray(chainage_m, dtype=float)
    if x.ndim != 1 or x.size < 2 or not np.all(np.diff(x) > 0):
        raise ForecastError(
            [{"loc": ["chainage_m"], "msg": "chainage_m must increase, 2 or more sleepers"}]
        )
    raw = given[m.spec.driver]
    if raw is None:
        raise ForecastError(
            [{"loc": [m.spec.driver], "msg": f"model {m.name!r} needs {m.spec.driver}"}]
        )
    p = np.atleast_2d(np.asarray(raw, dtype=float))
    if p.shape[1] != x.size:
        raise ForecastError(
            [
                {
                    "loc": [m.spec.driver],
                    "msg": f"one value per sleeper per run: {x.size} sleepers, got {p.shape[1]}",
                }
            ]
        )
    _check_grid(years, steps_per_year, calibrate)
    return x, p


def _check_grid(years: float, steps_per_year: int, calibrate: str) -> None:
    """ForecastError unless 0 < years <= MAX_YEARS, steps_per_year an integer >= 1 and
    ``calibrate`` one of ``CALIBRATE``."""
    if not isinstance(years, (int, float)) or isinstance(years, bool) or not 0 < years <= MAX_YEARS:
        raise ForecastError(
            [{"loc": ["years"], "msg": f"years must be > 0 and at most {MAX_YEARS:g}"}]
        )
    if (
        isinstance(steps_per_year, bool)
        or not isinstance(steps_per_year, int)
        or steps_per_year < 1
    ):
        raise ForecastError(
            [{"loc": ["steps_per_year"], "msg": "steps_per_year must be an integer >= 1"}]
        )
    if calibrate not in CALIBRATE:
        raise ForecastError(
            [{"loc": ["calibrate"], "msg": f"calibrate must be one of {', '.join(CALIBRATE)}"}]
        )


def _cycles_per_year(yearly: Sequence[RunTraffic], n_runs: int) -> np.ndarray:
    """Load cycles per year of each run (0 for a run without traffic)."""
    rate = np.zeros(n_runs)
    for r in yearly:
        rate[r.run] = r.cycles_per_year
    return rate


@dataclass(frozen=True)
class _Shared:
    """What every section's forecast reads: the named model, the line's terms on the forecast
    grid ``t`` (years), the fits (None without recordings or calibration) and the request."""

    m: ForecastModel
    line: _Line
    t: np.ndarray
    coefs: np.ndarray
    bases: np.ndarray
    bases_d1: np.ndarray
    fits: _Fits | None
    hist: dict
    calibrate: str
    recorded: dict
    limits: Mapping[str, float | None]
    band_samples: int
    seed: int
    samples: _SampleBases | None = None


@dataclass(frozen=True)
class _SampleBases:
    """A probabilistic study's samples' section bases (section id -> basis, one dict per
    sample): ``now`` on the forecast's grid, ``fit`` on the fits' (from their origin; empty
    without fits)."""

    now: tuple[dict[str, cal.SectionBasis], ...]
    fit: tuple[dict[str, cal.SectionBasis], ...]

    def of(self, sid: str, calibrated: bool) -> tuple[cal.SectionBasis, ...]:
        return tuple(b[sid] for b in (self.fit if calibrated else self.now))


def _sample_bases(
    line: _Line,
    secs: list[Section],
    pressure_samples: Sequence[Mapping[str, Sequence[Sequence[float]] | None]] | None,
    formations: Mapping | None,
    t: np.ndarray,
    fits: _Fits | None,
    drivers: tuple[str, ...],
) -> _SampleBases | None:
    """Each sample's line (its pressures, the line's model, traffic and filter) and its
    section bases on the forecast's grid and, with fits, on theirs (from their origin); None
    without samples. ``drivers``: the pressure names a sample may carry (those of
    ``forecast_sections``). ForecastError on a sample's missing or misshapen pressure."""
    if not pressure_samples:
        return None
    origin = None if fits is None else fits.origin
    m = get_model(line.model.name)  # the named model (a formation line's is replaced)
    x, driver = line.x, m.spec.driver
    now, fit = [], []
    for j, sample in enumerate(pressure_samples):
        given = {q: sample.get(q) for q in drivers}
        raw = given[driver]
        p = None if raw is None else np.atleast_2d(np.asarray(raw, dtype=float))
        if p is None or p.shape != line.p.shape:
            raise ForecastError(
                [{"loc": ["pressure_samples", j, driver],
                  "msg": f"each sample needs {driver} of shape {list(line.p.shape)}"}]
            )  # fmt: skip
        formed = fs.formation_terms(m, line.values, x, secs, {**given, driver: p}, formations)
        own = _Line(m, line.values, x, p, line.rate, line.filt, formed)
        grids = [(now, t)] + ([] if origin is None else [(fit, origin + t)])
        for out, times in grids:
            _, bases, d1 = own.terms(times, low_rank=True)
            out.append(
                {
                    sec.id: cal.section_basis(bases, d1, inside)
                    for sec in secs
                    if (inside := (x >= sec.start_m) & (x < sec.end_m)).any()
                }
            )
    return _SampleBases(tuple(now), tuple(fit))


@dataclass(frozen=True)
class _Curves:
    """A section's SD curves (mm, over the forecast's years), the band's parameter draws, the
    history rows and the settlement (sleepers, times; mm) the section's values are taken from."""

    basis: cal.SectionBasis
    sd_settlement_mm: np.ndarray
    sd_mm: np.ndarray
    draws: tuple[np.ndarray, np.ndarray, np.ndarray]
    history: tuple[dict, ...]
    settlement_mm: np.ndarray
    band_bases: tuple[cal.SectionBasis, ...] = ()  # a probabilistic study's samples' bases


def _section_items(
    sh: _Shared, secs: list[Section], warnings: list[str]
) -> tuple[np.ndarray, list[SectionForecast]]:
    """The settlement per sleeper (calibrated sections: from their fit, counted from the
    start) and one forecast per section with sleepers (a warning for each without)."""
    x = sh.line.x
    s = np.tensordot(sh.coefs, sh.bases, axes=1)
    settlement = s.copy()
    items = []
    for k, sec in enumerate(secs):
        inside = (x >= sec.start_m) & (x < sec.end_m)
        if not inside.any():
            warnings.append(f"section {sec.id}: no sleeper of the study inside, not forecast")
            continue
        fit = _fit_of(sh, sec)
        if fit.calibrated and sh.fits is not None:
            curves = _calibrated_curves(sh, sh.fits, k, sec, inside, fit)
            settlement[inside] = curves.settlement_mm[inside]
        else:
            curves = _default_curves(sh, k, sec, inside, s)
        items.append(_section_forecast(sh, sec, inside, fit, curves))
    return settlement, items


def _fit_of(sh: _Shared, sec: Section) -> cal.Calibration:
    """The section's calibration, or an uncalibrated one saying why there is none."""
    fit = sh.fits.result(sec.id) if sh.fits is not None else None
    if fit is not None:
        return fit
    why = (
        "calibration not asked (calibrate: none)"
        if sh.calibrate == "none"
        else "no recordings on 2 or more dates cover the section"
    )
    return cal.uncalibrated(sh.m, sh.line.values, why, len(sh.hist.get(sec.id, ((), ()))[0]))


def _calibrated_curves(
    sh: _Shared, fits: _Fits, k: int, sec: Section, inside: np.ndarray, fit: cal.Calibration
) -> _Curves:
    """The curves of a calibrated section: its fitted parameters and sd0, the settlement
    counted from the forecast's start, draws from the fit's covariance."""
    lm = sh.line.model
    c = lm.coefficients(fit.values)
    sc = fits.settlement(c)
    s_now = sc - sc[:, :1]  # settlement from the forecast's start
    basis = fits.basis(inside)
    sd0 = fit.sd0_mm[sec.id]
    sd_s = np.sqrt(basis.variance(c, float(fit.values["differential_ratio"])))
    sd = np.sqrt(sd0**2 + sd_s**2)
    draws = fit.draw(lm, sh.band_samples, sh.seed + k, sec.id)
    samples = () if sh.samples is None else sh.samples.of(sec.id, calibrated=True)
    rows = fits.history_rows(sec.id, inside, fit)
    return _Curves(basis, sd_s, sd, draws, rows, s_now, samples)


def _default_curves(
    sh: _Shared, k: int, sec: Section, inside: np.ndarray, s: np.ndarray
) -> _Curves:
    """The curves of an uncalibrated section: the parameters used, its recorded SD (0 when
    absent), draws over the parameters' ranges."""
    values = sh.line.values
    basis = cal.section_basis(sh.bases, sh.bases_d1, inside)
    sd_s = np.sqrt(basis.variance(sh.coefs, float(values["differential_ratio"])))
    sd0 = sh.recorded.get(sec.id) or 0.0
    sd = np.sqrt(sd0**2 + sd_s**2)
    cs, rs = cal.draw_ranges(sh.line.model, values, sh.band_samples, sh.seed + k)
    draws = (cs, rs, np.full(sh.band_samples, sd0))
    rows = sh.fits.history_rows(sec.id, inside, None) if sh.fits is not None else ()
    samples = () if sh.samples is None else sh.samples.of(sec.id, calibrated=False)
    return _Curves(basis, sd_s, sd, draws, rows, s, samples)


def _max_differential(x: np.ndarray, s: np.ndarray, inside: np.ndarray, n_t: int) -> np.ndarray:
    """Largest |differential settlement| over ``BASE_M`` (mm) per time among the pairs that
    touch the section and end on the line (NaN where there is none)."""
    diff = _differential_mm(x, s)
    pair = inside | (np.interp(x + BASE_M, x, inside.astype(float)) > 0.5)
    pair &= x + BASE_M <= x[-1]
    return np.nanmax(np.abs(diff[pair]), axis=0) if pair.any() else np.full(n_t, np.nan)


def _section_forecast(
    sh: _Shared, sec: Section, inside: np.ndarray, fit: cal.Calibration, cv: _Curves
) -> SectionForecast:
    """A section's forecast from its curves: settlement statistics, years to each level and
    their band."""
    t, sec_s = sh.t, cv.settlement_mm
    sd0_rec = sh.recorded.get(sec.id)
    return SectionForecast(
        section_id=sec.id,
        start_m=sec.start_m,
        end_m=sec.end_m,
        sleepers=int(inside.sum()),
        years=t,
        mean_settlement_mm=sec_s[inside].mean(axis=0),
        max_settlement_mm=sec_s[inside].max(axis=0),
        max_differential_settlement_mm=_max_differential(sh.line.x, sec_s, inside, t.size),
        sd_settlement_mm=cv.sd_settlement_mm,
        recorded_sd_mm=None if sd0_rec is None else float(sd0_rec),
        sd_mm=cv.sd_mm,
        years_to=years_to_levels(t, cv.sd_mm, sh.limits),
        calibration=fit,
        band=cal.band_years(t, cv.band_bases or cv.basis, *cv.draws, sh.limits),
        history=cv.history,
    )


@dataclass(frozen=True)
class _Line:
    """The line's model inputs: the terms of the settlement at any times (years).

    With formations (``formed``), ``model`` is the model whose ``coefficients`` are those of
    the formations' terms (``FormationTerms.coefficients``, what calibration and bands vary)
    and no ``bases`` of its own: the terms come from ``formed``."""

    model: ForecastModel
    values: Mapping
    x: np.ndarray
    p: np.ndarray
    rate: np.ndarray  # load cycles per year per run
    filt: BandFilter
    formed: fs.FormationTerms | None = None

    def __post_init__(self) -> None:
        if self.formed is not None:
            lm = replace(self.model, coefficients=self.formed.coefficients, bases=None)
            object.__setattr__(self, "model", lm)

    def terms(
        self, times: np.ndarray, low_rank: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coefficients (k,), bases (k, sleepers, times) and their D1 parts at ``times``;
        ``low_rank``: filtered through each basis' singular vectors (``_filtered_low_rank``)."""
        cycles = self.rate[:, None] * np.asarray(times, dtype=float)[None, :]
        if self.formed is None:
            coefs, bases = self.model.terms(self.p, cycles, self.values)
        else:
            coefs, bases = self.formed.terms(cycles, self.values)
        if low_rank:
            d1 = np.stack([_filtered_low_rank(self.filt, self.x, b) for b in bases])
            return coefs, bases, d1
        d1 = np.empty_like(bases)
        for i in range(bases.shape[0]):
            for j in range(bases.shape[2]):
                d1[i, :, j] = self.filt(self.x, bases[i, :, j] / 1e3) * 1e3
        return coefs, bases, d1


LOW_RANK_RTOL = 1e-12  # a basis' residual below this share of its norm is dropped


def _filtered_low_rank(filt: BandFilter, x: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The D1 part of a basis ``b`` (sleepers, times; mm) at every time, the filter being
    linear: ``b = Q (Q' b)`` with ``Q`` orthonormal columns picked from ``b`` (pivoted
    Gram-Schmidt, twice orthogonalised, until the residual is below ``LOW_RANK_RTOL`` of
    ``b``), filtered as ``D1(Q) (Q' b)``: one filter call per column of ``Q`` (a single
    run's power-law basis is of rank 1) instead of one per time."""
    norm = float(np.linalg.norm(b))
    if norm == 0.0:
        return np.zeros_like(b)
    res, q = b.copy(), []
    while len(q) < b.shape[1]:
        col = np.linalg.norm(res, axis=0)
        j = int(np.argmax(col))
        if np.linalg.norm(col) <= LOW_RANK_RTOL * norm:
            break
        v = res[:, j] / col[j]
        for u in q:  # again against the columns kept, for orthogonality in rounding
            v -= (u @ v) * u
        v /= np.linalg.norm(v)
        q.append(v)
        res -= np.outer(v, v @ res)
    qm = np.stack(q, axis=1)
    fq = np.stack([filt(x, v / 1e3) * 1e3 for v in q], axis=1)
    return fq @ (qm.T @ b)


class _Fits:
    """The calibrations of a forecast with recordings: the settlement counted from the line's
    first recording (``origin`` years before the start), the bases at the recordings' times
    and on the forecast's grid, the fit of each section (or one for the line) and the
    hold-out."""

    def __init__(self, line: _Line, secs: list[Section], hist: dict, mode: str, t: np.ndarray):
        self.line, self.secs, self.hist, self.mode = line, secs, hist, mode
        self.origin = -min(float(ts.min()) for ts, _ in hist.values())
        self.obs = np.unique(np.concatenate([ts for ts, _ in hist.values()]) + self.origin)
        self.n_obs = self.obs.size
        _, self.bases, self.d1 = line.terms(np.concatenate([self.obs, self.origin + t]))
        self.fits = self._fit(hist)

    def _idx(self, ts: np.ndarray) -> np.ndarray:
        return np.searchsorted(self.obs, ts + self.origin - SAME_TIME_YEARS / 2)

    def _group(self, sid: str, hist: dict) -> cal.Group | None:
        sec = next(s for s in self.secs if s.id == sid)
        inside = (self.line.x >= sec.start_m) & (self.line.x < sec.end_m)
        if sid not in hist or not inside.any():
            return None
        ts, sd = hist[sid]
        b = cal.section_basis(self.bases[:, :, : self.n_obs], self.d1[:, :, : self.n_obs], inside)
        return cal.Group(sid, b.at(self._idx(ts)), sd)

    def _fit(self, hist: dict) -> dict[str, cal.Calibration]:
        m, values = self.line.model, self.line.values
        groups = [g for g in (self._group(s.id, hist) for s in self.secs) if g is not None]
        if self.mode == "line":
            many = [g for g in groups if g.sd_mm.size >= 2]
            if not many:
                return {}
            fit = cal.calibrate(m, values, many)
            return {g.section_id: fit for g in many}
        return {g.section_id: cal.calibrate(m, values, [g]) for g in groups}

    def result(self, sid: str) -> cal.Calibration | None:
        return self.fits.get(sid)

    def settlement(self, coefs: np.ndarray) -> np.ndarray:
        """Settlement (sleepers, forecast times) since the origin for ``coefs``, mm."""
        return np.tensordot(coefs, self.bases[:, :, self.n_obs :], axes=1)

    def basis(self, inside: np.ndarray) -> cal.SectionBasis:
        n = self.n_obs
        return cal.section_basis(self.bases[:, :, n:], self.d1[:, :, n:], inside)

    def history_rows(
        self, sid: str, inside: np.ndarray, fit: cal.Calibration | None
    ) -> tuple[dict, ...]:
        """The section's recorded SDs with the calibrated model's SD at each (None if not)."""
        if sid not in self.hist:
            return ()
        ts, sd = self.hist[sid]
        model_sd = [None] * ts.size
        if fit is not None:
            n = self.n_obs
            b = cal.section_basis(self.bases[:, :, :n], self.d1[:, :, :n], inside)
            v = b.at(self._idx(ts)).variance(
                self.line.model.coefficients(fit.values), float(fit.values["differential_ratio"])
            )
            model_sd = [round(float(a), 6) for a in np.sqrt(fit.sd0_mm[sid] ** 2 + v)]
        return tuple(
            {"years": round(float(a), 6), "sd_mm": round(float(b), 6), "model_sd_mm": c}
            for a, b, c in zip(ts, sd, model_sd, strict=True)
        )

    def holdout(self) -> dict | None:
        """With recordings on 3 or more dates: calibrate on all but the latest date, predict
        the latest; per section the error (predicted - measured, mm of SD), calibrated and
        with the model's default parameters from the previous recording."""
        if self.n_obs < 3:
            return None
        latest = float(self.obs[-1])
        keep, last = {}, {}
        for sid, (ts, sd) in self.hist.items():
            at = np.abs(ts + self.origin - latest) < SAME_TIME_YEARS
            if at.any() and (~at).any():
                keep[sid] = (ts[~at], sd[~at])
                last[sid] = float(sd[at][0])
        fits = self._fit(keep)
        m, values = self.line.model, self.line.values
        gaps = sorted({latest - float(keep[s][0][-1] + self.origin) for s in last})
        coefs, gb, gd = self.line.terms(np.asarray(gaps))
        items = []
        for sec in self.secs:
            if sec.id not in last:
                continue
            inside = (self.line.x >= sec.start_m) & (self.line.x < sec.end_m)
            ts, sd = keep[sec.id]
            gap = latest - float(ts[-1] + self.origin)
            ub = cal.section_basis(gb, gd, inside).at([gaps.index(gap)])
            v_u = float(ub.variance(coefs, float(values["differential_ratio"]))[0])
            unc = float(np.sqrt(sd[-1] ** 2 + v_u))
            fit = fits.get(sec.id)
            entry = {
                "section_id": sec.id,
                "measured_sd_mm": round(last[sec.id], 6),
                "uncalibrated_predicted_sd_mm": round(unc, 6),
                "uncalibrated_error_mm": round(unc - last[sec.id], 6),
                "calibrated": bool(fit is not None and fit.calibrated),
            }
            if fit is not None and fit.calibrated:
                n = self.n_obs
                b = cal.section_basis(self.bases[:, :, :n], self.d1[:, :, :n], inside)
                v = b.at([n - 1]).variance(
                    m.coefficients(fit.values), float(fit.values["differential_ratio"])
                )
                pred = float(np.sqrt(fit.sd0_mm[sec.id] ** 2 + v[0]))
                entry["predicted_sd_mm"] = round(pred, 6)
                entry["error_mm"] = round(pred - last[sec.id], 6)
            else:
                entry["predicted_sd_mm"] = None
                entry["error_mm"] = None
                entry["why_not"] = (
                    fit.why_not if fit is not None else "fewer than 2 earlier recordings"
                )
            items.append(entry)
        return {
            "predicted_years": round(latest - self.origin, 6),  # from the start (0: it)
            "dates_used": int(self.n_obs - 1),
            "items": items,
        }


def _history(history: Mapping | None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per section id: distinct times (sorted, years <= 0) and their mean recorded SD (mm)."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    errors = []
    for sid, rows in (history or {}).items():
        pts = []
        for i, row in enumerate(rows):
            try:
                yr, sd = (float(v) for v in row)
            except (TypeError, ValueError):
                errors.append({"loc": ["history", sid, i], "msg": "a (years, sd_mm) pair"})
                continue
            if not (math.isfinite(yr) and yr <= SAME_TIME_YEARS and math.isfinite(sd) and sd > 0):
                errors.append(
                    {
                        "loc": ["history", sid, i],
                        "msg": "years must be <= 0 (before the start) and sd_mm > 0",
                    }
                )
                continue
            pts.append((min(yr, 0.0), sd))
        if pts:
            pts.sort()
            ts, sds = [], []
            for yr, sd in pts:
                if ts and yr - ts[-1][0] < SAME_TIME_YEARS:
                    ts[-1].append(yr)
                    sds[-1].append(sd)
                else:
                    ts.append([yr])
                    sds.append([sd])
            out[str(sid)] = (
                np.array([g[0] for g in ts]),
                np.array([float(np.mean(g)) for g in sds]),
            )
    if errors:
        raise ForecastError(errors)
    return out


def differential_settlement_mm(chainage_m, settlement_mm, base_m: float = BASE_M) -> np.ndarray:
    """``s(x + base) - s(x)`` at each sleeper (NaN where ``x + base`` is past the last one);
    ``settlement_mm`` (sleepers,) or (sleepers, times), linear interpolation along the chainage."""
    return _differential_mm(
        np.asarray(chainage_m, dtype=float), np.asarray(settlement_mm, dtype=float), base_m
    )


def _differential_mm(x: np.ndarray, s: np.ndarray, base_m: float = BASE_M) -> np.ndarray:
    s2 = s.reshape(x.size, -1)
    ahead = np.stack([np.interp(x + base_m, x, s2[:, j]) for j in range(s2.shape[1])], axis=1)
    d = ahead - s2
    d[x + base_m > x[-1]] = np.nan
    return d.reshape(s.shape)


def _sections(sections: Sequence[Section | Mapping]) -> list[Section]:
    out = []
    for i, sec in enumerate(sections):
        if isinstance(sec, Section):
            out.append(sec)
            continue
        try:
            out.append(Section(str(sec["id"]), float(sec["start_m"]), float(sec["end_m"])))
        except (KeyError, TypeError, ValueError):
            raise ForecastError(
                [{"loc": ["sections", i], "msg": "a section needs id, start_m and end_m"}]
            ) from None
        if not out[-1].end_m > out[-1].start_m:
            raise ForecastError(
                [{"loc": ["sections", i, "end_m"], "msg": "end_m must be > start_m"}]
            )
    return out


def _check_levels(limits: Mapping, recorded: Mapping | None) -> None:
    errors = []
    for level, v in limits.items():
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0):
            errors.append(
                {"loc": ["limits", level], "msg": "a limit must be a number > 0 mm or null"}
            )
    for sid, v in (recorded or {}).items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= 0:
            errors.append(
                {"loc": ["recorded_sd_mm", sid], "msg": "a recorded SD must be a number >= 0 mm"}
            )
    if errors:
        raise ForecastError(errors)


def _default_band_filter() -> BandFilter:
    try:
        from trackvib.geometry import d1_filter  # the one D1 band (EN 13848-1), issue 11
    except ImportError as exc:  # pragma: no cover - the geometry package arrives with issue 11
        raise ForecastError(
            [
                {
                    "loc": ["band_filter"],
                    "msg": f"no band_filter and no trackvib.geometry.d1_filter ({exc})",
                }
            ]
        ) from None
    return d1_filter


def _rounded(a: np.ndarray) -> list:
    return [None if not np.isfinite(v) else round(float(v), 6) for v in np.asarray(a, dtype=float)]
