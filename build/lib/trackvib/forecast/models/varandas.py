"""Varandas et al. (2014): ballast settlement from the force history, with the memory of the
largest loads.

Varandas, J.N., Hölscher, P. and Silva, M.A.G. (2014) "Settlement of ballasted track under
traffic loading: application to transition zones", Proc. IMechE Part F: J. Rail and Rapid
Transit 228(3), 242-259, doi:10.1177/0954409712471610 (citation checked against ROSE's
bibliography; the paper itself not read here, so no equation or page of it is cited); the form
and the default parameters as ROSE (Deltares' open-source rail track degradation model,
github.com/PlatypusBytes/ROSE, rose-model.readthedocs.io) documents and codes its Varandas
accumulation model (read, not copied). The settlement of load cycle ``n`` of peak
force ``F_n`` on the ballast under a sleeper:

    u_n = (gamma / M) int_0^{F_n} F**alpha (1 / (h(F) + 1))**beta dF
    M   = F0**(alpha+1) / (alpha+1) * sum_{n=1}^{N0} n**(-beta)

``h(F)`` the number of earlier cycles whose peak reached ``F`` (the memory: a load below the
ones the ballast has already carried settles it little), so ``gamma`` is the settlement after
``N0`` cycles of ``F0``.

Closed form. For a fixed ``F`` the cycles that reach it are counted by ``h(F)`` itself: the
m-th of them sees ``h = m - 1``. Summing over the cycles, with ``H(C) = sum_{n=1}^{C} n**-beta``
and ``C(F)`` the number of cycles reaching ``F``, the settlement after any history, in any
order, is ``(gamma / M) int_0^{F_max} F**alpha H(C(F)) dF``; for runs of peak forces
``F_1 >= F_2 >= ...`` with ``N_1, N_2, ...`` cycles (``C_j = N_1 + ... + N_j``, ``F_{J+1} = 0``):

    s = gamma / H(N0) * sum_j H(C_j) ((F_j / F0)**(alpha+1) - (F_{j+1} / F0)**(alpha+1))

and for one constant load ``s = gamma (F / F0)**(alpha+1) H(N) / H(N0)``. This replaces the
equivalent-cycles rule of the other models (it is exact for this model). ``H`` of a real
``N``: the partial sums up to 64 (linear between integers), Euler-Maclaurin beyond (error
below 1e-12 relative, tested against the direct sum).

The force is the study's sleeper-ballast pressure times the sleeper's bearing area (assumed:
the zhai-2004 rail seat 0.95 m x 0.275 m).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from trackvib.forecast.models.base import ForecastModel, ModelSpec, Parameter
from trackvib.forecast.models.differential import DIFFERENTIAL_RATIO

VARANDAS_2014 = (
    "Varandas, J.N., Hölscher, P. and Silva, M.A.G. (2014) Settlement of ballasted track under "
    "traffic loading: application to transition zones. Proc. IMechE Part F: J. Rail and Rapid "
    "Transit 228(3), 242-259, doi:10.1177/0954409712471610 (citation as in ROSE's "
    "bibliography; the paper not read here: equation and page not verified)"
)
ROSE_VARANDAS = (
    "ROSE, Deltares' open-source rail track degradation model (github.com/PlatypusBytes/ROSE, "
    "rose-model.readthedocs.io), its Varandas accumulation model: formula and defaults alpha "
    "0.6, beta 0.82, gamma 10 mm, N0 1e6, F0 50 kN (read, not copied; not checked against the "
    "paper)"
)
_EXACT = 64  # partial sums kept exactly up to this many cycles


def harmonic(n, beta: float) -> np.ndarray:
    """``H(N) = sum_{k=1}^{N} k**-beta`` for real ``N >= 0`` (0 at 0, linear between the
    integers up to 64, Euler-Maclaurin with three correction terms beyond)."""
    n = np.maximum(np.asarray(n, dtype=float), 0.0)
    k = np.arange(1, _EXACT + 1, dtype=float)
    partial = np.concatenate([[0.0], np.cumsum(k**-beta)])
    low = np.interp(np.minimum(n, _EXACT), np.arange(_EXACT + 1, dtype=float), partial)
    big = np.maximum(n, _EXACT)
    a = float(_EXACT)
    if beta == 1.0:
        integral = np.log(big / a)
    else:
        integral = (big ** (1 - beta) - a ** (1 - beta)) / (1 - beta)

    def d1(x):
        return -beta * x ** (-beta - 1)

    def d3(x):
        return -beta * (beta + 1) * (beta + 2) * x ** (-beta - 3)

    tail = integral + (big**-beta - a**-beta) / 2 + (d1(big) - d1(a)) / 12 - (d3(big) - d3(a)) / 720
    return np.where(n > _EXACT, partial[-1] + tail, low)


SPEC = ModelSpec(
    name="varandas",
    label="Varandas et al. (2014) force history with memory",
    kind="empirical",
    driver="ballast_pressure_kPa",
    formula=(
        "u_n = gamma / M * int_0^F_n F**alpha (h(F) + 1)**-beta dF, "
        "M = F0**(alpha+1)/(alpha+1) * sum_{n<=N0} n**-beta; constant load: "
        "s = gamma (F/F0)**(alpha+1) H(N)/H(N0), F = p * bearing_area"
    ),
    description=(
        "Ballast settlement per load cycle from the force on the ballast, smaller for a load "
        "the ballast has carried before (the memory of the largest loads): a heavy run sets "
        "the settlement, lighter ones add little."
    ),
    parameters=(
        Parameter(
            "alpha",
            0.6,
            "-",
            f"{ROSE_VARANDAS}; {VARANDAS_2014}",
            "dependence of the settlement on the load amplitude",
            range=(0.6, 0.6),
            range_source="held: the model's form (gamma_mm carries the uncertainty)",
        ),
        Parameter(
            "beta",
            0.82,
            "-",
            f"{ROSE_VARANDAS}; {VARANDAS_2014}",
            "decay of the settlement per cycle with the number of cycles",
            range=(0.82, 0.82),
            range_source="held: the model's form (gamma_mm carries the uncertainty)",
        ),
        Parameter(
            "gamma_mm",
            10.0,
            "mm",
            f"{ROSE_VARANDAS}; {VARANDAS_2014}; track specific: calibrate",
            "settlement after N0 cycles of F0 (the reference test)",
            range=(3.0, 30.0),
            range_source="assumed (a third to three times the default)",
        ),
        Parameter(
            "N0",
            1.0e6,
            "cycles",
            f"{ROSE_VARANDAS}; {VARANDAS_2014}",
            "cycles of the reference",
            range=(1.0e6, 1.0e6),
            range_source="held: the reference test (gamma_mm carries the uncertainty)",
        ),
        Parameter(
            "F0_kN",
            50.0,
            "kN",
            f"{ROSE_VARANDAS}; {VARANDAS_2014}",
            "load of the reference test",
            range=(50.0, 50.0),
            range_source="held: the reference test (gamma_mm carries the uncertainty)",
        ),
        Parameter(
            "bearing_area_m2",
            0.261,
            "m^2",
            "assumed (zhai-2004 rail seat: 0.95 m effective length x 0.275 m width)",
            "sleeper-ballast contact area of one rail seat (force = pressure x area)",
            range=(0.261, 0.261),
            range_source="held: with F0 it sets the reference (gamma_mm carries the uncertainty)",
        ),
        DIFFERENTIAL_RATIO,
    ),
    sources=(VARANDAS_2014, ROSE_VARANDAS),
    combination=(
        "exact for this model: s = gamma/H(N0) sum_j H(C_j) ((F_j/F0)^(alpha+1) - "
        "(F_{j+1}/F0)^(alpha+1)), runs by decreasing force, C_j the cycles of the j heaviest"
    ),
    calibrated=("gamma_mm",),
)


def constant_load_mm(p_kPa: np.ndarray, n: np.ndarray, params: Mapping) -> np.ndarray:
    """Closed form for a constant pressure, mm: ``gamma (F/F0)**(alpha+1) H(N) / H(N0)``."""
    f = np.asarray(p_kPa, dtype=float) * params["bearing_area_m2"] / params["F0_kN"]
    b = float(params["beta"])
    return (
        params["gamma_mm"]
        * f ** (params["alpha"] + 1.0)
        * harmonic(n, b)
        / harmonic(params["N0"], b)
    )


def combined_mm(p_kPa: np.ndarray, cycles: np.ndarray, params: Mapping) -> np.ndarray:
    """Several runs, (runs, sleepers) pressures and (runs, times) cycles -> (sleepers, times):
    the memory rule's closed form (module docstring)."""
    b, e = float(params["beta"]), float(params["alpha"]) + 1.0
    f = np.asarray(p_kPa, dtype=float) * params["bearing_area_m2"] / params["F0_kN"]
    n = np.asarray(cycles, dtype=float)
    f = np.where(n.max(axis=1)[:, None] > 0, f, 0.0)  # runs without traffic carry nothing
    order = np.argsort(-f, axis=0, kind="stable")  # per sleeper, heaviest run first
    f_sorted = np.take_along_axis(f, order, axis=0)  # (runs, sleepers)
    weight = f_sorted**e - np.vstack([f_sorted[1:], np.zeros((1, f.shape[1]))]) ** e
    c = np.cumsum(n[order], axis=0)  # (runs, sleepers, times): cycles of the j heaviest
    s = np.sum(weight[:, :, None] * harmonic(c, b), axis=0)
    return params["gamma_mm"] * s / harmonic(params["N0"], b)


def load_exponent(params: Mapping) -> float:
    """``(alpha + 1) / (1 - beta)``: the exponent of the large-N form ``F**(alpha+1) N**(1-beta)``
    (informative; runs combine by :func:`combined_mm`)."""
    return (params["alpha"] + 1.0) / max(1.0 - params["beta"], 1e-9)


def coefficients(params: Mapping) -> np.ndarray:
    """``(gamma,)``: the settlement is linear in gamma."""
    return np.array([float(params["gamma_mm"])])


def bases(p_kPa: np.ndarray, cycles: np.ndarray, params: Mapping) -> np.ndarray:
    """``(s at gamma = 1 mm,)`` from the raw (runs, sleepers) pressures and (runs, times) cycles
    (:func:`combined_mm`; it depends on alpha, beta, N0, F0 and the area, all held)."""
    return combined_mm(p_kPa, cycles, {**params, "gamma_mm": 1.0})[None]


MODEL = ForecastModel(
    SPEC,
    constant_load_mm,
    load_exponent,
    coefficients=coefficients,
    bases=bases,
    combined_mm=combined_mm,
)
