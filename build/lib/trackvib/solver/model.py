"""The assembled, immutable inputs of one integration: the track and the wheels' path."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import share
from .resolve import Resolved
from .statics import static_track, stiffness_factor
from .track import TrackModel, assemble_track

if TYPE_CHECKING:  # for the annotation only: excitation.py imports the engine today
    from scipy.sparse.linalg import SuperLU

    from .excitation import Excitation


@dataclass(frozen=True)
class Model:
    """The assembled, immutable inputs of one integration."""

    res: Resolved
    excitation: Excitation
    track: TrackModel
    time_s: np.ndarray  # (steps + 1,)
    leading_position_m: np.ndarray  # (steps + 1,)
    contact_dofs: np.ndarray  # (steps + 1, wheels, 4) rail DOFs under each wheel
    contact_shape: np.ndarray  # (steps + 1, wheels, 4) shape-function values there
    contact_section: np.ndarray  # (steps + 1, wheels) section index (-1 outside every section)
    contact_sleeper: np.ndarray  # (steps + 1, wheels) nearest sleeper (force envelope bin)
    self_weight_u: np.ndarray  # track displacements under its own weight, m
    static_wheel_loads_N: np.ndarray
    # the stiffness's sparse LU factor, shared by the static solves (None: singular, or voids)
    static_factor: SuperLU | None = None
    # the content key of the track's assembly (``share``: what its factors are shared by)
    track_key: str | None = None


def sections_of(x: np.ndarray, res: Resolved) -> np.ndarray:
    """Index of the section holding each chainage ``x`` (m); -1 outside every section."""
    out = np.full(x.shape, -1, dtype=np.int64)
    for i, s in enumerate(res.sections):
        out[(x >= s.start_m) & (x < s.end_m)] = i
    return out


def nearest_sleepers(x: np.ndarray, sleeper_x_m: np.ndarray) -> np.ndarray:
    """Index of the sleeper nearest each chainage ``x`` (m); ties go to the later sleeper."""
    mid = 0.5 * (sleeper_x_m[1:] + sleeper_x_m[:-1])
    return np.searchsorted(mid, x, side="right").astype(np.int64)


def build_model(
    res: Resolved, excitation: Excitation, tick: Callable[[], None] | None = None
) -> Model:
    """Assemble the track and the wheels' path over it. ``tick()``, if given, is called
    during the assembly and between the stages after it (where the caller may stop the run
    by raising: the assembly of a long track takes seconds)."""
    tick = tick or (lambda: None)
    key = track_key(res, excitation)
    track, factor, u_shared = share.shared(
        "track", key, lambda: _prepared_track(res, excitation, tick)
    )
    tick()
    t_all = res.step_times_s()
    x_wheels = res.wheel_positions_m()
    x_lead = x_wheels[:, 0] + res.vehicle.wheel_offset_m[0]
    c_dofs, c_N = track.locate(x_wheels)
    tick()
    u_ref = np.array(u_shared)  # the kernel's own (writeable) copy
    tick()
    return Model(
        res,
        excitation,
        track,
        t_all,
        x_lead,
        np.ascontiguousarray(c_dofs, dtype=np.int64),
        np.ascontiguousarray(c_N),
        sections_of(x_wheels, res),
        nearest_sleepers(x_wheels, track.sleeper_x_m),
        u_ref,
        res.vehicle.static_wheel_loads_N(),
        factor,
        key,
    )


def track_key(res: Resolved, excitation: Excitation) -> str:
    """The content key of everything the track's assembly, its static factor and its
    self-weight solution depend on (``share.content_key``): not the vehicle, not the
    irregularity."""
    s = res.scenario
    return share.content_key(
        "track",
        s.track_length_m,
        tuple(res.regions),
        tuple(excitation.voids),
        bool(s.track_gravity),
        s.initial_state,
        excitation.stiffness_factor,
        excitation.support_factors,
    )


def _prepared_track(
    res: Resolved, excitation: Excitation, tick: Callable[[], None]
) -> tuple[TrackModel, SuperLU | None, np.ndarray]:
    """Assemble the track; its stiffness's factor where a static solve needs it (None:
    singular, or voids) and its displacements under its own weight (zeros without gravity)."""
    s = res.scenario
    track = assemble_track(
        s.track_length_m,
        list(res.regions),
        excitation.voids,
        gravity=s.track_gravity,
        stiffness_factor=excitation.stiffness_factor,
        support_factors=excitation.support_factors,
        tick=tick,
    )
    static = s.track_gravity or s.initial_state == "static_equilibrium"
    factor = stiffness_factor(track.stiffness) if static and not track.voids else None
    u_ref = (
        static_track(track, track.gravity_N, factor=factor)[0]
        if s.track_gravity
        else np.zeros(track.n_dofs)
    )
    return track, factor, u_ref
