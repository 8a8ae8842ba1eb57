"""Track geometry recordings: the mid-chord offset of a 62 ft chord (chord.py, 49 CFR 213.63),
the EN 13848 D1 longitudinal level, its standard deviation per
window and isolated defects (en13848.py), and parsing / validating a recording (recording.py).
Pure functions on arrays: no web, no database."""

from trackvib.geometry.chord import CHORD_62FT_M, FOOT_M, mid_chord_offset
from trackvib.geometry.en13848 import (
    D1_MAX_WAVELENGTH_M,
    D1_MIN_WAVELENGTH_M,
    IsolatedDefect,
    WindowSD,
    d1_filter,
    d1_response,
    isolated_defects,
    sd_per_window,
    window_grid,
)
from trackvib.geometry.recording import (
    Profile,
    RecordingError,
    parse_csv,
    profile_from_arrays,
    read_csv,
)

__all__ = [
    "CHORD_62FT_M",
    "D1_MAX_WAVELENGTH_M",
    "D1_MIN_WAVELENGTH_M",
    "FOOT_M",
    "IsolatedDefect",
    "Profile",
    "RecordingError",
    "WindowSD",
    "d1_filter",
    "d1_response",
    "isolated_defects",
    "mid_chord_offset",
    "parse_csv",
    "profile_from_arrays",
    "read_csv",
    "sd_per_window",
    "window_grid",
]
