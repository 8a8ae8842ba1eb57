"""Mid-chord offset of a rail's profile: the "deviation from uniform profile on either rail at
the mid-ordinate of a 62-foot chord" that the US Track Safety Standards limit (49 CFR 213.63,
table of track surface; https://www.ecfr.gov/current/title-49/subtitle-B/chapter-II/part-213/
subpart-C/section-213.63).

Definition used here: MCO(x) = z(x) - (z(x - L/2) + z(x + L/2)) / 2, the level at the chord's
middle less the chord's own level there, with L the chord length (m). Sign convention: the
recordings are stored dip-negative (a low spot has z < 0), so a dip gives a negative offset;
the regulation limits the magnitude, and the quantity checked is |MCO|. The chord ends are read
by linear interpolation between samples (assumed); where an end falls outside the recording the
offset is not defined (NaN)."""

from __future__ import annotations

import numpy as np

FOOT_M = 0.3048  # international foot, exactly
CHORD_62FT_M = 62 * FOOT_M  # 18.8976 m, the chord of 49 CFR 213.63


def mid_chord_offset(
    chainage_m: np.ndarray, level: np.ndarray, chord_m: float = CHORD_62FT_M
) -> np.ndarray:
    """MCO of ``level`` (any length unit; the result is in the same unit) at each chainage of
    ``chainage_m`` (m, strictly increasing) for a chord of ``chord_m`` metres centred there;
    NaN where the chord reaches outside the recording."""
    x = np.asarray(chainage_m, dtype=float)
    z = np.asarray(level, dtype=float)
    if x.shape != z.shape or x.ndim != 1 or x.size < 2:
        raise ValueError("chainage_m and level must be 1-D, the same length, >= 2 samples")
    if chord_m <= 0:
        raise ValueError("chord_m must be positive")
    half = 0.5 * chord_m
    tol = 1e-9 * max(1.0, chord_m)
    ends = (np.interp(x - half, x, z) + np.interp(x + half, x, z)) / 2
    out = z - ends
    outside = (x - half < x[0] - tol) | (x + half > x[-1] + tol)
    out[outside] = np.nan
    return out
