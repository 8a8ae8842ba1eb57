"""The windows of a line study: each models its own stretch plus a run-in and a run-out margin.

Margins come from the track's decay length and the vehicle (docs/study.md):

- the decay length of the rail on its support, ``1/beta`` with ``beta = (k / (4 E I))^(1/4)``
  (beam on an elastic foundation: Hetenyi, "Beams on Elastic Foundation", 1946, ch. II;
  Esveld, "Modern Railway Track", 2nd ed. 2001, sec. 6.2 "Zimmermann"), ``k`` the support
  modulus per metre of rail: pad, ballast and subgrade in series per rail seat, divided by the
  sleeper spacing. The static deflection under a wheel decays as ``exp(-beta x)``;
- the longest decay length of the line (its softest track: the base track and every section)
  sets the rail needed at the model ends and behind the last wheel;
- the vehicle's wheel extent (first to last wheel) and length over buffers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trackvib.solver.active import decay_length_m
from trackvib.solver.errors import ErrorList
from trackvib.solver.merge import merge_cars, merge_overrides, preset_track_dict
from trackvib.solver.resolve import (
    END_MARGIN_M,
    RUN_IN_M,
    RUN_OUT_M,
    track_properties,
    vehicle_model,
)
from trackvib.solver.scenario import TrackOverrides, parse_scenario
from trackvib.solver.track import TrackProperties

# Decay lengths of rail between a wheel and a model end (chosen, assumed): exp(-4 pi) = 3.5e-6
# of the deflection under the wheel is left there, the ~12 decay lengths the solver's
# END_MARGIN_M stands for on the preset tracks (resolve.py).
BOUNDARY_DECAY_LENGTHS = 4 * math.pi
# Decay lengths the last wheel runs past the own stretch's end (chosen, assumed): exp(-2 pi) =
# 0.2 % of its deflection bowl is left at the end, so the envelopes there are complete (the
# solver's RUN_OUT_M, 5 m, stands for ~6 decay lengths).
TAIL_DECAY_LENGTHS = 2 * math.pi
# Time constants of the vehicle's slowest sprung mode the leading wheel runs before the own
# stretch (chosen, assumed): exp(-3) = 5 % of the start-up transient is left. Measured on the
# coach over FRA class 5 at 120 km/h (docs/study.md): the stitched envelope then matches a
# single run to ~0.5 %, against ~2.5 % after one vehicle length only.
SETTLE_TIME_CONSTANTS = 3.0
# ... but at most this far (chosen, assumed), so that a lightly damped body (the CC2600's body
# bounce, zeta ~ 2 %, tau ~ 4.7 s) does not make every window's run-in hundreds of metres; the
# basis then says the vehicle's slowest motion is only partly re-established.
MAX_SETTLE_M = 200.0
# Default window own stretch (chosen, assumed): a quarter of the range, so that a study spreads
# over a few workers, but at least MIN_DEFAULT_WINDOW_M and at most DEFAULT_WINDOW_M. The solver
# integrates only the track near the vehicle (solver/active.py), so a window's cost grows with
# its length, not its square: long windows pay the margins (~180 m for the coach at 120 km/h)
# less often. A 1000 m window of the coach at 120 km/h is ~140,000 steps, ~10 s wall on this
# shared 2-core machine (bench/study_core_bench.py).
DEFAULT_WINDOW_M = 1000.0
MIN_DEFAULT_WINDOW_M = 250.0
DEFAULT_WINDOWS = 4
# Simulated time a default window may take for the slowest run, s (chosen, assumed): below the
# solver's 120 s cap on one run (resolve.MAX_DURATION_S), so slow trains get shorter windows.
MAX_WINDOW_RUN_S = 100.0
MIN_WINDOW_M = 20.0  # the shortest own stretch (the study schema's lower bound)


@dataclass(frozen=True)
class Margins:
    """Rail modelled before and after a window's own stretch, m, and why (``basis``)."""

    run_in_m: float
    run_out_m: float
    decay_length_m: float  # the line's longest 1/beta, m
    boundary_m: float  # rail behind the last wheel at the start and ahead of the leading one
    settle_m: float  # leading wheel's run on the model before the own stretch
    tail_m: float  # last wheel's run past the own stretch's end
    vehicle_extent_m: float  # first to last wheel
    basis: str

    def to_dict(self) -> dict:
        return {"run_in_m": self.run_in_m, "run_out_m": self.run_out_m, "basis": self.basis}


@dataclass(frozen=True)
class Window:
    """One window: it reports ``[from_m, to_m)`` and models ``[model_from_m, model_to_m]``."""

    index: int
    from_m: float
    to_m: float
    model_from_m: float
    model_to_m: float

    @property
    def model_length_m(self) -> float:
        return self.model_to_m - self.model_from_m


@dataclass(frozen=True)
class WindowPlan:
    windows: tuple[Window, ...]
    margins: Margins
    window_m: float  # the largest own stretch asked for, m


def _props(track, sections) -> list[TrackProperties]:
    """Resolved track properties of the line's base track and of each section."""
    sc = parse_scenario(
        {
            "vehicle": {"type": "moving_load", "loads_kN": [1]},
            "track": track,
            "speed_kmh": 0,
            "duration_s": 1,
        }
    )
    base = preset_track_dict(sc.track)
    errors = ErrorList()
    out = [track_properties(base, ["track"], errors)]
    for i, sec in enumerate(sections):
        over = TrackOverrides.model_validate(sec.get("track") or {})
        out.append(track_properties(merge_overrides(base, over), ["sections", i, "track"], errors))
    errors.raise_if_any()
    return out


def slowest_time_constant_s(veh) -> float:
    """1 / (smallest decay rate) of the vehicle's sprung modes with its wheels held, s (0 for a
    vehicle without sprung masses): the eigenvalues lambda of M x'' + C x' + K x = 0 decay as
    exp(Re(lambda) t)."""
    keep = np.setdiff1d(np.arange(veh.n_dofs), veh.wheel_dof[veh.wheel_dof >= 0])
    if keep.size == 0:
        return 0.0
    M, C, K = (a[np.ix_(keep, keep)] for a in (veh.mass, veh.damping, veh.stiffness))
    n = keep.size
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    rates = -np.linalg.eigvals(A).real
    rates = rates[rates > 1e-9]
    return float(1.0 / rates.min()) if rates.size else 0.0


def _vehicle(vehicle):
    sc = parse_scenario({"vehicle": vehicle, "speed_kmh": 0, "duration_s": 1})
    errors = ErrorList()
    model = vehicle_model(sc.vehicle, merge_cars(sc.vehicle), errors)
    errors.raise_if_any()
    return model


def margins_for(track, sections: list[dict], vehicle, speed_kmh: float) -> Margins:
    """Run-in and run-out margins for a line's track (preset name or TrackSpec dict), its
    sections (dicts with optional ``track`` overrides) and one vehicle (preset name or spec)
    at ``speed_kmh``.

    - boundary = max(END_MARGIN_M, 4 pi / beta): rail behind the last wheel at the start and
      ahead of the leading wheel at the end;
    - settle = max(RUN_IN_M, vehicle length, min(3 tau v, MAX_SETTLE_M)): the leading
      wheel's run before the own stretch, tau the slowest sprung mode's time constant, so
      the start-up transient is over (the vehicle's own motion on the rail is re-established);
    - tail = max(RUN_OUT_M, 2 pi / beta): the last wheel's run past the own stretch's end;
    - run_in = boundary + wheel extent + settle; run_out = tail + wheel extent + boundary.

    Raises ScenarioError for a track or vehicle the solver would reject."""
    lengths = [decay_length_m(p) for p in _props(track, sections)]
    ld = max(lengths)
    veh = _vehicle(vehicle)
    extent = veh.wheel_extent_m
    length = veh.front_overhang_m + extent + veh.rear_overhang_m
    tau = slowest_time_constant_s(veh)
    settle_v = SETTLE_TIME_CONSTANTS * tau * speed_kmh / 3.6
    boundary = max(END_MARGIN_M, BOUNDARY_DECAY_LENGTHS * ld)
    settle = max(RUN_IN_M, length, min(settle_v, MAX_SETTLE_M))
    tail = max(RUN_OUT_M, TAIL_DECAY_LENGTHS * ld)
    run_in = boundary + extent + settle
    run_out = tail + extent + boundary
    basis = (
        f"decay length 1/beta = {ld:.3f} m (beta = (k/4EI)^(1/4), softest track of the line); "
        f"rail beyond the outer wheels max({END_MARGIN_M:g} m, 4 pi/beta) = {boundary:.2f} m; "
        f"wheels span {extent:.2f} m; the leading wheel runs max({RUN_IN_M:g} m, vehicle "
        f"length {length:.2f} m, 3 x {tau:.3f} s (slowest sprung mode) at {speed_kmh:g} km/h "
        f"= {settle_v:.2f} m) = {settle:.2f} m before the stretch; the last wheel runs "
        f"max({RUN_OUT_M:g} m, 2 pi/beta) = {tail:.2f} m past it. run-in = {boundary:.2f} + "
        f"{extent:.2f} + {settle:.2f} = {run_in:.2f} m, run-out = {tail:.2f} + {extent:.2f} "
        f"+ {boundary:.2f} = {run_out:.2f} m"
    )
    if settle_v > MAX_SETTLE_M:
        basis += (
            f"; the settling run is capped at {MAX_SETTLE_M:g} m: "
            f"{100 * math.exp(-MAX_SETTLE_M / (speed_kmh / 3.6 * tau)):.0f} % of the vehicle's "
            "slowest start-up motion is left when the leading wheel enters the stretch"
        )
    return Margins(run_in, run_out, ld, boundary, settle, tail, extent, basis)


def combined(margins: list[Margins]) -> Margins:
    """The margins that suit every run of a study (the largest of each), one window plan."""
    worst = max(margins, key=lambda m: (m.run_in_m, m.run_out_m))
    run_in = max(m.run_in_m for m in margins)
    run_out = max(m.run_out_m for m in margins)
    if run_in == worst.run_in_m and run_out == worst.run_out_m:
        return worst
    return Margins(
        run_in,
        run_out,
        worst.decay_length_m,
        worst.boundary_m,
        worst.settle_m,
        worst.tail_m,
        worst.vehicle_extent_m,
        f"the largest margins of the runs: run-in {run_in:.2f} m, run-out {run_out:.2f} m; "
        + "; ".join(m.basis for m in margins),
    )


def default_window_m(
    length_m: float, margins: Margins, slowest_speed_kmh: float | None = None
) -> float:
    """The planner's own stretch for a range of ``length_m``, m: a quarter of it within
    MIN_DEFAULT_WINDOW_M..DEFAULT_WINDOW_M, and short enough that the slowest run crosses
    stretch and margins in MAX_WINDOW_RUN_S (at least MIN_WINDOW_M)."""
    w = min(DEFAULT_WINDOW_M, max(MIN_DEFAULT_WINDOW_M, length_m / DEFAULT_WINDOWS))
    if slowest_speed_kmh is not None and slowest_speed_kmh > 0:
        reach = slowest_speed_kmh / 3.6 * MAX_WINDOW_RUN_S - margins.run_in_m - margins.run_out_m
        w = min(w, max(MIN_WINDOW_M, reach))
    return w


def plan_windows(
    from_m: float,
    to_m: float,
    margins: Margins,
    window_m: float | None = None,
    sleeper_spacing_m: float = 0.6,
    slowest_speed_kmh: float | None = None,
) -> WindowPlan:
    """Split ``[from_m, to_m)`` into n = ceil(length / window_m) equal windows (the last ends
    exactly at ``to_m``; ``window_m`` default: ``default_window_m``); each models its stretch
    plus the margins, its ends rounded outwards to the sleeper grid from chainage 0 (sleepers
    at (k + 1/2) spacing), so every window and a single run over the range put the sleepers at
    the same chainages."""
    if not to_m > from_m:
        raise ValueError(f"to_m ({to_m:g} m) must be greater than from_m ({from_m:g} m)")
    w = (
        default_window_m(to_m - from_m, margins, slowest_speed_kmh)
        if window_m is None
        else float(window_m)
    )
    if not w > 0:
        raise ValueError(f"window_m must be positive, got {window_m!r}")
    n = max(1, math.ceil((to_m - from_m) / w * (1 - 1e-12)))
    edges = [from_m + (to_m - from_m) * i / n for i in range(n)] + [to_m]
    s = sleeper_spacing_m
    windows = []
    for i in range(n):
        a, b = edges[i], edges[i + 1]
        lo = math.floor((a - margins.run_in_m) / s + 1e-9) * s
        hi = math.ceil((b + margins.run_out_m) / s - 1e-9) * s
        windows.append(Window(i, a, b, round(lo, 9), round(hi, 9)))
    return WindowPlan(tuple(windows), margins, w)
