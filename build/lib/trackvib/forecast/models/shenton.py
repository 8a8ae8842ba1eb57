"""Shenton (1985): empirical ballast settlement from load cycles and sleeper-ballast pressure.

Shenton, M.J. (1985) "Ballast deformation and track deterioration", in Track Technology,
Thomas Telford, London, pp. 253-265; the form quoted by Dahlberg, T. (2001) "Some railroad
settlement models - a critical review", Proc. IMechE Part F 215(4), 289-300:

    s(N) = K1 N**0.2 + K2 N

(settlement after N axle passages, mm). Shenton scales the settlement in proportion to the
(equivalent) axle load; here the load is the sleeper-ballast pressure of one passage ``p``
relative to a reference ``p_ref`` at which K1 and K2 hold:

    s(N, p) = (p / p_ref) (K1 N**0.2 + K2 N)

K1, K2 and p_ref are **assumed** (Shenton's constants are track specific; calibrate them to the
line: trend.compare sets the forecast beside the measured trend). Load exponent for combining
runs: the first term ``p N**0.2`` is invariant for ``k = 1 / 0.2 = 5`` (a fifth-power equivalent
load); the second term is then slightly under-counted for the lighter runs (stated in
docs/forecast.md).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from trackvib.forecast.models.base import ForecastModel, ModelSpec, Parameter
from trackvib.forecast.models.differential import DIFFERENTIAL_RATIO

SHENTON_1985 = (
    "Shenton, M.J. (1985) Ballast deformation and track deterioration. Track Technology, "
    "Thomas Telford, London, pp. 253-265"
)
DAHLBERG_2001 = (
    "Dahlberg, T. (2001) Some railroad settlement models - a critical review. Proc. IMechE "
    "Part F 215(4), 289-300 (quotes Shenton's s = K1 N^0.2 + K2 N)"
)
EXPONENT = 0.2  # Shenton (1985), the N**0.2 term (as quoted by Dahlberg 2001)

SPEC = ModelSpec(
    name="shenton",
    label="Shenton (1985) ballast settlement",
    kind="empirical",
    driver="ballast_pressure_kPa",
    formula=(
        "s = (p / p_ref) * (K1 * N**0.2 + K2 * N)  [mm], "
        "N axle passages, p sleeper-ballast pressure"
    ),
    description=(
        "Empirical ballast settlement: a fast initial part growing as N^0.2 and a linear part, "
        "in proportion to the sleeper-ballast pressure of one passage."
    ),
    parameters=(
        Parameter(
            "exponent",
            EXPONENT,
            "-",
            f"{SHENTON_1985}; as quoted by Dahlberg (2001)",
            "exponent of the initial settlement term",
            range=(EXPONENT, EXPONENT),
            range_source="held: the model's form (K1 and K2 carry the uncertainty)",
        ),
        Parameter(
            "K1_mm",
            0.4,
            "mm",
            "assumed (about 6 mm after 1e6 axles at p_ref; calibrate)",
            "coefficient of the N^0.2 term at the reference pressure",
            range=(0.1, 1.0),
            range_source="assumed (a quarter to 2.5 times the default)",
        ),
        Parameter(
            "K2_mm",
            1.0e-6,
            "mm per cycle",
            "assumed (about 1 mm per 1e6 axles at p_ref; calibrate)",
            "coefficient of the linear term at the reference pressure",
            range=(2.0e-7, 5.0e-6),
            range_source="assumed (a fifth to 5 times the default)",
        ),
        Parameter(
            "p_ref_kPa",
            200.0,
            "kPa",
            "assumed (a 20 t axle on concrete sleepers; below the sleeper-ballast pressure "
            "of about 590 kPa for concrete sleepers, recalled, the default limit set's "
            "intervention level)",
            "sleeper-ballast pressure at which K1 and K2 hold",
            range=(200.0, 200.0),
            range_source="held: a reference pressure (K1 and K2 carry the uncertainty)",
        ),
        DIFFERENTIAL_RATIO,
    ),
    sources=(SHENTON_1985, DAHLBERG_2001),
    combination="equivalent cycles at the largest run pressure, k = 1 / exponent = 5",
    calibrated=("K1_mm", "K2_mm"),
)


def constant_load_mm(p_kPa: np.ndarray, n: np.ndarray, params: Mapping) -> np.ndarray:
    """Closed form for a constant pressure: ``(p / p_ref) (K1 N**e + K2 N)``, mm."""
    n = np.maximum(np.asarray(n, dtype=float), 0.0)
    shape = params["K1_mm"] * n ** params["exponent"] + params["K2_mm"] * n
    return np.asarray(p_kPa, dtype=float) / params["p_ref_kPa"] * shape


def load_exponent(params: Mapping) -> float:
    return 1.0 / float(params["exponent"])


def coefficients(params: Mapping) -> np.ndarray:
    """``(K1 / p_ref, K2 / p_ref)``: the closed form is ``c1 p N**e + c2 p N``."""
    return np.array([params["K1_mm"], params["K2_mm"]]) / params["p_ref_kPa"]


def bases(p_kPa: np.ndarray, n: np.ndarray, params: Mapping) -> np.ndarray:
    """``(p N**e, p N)`` for :func:`coefficients`."""
    n = np.maximum(np.asarray(n, dtype=float), 0.0)
    p = np.asarray(p_kPa, dtype=float)
    return np.stack([p * n ** params["exponent"], p * n])


MODEL = ForecastModel(
    SPEC, constant_load_mm, load_exponent, coefficients=coefficients, bases=bases
)
