"""A window that moves with the train: only the track near the vehicle is integrated.

On a long model most of the rail is either still at rest ahead of the train or has come back
to rest behind it, yet every Newmark step solves all of it. Here the run is cut into segments
of the leading wheel's travel; each segment integrates only the DOFs from ``margin`` behind the
last wheel to ``margin`` ahead of the leading one (over the whole segment). Every other DOF
holds its displacement with zero velocity and acceleration: ahead of the train that is the
static equilibrium of the start, behind it the state the rail had when it left the active
stretch. The held DOFs act on the active ones through the track stiffness (``hold_force``),
and each segment factorises its own active block.

The margin is ``ACTIVE_MARGIN_DECAY_LENGTHS`` decay lengths ``1/beta`` of the softest track in
the model (Hetenyi 1946, ch. II; Esveld 2001, sec. 6.2: the deflection
bowl decays as ``exp(-beta x)``), at least ``MIN_ACTIVE_MARGIN_M``.
tests/test_moving_window.py compares the results with the whole track integrated.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .kernel import ActiveRange
from .properties import TrackProperties

# Decay lengths of rail kept active behind the last wheel and ahead of the leading one (chosen,
# assumed): the static bowl is down to exp(-8 pi) = 1e-11 there. What the held rail cuts off
# is the ringing the wheels leave behind and the small motion ahead of them: with 8 pi every
# history and envelope stays within 0.01 % of the whole track's, with 4 pi (where the static
# bowl alone would be down to 3.5e-6) the monitored rail accelerations were 0.3-0.6 % off
# (tests/test_moving_window.py).
ACTIVE_MARGIN_DECAY_LENGTHS = 8 * math.pi
# ... but at least this much rail (chosen, assumed), the solver's END_MARGIN_M.
MIN_ACTIVE_MARGIN_M = 10.0
# The leading wheel's travel per segment, m (chosen, assumed; bench/moving_window_bench.py): a
# longer segment integrates more rail per step, a shorter one factorises more often.
SEGMENT_M = 20.0
# Above this share of the critical speed the whole track is integrated (chosen): the deflection
# bowl spreads without bound as v -> v_cr.
MAX_CRITICAL_SPEED_RATIO = 0.9
# The moving window is used only when it integrates at most this share of the model's DOFs on
# average (chosen): on a short model it would save little and change the arithmetic.
MAX_ACTIVE_SHARE = 0.5


def decay_length_m(props: TrackProperties) -> float:
    """1/beta, m: beta = (k / (4 E I))^(1/4), k = the rail seat's pad, ballast and subgrade
    springs in series per sleeper spacing (N/m per m of rail); Hetenyi 1946, ch. II."""
    k = props.support_stiffness_N_per_m / props.sleeper_spacing_m
    beta = (k / (4.0 * props.E_Pa * props.I_m4)) ** 0.25
    return 1.0 / beta


def critical_speed_m_per_s(props: TrackProperties, support_factor: float = 1.0) -> float:
    """v_cr = (4 k E I / m^2)^(1/4), m/s, of the rail as a beam on a Winkler foundation
    (Fryba, "Vibration of Solids and Structures under Moving Loads", 3rd ed. 1999, ch. 1),
    with k the seat springs in series per spacing scaled by ``support_factor`` and m the rail
    plus its sleeper and ballast block per spacing (they move with the rail at these
    frequencies; the heavier mass gives the lower, safer v_cr)."""
    k = support_factor * props.support_stiffness_N_per_m / props.sleeper_spacing_m
    m = props.mass_kg_per_m + (props.sleeper_mass_kg + props.ballast_mass_kg) / (
        props.sleeper_spacing_m
    )
    return (4.0 * k * props.E_Pa * props.I_m4 / m**2) ** 0.25


def active_margin_m(
    props: list[TrackProperties], support_factor_min: float = 1.0, speed_m_per_s: float = 0.0
) -> float:
    """Rail kept active behind the last wheel and ahead of the leading one, m, from the
    longest decay length of the tracks in the model (inf: too near the critical speed).

    A support scaled by ``support_factor_min`` (soft spots) has a decay length longer by at
    most its -1/4th power (the pad is not scaled, so the seat softens less). At a speed v the
    steady deflection of a load on the beam decays as exp(-beta sqrt(1 - (v/v_cr)^2) |x|)
    (the roots of E I r^4 + m v^2 r^2 + k = 0), so the decay length grows by 1/sqrt(1 - a^2)."""
    f = min(1.0, support_factor_min)
    longest = 0.0
    for p in props:
        a = speed_m_per_s / critical_speed_m_per_s(p, f)
        if a >= MAX_CRITICAL_SPEED_RATIO:
            return math.inf
        longest = max(longest, decay_length_m(p) / f**0.25 / math.sqrt(1.0 - a * a))
    return max(MIN_ACTIVE_MARGIN_M, ACTIVE_MARGIN_DECAY_LENGTHS * longest)


@dataclass(frozen=True)
class Segment:
    """Steps ``step_begin:step_end`` integrate the DOFs and sleepers of ``active``."""

    step_begin: int
    step_end: int
    active: ActiveRange


def segment_steps(leading_position_m: np.ndarray, segment_m: float) -> np.ndarray:
    """Step boundaries (first 0, last the step count) where the leading wheel's travel since
    the start passes a multiple of ``segment_m``; a standing vehicle is one segment."""
    n_steps = leading_position_m.size - 1
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(leading_position_m)))])
    marks = np.arange(segment_m, travel[-1], segment_m)
    cuts = np.searchsorted(travel, marks)
    return np.unique(np.concatenate([[0], cuts[(cuts > 0) & (cuts < n_steps)], [n_steps]]))


def active_range(
    node_x_m: np.ndarray,
    rail_w_dof: np.ndarray,
    sleeper_node: np.ndarray,
    n_dofs: int,
    x_from_m: float,
    x_to_m: float,
) -> ActiveRange:
    """The DOFs and sleepers of the rail nodes from the last node at or before ``x_from_m`` to
    the first at or after ``x_to_m`` (DOFs are numbered along the track, node by node, each
    sleeper's DOFs after its rail node: ``mesh.py``)."""
    n_lo = max(0, int(np.searchsorted(node_x_m, x_from_m, side="right")) - 1)
    n_hi = min(node_x_m.size - 1, int(np.searchsorted(node_x_m, x_to_m, side="left")))
    dof_lo = int(rail_w_dof[n_lo])
    dof_hi = int(rail_w_dof[n_hi + 1]) if n_hi + 1 < node_x_m.size else n_dofs
    k_lo = int(np.searchsorted(sleeper_node, n_lo, side="left"))
    k_hi = int(np.searchsorted(sleeper_node, n_hi, side="right"))
    return ActiveRange(dof_lo, dof_hi, k_lo, k_hi)


def plan_segments(
    leading_position_m: np.ndarray,
    wheel_offset_m: np.ndarray,
    node_x_m: np.ndarray,
    rail_w_dof: np.ndarray,
    sleeper_node: np.ndarray,
    n_dofs: int,
    margin_m: float,
    segment_m: float = SEGMENT_M,
) -> tuple[Segment, ...]:
    """The segments of a run: each integrates from ``margin_m`` behind the last wheel to
    ``margin_m`` ahead of the leading one, over its steps (wheel ``w`` is at
    ``leading_position_m - wheel_offset_m[w]``)."""
    cuts = segment_steps(leading_position_m, segment_m)
    out = []
    for n0, n1 in itertools.pairwise(cuts):
        lead = leading_position_m[n0 : n1 + 1]
        x_from = float(lead.min() - wheel_offset_m.max() - margin_m)
        x_to = float(lead.max() - wheel_offset_m.min() + margin_m)
        rng = active_range(node_x_m, rail_w_dof, sleeper_node, n_dofs, x_from, x_to)
        out.append(Segment(int(n0), int(n1), rng))
    return tuple(out)


def active_share(segments: tuple[Segment, ...], n_dofs: int) -> float:
    """The step-weighted share of the model's DOFs the segments integrate."""
    steps = sum(s.step_end - s.step_begin for s in segments)
    if steps == 0 or n_dofs == 0:
        return 1.0
    work = sum((s.step_end - s.step_begin) * (s.active.dof_hi - s.active.dof_lo) for s in segments)
    return work / (steps * n_dofs)


def moving_segments(
    mode: str,
    initial_state: str,
    props: list[TrackProperties],
    support_factor_min: float,
    max_speed_m_per_s: float,
    leading_position_m: np.ndarray,
    wheel_offset_m: np.ndarray,
    node_x_m: np.ndarray,
    rail_w_dof: np.ndarray,
    sleeper_node: np.ndarray,
    n_dofs: int,
) -> tuple[Segment, ...] | None:
    """The moving window's segments, or None where the whole track is to be integrated:
    asked so (``mode`` "off"), an unloaded start (the whole track moves from t = 0), a speed
    near the track's critical speed, or a model short enough that the window would integrate
    more than ``MAX_ACTIVE_SHARE`` of it.
    The solver (``integration.run``) and the cost estimate both decide here."""
    if mode == "off" or initial_state != "static_equilibrium":
        return None
    margin = active_margin_m(props, support_factor_min, max_speed_m_per_s)
    if not math.isfinite(margin):
        return None
    segments = plan_segments(
        leading_position_m,
        wheel_offset_m,
        node_x_m,
        rail_w_dof,
        sleeper_node,
        n_dofs,
        margin,
    )
    if active_share(segments, n_dofs) > MAX_ACTIVE_SHARE:
        return None
    return segments


def hold_force(
    force_N: np.ndarray, stiffness: sp.csr_matrix, u: np.ndarray, active: ActiveRange
) -> np.ndarray:
    """The active rows' load with the held DOFs at their displacements ``u``: the applied
    force minus the stiffness coupling to the held DOFs, N (rows outside: the applied force).

    With a held DOF's velocity and acceleration zero, its mass and damping terms in the
    Newmark right-hand side cancel those of the effective matrix, leaving only ``K u``."""
    lo, hi = active.dof_lo, active.dof_hi
    held = u.copy()
    held[lo:hi] = 0.0
    f = np.array(force_N, dtype=float, copy=True)
    f[lo:hi] -= stiffness[lo:hi] @ held
    return f
