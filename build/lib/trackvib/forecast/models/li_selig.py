"""Li & Selig (1996): cumulative plastic strain of a fine-grained subgrade, integrated over depth.

Li, D. and Selig, E.T. (1996) "Cumulative plastic deformation for fine-grained subgrade soils",
J. Geotech. Eng. (ASCE) 122(12), 1006-1013:

    eps_p(N) = a (sigma_d / sigma_s)**m N**b      [percent]

``sigma_d`` the deviator stress of one load cycle, ``sigma_s`` the soil's static (compressive)
strength, ``a, b, m`` the soil parameters of the paper's tables per soil type (ML, MH, CL, CH).

Settlement is ``eps_p / 100`` integrated over the subgrade layer (thickness ``H``, assumed):
``s = 1000 * integral_0^H eps_p(z) / 100 dz`` mm. The deviator stress at depth ``z`` below the
formation follows the **2:1 method** from the study's subgrade pressure ``p_f`` (kPa, one
passage's peak at the formation): the load spreads over ``(B + z)(L + z)``,

    sigma_d(z) = p_f B L / ((B + z) (L + z))

with ``B x L`` the loaded area at the formation (assumed: the solver's own area for the
zhai-2004 track, the 0.273 m x 0.95 m rail seat spread through 0.45 m of ballast at 35 deg,
about 0.9 m x 1.6 m) and ``sigma_d`` taken as the vertical stress increment (confining stress
unchanged: assumed). The integral uses 16-point Gauss-Legendre (exact to 1e-6 for these
smooth integrands). Load exponent for combining runs: ``k = m / b`` (exact for this form).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from trackvib.forecast.models.base import ForecastModel, ModelSpec, Parameter
from trackvib.forecast.models.differential import DIFFERENTIAL_RATIO

LI_SELIG_1996 = (
    "Li, D. and Selig, E.T. (1996) Cumulative plastic deformation for fine-grained subgrade "
    "soils. J. Geotech. Eng. 122(12), 1006-1013"
)
TABLE_SOURCE = (
    "Li & Selig (1996), the average a, b, m per soil type of its parameter tables "
    "(pp. 1009-1010; table numbers not checked against the paper here; the same values as the "
    "Li & Selig accumulation model of ROSE, see ROSE_DOC)"
)
ROSE_DOC = (
    "ROSE, Deltares' open-source rail track degradation model (Noordam, A. and Zuada Coelho, "
    "B.; documentation at rose-model.readthedocs.io), its Li & Selig accumulation model "
    "(read, not copied)"
)
# soil type -> a (percent), b, m ; Li & Selig (1996), see TABLE_SOURCE
SOILS: dict[str, dict[str, float]] = {
    "ML": {"a": 0.64, "b": 0.10, "m": 1.7},  # low-plasticity silt
    "MH": {"a": 0.84, "b": 0.13, "m": 2.0},  # high-plasticity silt
    "CL": {"a": 1.1, "b": 0.16, "m": 2.0},  # low-plasticity clay
    "CH": {"a": 1.2, "b": 0.18, "m": 2.4},  # high-plasticity clay
}
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)

SPEC = ModelSpec(
    name="li-selig",
    label="Li & Selig (1996) subgrade plastic strain",
    kind="mechanistic",
    driver="subgrade_pressure_kPa",
    formula=(
        "s = 10 * int_0^H a (sigma_d(z)/sigma_s)**m N**b dz [mm, z in m]; "
        "sigma_d(z) = p_f B L / ((B+z)(L+z)) (2:1 method)"
    ),
    description=(
        "Cumulative plastic strain of a fine-grained subgrade under repeated deviator stress, "
        "integrated over the layer depth with the stress spreading 2:1 from the formation."
    ),
    parameters=(
        Parameter(
            "soil",
            "CL",
            "-",
            f"{TABLE_SOURCE}; the default soil type is assumed",
            "soil type of the subgrade (Unified Soil Classification)",
            tuple(SOILS),
            range_source="held: the band keeps the soil type (its a, b, m from the table)",
        ),
        Parameter(
            "a_scale",
            1.0,
            "-",
            "assumed (1: the table's a; the track-specific factor the calibration fits)",
            "factor on the soil's a (the strain per cycle at sigma_d = sigma_s)",
            range=(0.5, 2.0),
            range_source="assumed",
        ),
        Parameter(
            "static_strength_kPa",
            120.0,
            "kPa",
            "assumed (a firm clay: unconfined compressive strength 2 c_u, c_u = 60 kPa)",
            "static (compressive) strength sigma_s of the subgrade soil",
            range=(60.0, 240.0),
            range_source="assumed (firm to stiff clay, c_u 30 to 120 kPa)",
        ),
        Parameter(
            "layer_thickness_m",
            2.0,
            "m",
            "assumed",
            "thickness H of the fine-grained subgrade layer",
            range=(1.0, 4.0),
            range_source="assumed",
        ),
        Parameter(
            "formation_width_m",
            0.9,
            "m",
            "assumed (0.273 m sleeper width + 2 x 0.45 m x tan 35 deg, zhai-2004 preset)",
            "width B of the loaded area at the formation",
            range=(0.72, 1.08),
            range_source="assumed (+-20 %)",
        ),
        Parameter(
            "formation_length_m",
            1.6,
            "m",
            "assumed (0.95 m rail-seat length + 2 x 0.45 m x tan 35 deg, zhai-2004 preset)",
            "length L of the loaded area at the formation",
            range=(1.28, 1.92),
            range_source="assumed (+-20 %)",
        ),
        DIFFERENTIAL_RATIO,
    ),
    sources=(
        LI_SELIG_1996,
        ROSE_DOC,
    ),
    tables={"soils": SOILS},
    combination="equivalent cycles at the largest run pressure, k = m / b (exact)",
    calibrated=("a_scale",),
)


def depth_factor(params: Mapping) -> float:
    """``integral_0^H (sigma_d(z) / p_f)**m dz`` in m for the 2:1 spread (Gauss-Legendre)."""
    soil = SOILS[str(params["soil"])]
    h, b, ln = (
        params["layer_thickness_m"],
        params["formation_width_m"],
        params["formation_length_m"],
    )
    z = 0.5 * h * (_GL_X + 1.0)
    ratio = b * ln / ((b + z) * (ln + z))
    return float(0.5 * h * np.sum(_GL_W * ratio ** soil["m"]))


def constant_load_mm(p_kPa: np.ndarray, n: np.ndarray, params: Mapping) -> np.ndarray:
    """Closed form for a constant formation pressure, mm: ``10 a (p/sigma_s)**m N**b * depth``."""
    soil = SOILS[str(params["soil"])]
    n = np.maximum(np.asarray(n, dtype=float), 0.0)
    rel = np.asarray(p_kPa, dtype=float) / params["static_strength_kPa"]
    # percent strain -> m per m is /100, m -> mm is *1000: factor 10
    a = soil["a"] * params.get("a_scale", 1.0)
    return 10.0 * a * rel ** soil["m"] * n ** soil["b"] * depth_factor(params)


def load_exponent(params: Mapping) -> float:
    soil = SOILS[str(params["soil"])]
    return soil["m"] / soil["b"]


def check(p_kPa: np.ndarray, params: Mapping) -> list[str]:
    """Warnings: where the formation stress reaches the static strength, the model is outside
    its range (Li & Selig 1996 fit stresses below failure)."""
    over = int(np.count_nonzero(np.asarray(p_kPa) >= params["static_strength_kPa"]))
    if over:
        return [
            f"li-selig: the subgrade pressure reaches the static strength "
            f"({params['static_strength_kPa']:g} kPa) at {over} sleeper(s): "
            "outside the model's range"
        ]
    return []


def coefficients(params: Mapping) -> np.ndarray:
    """``(10 a a_scale depth / sigma_s**m,)``: the closed form is ``c p**m N**b``."""
    soil = SOILS[str(params["soil"])]
    a = soil["a"] * params["a_scale"]
    return np.array(
        [10.0 * a * depth_factor(params) / params["static_strength_kPa"] ** soil["m"]]
    )


def bases(p_kPa: np.ndarray, n: np.ndarray, params: Mapping) -> np.ndarray:
    """``(p**m N**b,)`` for :func:`coefficients` (the soil's m, b)."""
    soil = SOILS[str(params["soil"])]
    n = np.maximum(np.asarray(n, dtype=float), 0.0)
    return (np.asarray(p_kPa, dtype=float) ** soil["m"] * n ** soil["b"])[None]


MODEL = ForecastModel(
    SPEC, constant_load_mm, load_exponent, check, coefficients=coefficients, bases=bases
)
