"""The random part of the settlement: its spread from sleeper to sleeper, linked to its mean.

A homogeneous section settles almost uniformly in a pressure-driven model, and the D1 band
removes a uniform settlement; what degrades the longitudinal level in the field is the
differential settlement from sleeper to sleeper (Abadi et al. 2016: "differential settlement
... cannot easily be modelled or predicted ... Thus the total plastic (permanent) settlement
is often used as a proxy for the potential for the development of differential settlement";
Dahlberg 2001 reviews the settlement models the same way). The link used here (its form and
figures **assumed**, in the spirit of that proxy): the D1-band standard deviation of the
random part over a section is proportional to the section's mean settlement,

    sd_random_mm(t) = differential_ratio * mean_settlement_mm(t)

added in quadrature to the D1 SD of the modelled (deterministic) settlement profile (the two
taken as uncorrelated). The ratio is one parameter of every model (``DIFFERENTIAL_RATIO``).
From SD recordings alone it is not separable from the model's settlement scale (both
multiply the SD growth): the calibration fits the model's track-specific parameters at the
stated ratio, and the ratio's range widens the band of an uncalibrated forecast.
"""

from __future__ import annotations

import numpy as np

from trackvib.forecast.models.base import Parameter

ABADI_2016 = (
    "Abadi, T., Le Pen, L., Zervos, A. and Powrie, W. (2016) A review and evaluation of ballast "
    "settlement models using results from the Southampton Railway Testing Facility (SRTF). "
    "Procedia Engineering 143, 999-1006 (abstract: the total plastic settlement as the proxy "
    "for differential settlement)"
)
DAHLBERG_2001 = (
    "Dahlberg, T. (2001) Some railroad settlement models - a critical review. Proc. IMechE "
    "Part F 215(4), 289-300 (differential settlement as what degrades the track geometry; "
    "section not checked here)"
)

DIFFERENTIAL_RATIO = Parameter(
    "differential_ratio",
    0.1,
    "-",
    f"link: {ABADI_2016}; {DAHLBERG_2001}; the proportional form and the value are assumed",
    "D1-band SD of the sleeper-to-sleeper (random) settlement per mm of mean settlement",
    range=(0.03, 0.3),
    range_source="assumed",
)


def random_sd_mm(mean_settlement_mm: np.ndarray, ratio: float) -> np.ndarray:
    """The D1 SD of the random part of the settlement, mm: ``ratio * mean_settlement_mm``."""
    return ratio * np.asarray(mean_settlement_mm, dtype=float)
