"""Line studies, the pure part: plan the windows of a stretch of a line, write each window's
scenario, and stitch the window results back into per-section values and envelopes.

No web, database or queue here (see docs/study.md). The API:

- ``margins_for(track, sections, vehicle) -> Margins``: run-in / run-out from the decay length
  and the vehicle (``decay_length_m(props)`` is the formula on its own);
- ``plan_windows(from_m, to_m, margins, window_m=None, sleeper_spacing_m=0.6,
  slowest_speed_kmh=None) -> WindowPlan`` (``default_window_m`` when no ``window_m``);
- ``combined(margins_list) -> Margins``: the margins that suit every run of a study;
- ``window_scenario(window, track=..., sections=..., vehicle=..., speed_kmh=...,
  irregularity=None, extra=None) -> dict``: the scenario of one window x run, with
  ``RecordedProfile(chainage_m, level_mm, run_in_profile=None)`` for a recording
  (``run_in_profile``: one of ``RUN_IN_PROFILES``, what the margins meet beyond it);
- ``unmeasured_stretches(profile, windows) -> [(start_m, end_m)]``: where no measured
  geometry existed (margins only);
- ``stitch_sections(line_sections, pieces) -> list[dict]`` and
  ``stitch_envelope(pieces) -> dict``, with ``pieces`` a list of (Window, result dict).
"""

from .scenario import (
    DEFAULT_RUN_IN_PROFILE,
    RUN_IN_PROFILE_LABELS,
    RUN_IN_PROFILES,
    RecordedProfile,
    unmeasured_stretches,
    window_scenario,
)
from .stitch import (
    ENVELOPE_QUANTITIES,
    SECTION_MAXIMA,
    SECTION_MINIMA,
    stitch_envelope,
    stitch_sections,
)
from .windows import (
    DEFAULT_WINDOW_M,
    Margins,
    Window,
    WindowPlan,
    combined,
    decay_length_m,
    default_window_m,
    margins_for,
    plan_windows,
)

__all__ = [
    "DEFAULT_RUN_IN_PROFILE",
    "DEFAULT_WINDOW_M",
    "ENVELOPE_QUANTITIES",
    "RUN_IN_PROFILES",
    "RUN_IN_PROFILE_LABELS",
    "SECTION_MAXIMA",
    "SECTION_MINIMA",
    "Margins",
    "RecordedProfile",
    "Window",
    "WindowPlan",
    "combined",
    "decay_length_m",
    "default_window_m",
    "margins_for",
    "plan_windows",
    "stitch_envelope",
    "stitch_sections",
    "unmeasured_stretches",
    "window_scenario",
]
