"""Probabilistic line studies, the pure part: random support fields along the chainage, the
seeds of each Monte Carlo sample, and the statistics of a quantity over the samples.

**Support field.** A spec ``{"parameter": "subgrade.stiffness_N_per_m", "distribution":
"lognormal", "cov": 0.2, "correlation_length_m": 20}`` makes the parameter's value at
chainage x equal to its deterministic value times a factor ``F(x) = exp(mu + G(x))``, where
G is a stationary Gaussian field of mean 0, variance ``s^2`` and the exponential covariance
``C(r) = s^2 exp(-r / correlation_length_m)`` (gstools ``Exponential``, whose ``len_scale`` is
that length), generated with gstools' randomisation method (``SRF``, Heße et al. 2014,
doi:10.1016/j.envsoft.2014.01.013). With ``s^2 = ln(1 + cov^2)`` and ``mu = -s^2 / 2``, F is
lognormal with mean 1 and coefficient of variation ``cov`` (the lognormal moments
``E = exp(mu + s^2/2)``, ``Var = E^2 (exp(s^2) - 1)``: Johnson, Kotz & Balakrishnan,
*Continuous Univariate Distributions* vol. 1, 2nd ed., 1994, ch. 14; the same mapping in
Fenton & Griffiths, *Risk Assessment in Geotechnical Engineering*, 2008, sec. 1.10.9). The
correlation of F itself is ``(exp(s^2 rho(r)) - 1) / (exp(s^2) - 1)`` with ``rho(r) =
exp(-r / correlation_length_m)`` (ibid.). The randomisation method's field is a sum of
seeded Fourier modes, so it can be evaluated at any chainages: every window of a sample meets
the same field where they overlap.

**Seeds.** Sample ``i`` of a study with seed ``S`` uses ``sample_seed(S, i)`` (numpy
``SeedSequence([S, i])``); support field ``j`` of that sample uses ``field_seed(seed, j)``
and a spectrum's irregularity the sample seed itself. Sample 0 of a one-sample study is the
deterministic study (no variability applied).

**Statistics.** ``statistics(values, limits, direction)``: mean, std (``ddof=1``), p5, p50,
p95, p99 (numpy's linear interpolation between order statistics, Hyndman & Fan 1996 type 7) and
per level ``p_exceed`` = the share of samples at or beyond the level's limit (as
service/limits/checks.py classifies a value) with its Monte Carlo standard error
``sqrt(p (1 - p) / N)`` (the binomial proportion's; 0 when no sample or every sample reaches
it, so read it with N).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from trackvib.solver.scenario import SUPPORT_PARAMETERS

DISTRIBUTIONS = ("lognormal",)
# gstools randomisation modes per field (its default, 1000): the field at a point is exactly
# Gaussian for any number; more modes bring its covariance closer to the model's (assumed).
FIELD_MODES = 1000
PERCENTILES = (5, 50, 95, 99)  # p5 and p95: the strip chart's band


def lognormal_parameters(cov: float) -> tuple[float, float]:
    """(mu, sigma) of ln F for a lognormal factor F of mean 1 and coefficient of variation
    ``cov``: ``sigma^2 = ln(1 + cov^2)``, ``mu = -sigma^2 / 2`` (module docstring)."""
    if not cov >= 0:
        raise ValueError(f"cov must be 0 or more, got {cov!r}")
    s2 = math.log1p(cov * cov)
    return -0.5 * s2, math.sqrt(s2)


def factor_correlation(cov: float, r_m: float, correlation_length_m: float) -> float:
    """Correlation of the lognormal factor F at distance ``r_m``: ``(exp(s^2 rho) - 1) /
    (exp(s^2) - 1)``, ``rho = exp(-r / correlation_length_m)``."""
    s2 = math.log1p(cov * cov)
    rho = math.exp(-abs(r_m) / correlation_length_m)
    return math.expm1(s2 * rho) / math.expm1(s2)


def check_support_spec(spec: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The faults of one support spec as (field, reason); empty when it is sound."""
    faults = []
    if spec.get("parameter") not in SUPPORT_PARAMETERS:
        faults.append(("parameter", f"must be one of {', '.join(SUPPORT_PARAMETERS)}"))
    if spec.get("distribution", "lognormal") not in DISTRIBUTIONS:
        faults.append(("distribution", f"must be one of {', '.join(DISTRIBUTIONS)}"))
    cov = spec.get("cov")
    if not isinstance(cov, int | float) or not 0 <= cov <= 2:
        faults.append(("cov", "must be a number from 0 to 2"))
    ell = spec.get("correlation_length_m")
    if not isinstance(ell, int | float) or not 0 < ell <= 1e5:
        faults.append(("correlation_length_m", "must be a number above 0 m (at most 100 km)"))
    return faults


def support_field(spec: Mapping[str, Any], chainage_m: Sequence[float], seed: int) -> np.ndarray:
    """The factor F on the spec's parameter at each chainage (m), for one seed: lognormal,
    mean 1, coefficient of variation ``spec["cov"]``, exponential correlation of the log with
    length ``spec["correlation_length_m"]`` (module docstring). Same seed, same values at the
    same chainage, whatever other chainages are asked for."""
    import gstools as gs  # the study's only use of it; imported when a field is drawn

    faults = check_support_spec(spec)
    if faults:
        raise ValueError("; ".join(f"{k} {why}" for k, why in faults))
    x = np.asarray(chainage_m, dtype=float)
    mu, sigma = lognormal_parameters(float(spec["cov"]))
    if sigma == 0.0:
        return np.ones(x.size)
    model = gs.Exponential(dim=1, var=sigma * sigma, len_scale=float(spec["correlation_length_m"]))
    srf = gs.SRF(model, mean=0.0, seed=int(seed), mode_no=FIELD_MODES)
    g = np.asarray(srf.unstructured([x]), dtype=float)
    return np.exp(mu + g)


def sample_seed(study_seed: int, sample: int) -> int:
    """The seed of sample ``sample`` (0-based) of a study seeded ``study_seed`` (32 bits)."""
    return int(np.random.SeedSequence([int(study_seed), int(sample)]).generate_state(1)[0])


def field_seed(seed: int, index: int) -> int:
    """The seed of support field ``index`` of a sample seeded ``seed`` (32 bits)."""
    return int(np.random.SeedSequence([int(seed), 1 + int(index)]).generate_state(1)[0])


def support_variation(
    specs: Sequence[Mapping[str, Any]],
    seed: int,
    from_m: float,
    to_m: float,
    spacing_m: float,
) -> list[dict[str, Any]]:
    """The scenario's ``support_variation`` for one sample over [from_m, to_m] (a window's
    model stretch): each spec's factor at ``from_m + spacing_m/2 + k spacing_m`` (the
    solver's sleeper grid when the spacing is uniform; each sleeper takes the nearest)."""
    n = max(1, math.floor((to_m - from_m) / spacing_m + 1e-9))
    # rounded first, so that the stored chainages give back the same factors bit for bit
    x = np.round(from_m + spacing_m * (0.5 + np.arange(n)), 9)
    out = []
    for j, spec in enumerate(specs):
        f = support_field(spec, x, field_seed(seed, j))
        out.append(
            {
                "parameter": spec["parameter"],
                "chainage_m": [float(v) for v in x],
                "factor": [float(v) for v in f],
            }
        )
    return out


def exceeds(values: np.ndarray, limit: float, direction: str) -> np.ndarray:
    """Which values reach a level's limit: ``>= limit`` for a limit from ``"above"``,
    ``<= limit`` from ``"below"`` (service/limits/checks.py's rule)."""
    if direction == "below":
        return values <= limit
    return values >= limit


def statistics(
    values: Sequence[float | None], limits: Mapping[str, float], direction: str = "above"
) -> dict[str, Any]:
    """Monte Carlo statistics of one quantity of one section over its samples (None: a
    sample without a value, left out): ``n``, ``mean``, ``std``, ``p5``, ``p50``, ``p95``,
    ``p99`` and ``p_exceed`` {level: {"p", "std_error", "limit"}} (module docstring)."""
    v = np.array([x for x in values if x is not None], dtype=float)
    n = int(v.size)
    out: dict[str, Any] = {"n": n}
    if n == 0:
        out |= {"mean": None, "std": None, **{f"p{q}": None for q in PERCENTILES}}
        out["p_exceed"] = {}
        return out
    out["mean"] = float(np.mean(v))
    out["std"] = float(np.std(v, ddof=1)) if n > 1 else 0.0
    for q in PERCENTILES:
        out[f"p{q}"] = float(np.percentile(v, q))
    out["p_exceed"] = {}
    for level, limit in limits.items():
        p = float(np.mean(exceeds(v, float(limit), direction)))
        out["p_exceed"][level] = {
            "p": p,
            "std_error": math.sqrt(p * (1.0 - p) / n),
            "limit": float(limit),
        }
    return out
