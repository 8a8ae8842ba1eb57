"""Ballasted track (per rail): FE rail on discrete pads, sleepers, ballast blocks, subgrade.

``assemble_track`` meshes the track (``mesh.py``: chainages, elements, DOF numbering) and
assembles its matrices once (``assembly.py``); ``TrackModel`` holds the result. The
parameter types live in ``properties.py`` and are re-exported here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np
import scipy.sparse as sp

from .assembly import assemble
from .beam import shape_values
from .mesh import build_mesh, props_at, rail_nodes, sleeper_positions, track_start_m
from .properties import Region, TrackProperties, Void

__all__ = [
    "Region",
    "TrackModel",
    "TrackProperties",
    "Void",
    "assemble_track",
    "props_at",
    "rail_nodes",
    "sleeper_positions",
    "track_start_m",
]


@dataclass(frozen=True)
class TrackModel:
    """Assembled linear track: sparse M, C, K (free DOFs), gravity and index maps."""

    length_m: float
    node_x_m: np.ndarray  # (nodes,)
    element_nodes: np.ndarray  # (elements, 2)
    element_length_m: np.ndarray
    element_phi: np.ndarray  # shear parameter per element (0: Euler-Bernoulli)
    rail_w_dof: np.ndarray  # (nodes,) DOF of each rail node deflection
    rail_t_dof: np.ndarray  # (nodes,) DOF of each rail node rotation
    sleeper_x_m: np.ndarray  # (sleepers,)
    sleeper_node: np.ndarray  # rail node above each sleeper
    sleeper_dof: np.ndarray
    ballast_dof: np.ndarray  # -1 where the ballast block is fixed (rigid subgrade)
    pad_k: np.ndarray
    pad_c: np.ndarray
    ballast_k: np.ndarray
    ballast_c: np.ndarray
    subgrade_k: np.ndarray
    subgrade_c: np.ndarray
    bearing_area_m2: np.ndarray
    subgrade_area_m2: np.ndarray
    voids: tuple[Void, ...]
    mass: sp.csr_matrix
    damping: sp.csr_matrix
    stiffness: sp.csr_matrix
    gravity_N: np.ndarray  # (dofs,) self-weight (zeros when track gravity is off)

    @property
    def n_dofs(self) -> int:
        return self.stiffness.shape[0]

    def locate(self, x_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rail DOFs (..., 4) and shape-function values (..., 4) at positions x_m."""
        x = np.asarray(x_m, dtype=float)
        dofs = np.empty((*x.shape, 4), dtype=np.int64)
        N = np.empty((*x.shape, 4))
        _locate(
            np.ascontiguousarray(x).ravel(),
            self.node_x_m,
            np.ascontiguousarray(self.element_nodes, dtype=np.int64),
            self.element_length_m,
            self.element_phi,
            np.ascontiguousarray(self.rail_w_dof, dtype=np.int64),
            np.ascontiguousarray(self.rail_t_dof, dtype=np.int64),
            dofs.reshape(-1, 4),
            N.reshape(-1, 4),
        )
        return dofs, N

    def nearest_sleeper(self, x_m: float) -> int:
        return int(np.argmin(np.abs(self.sleeper_x_m - x_m)))


@numba.njit(cache=True)
def _locate(x, node_x, element_nodes, element_length, element_phi, rail_w, rail_t, dofs, N):
    """``TrackModel.locate`` on a flat array of positions (compiled: the contact tables are
    every step's wheels, hundreds of thousands of positions on a study window)."""
    idx = np.searchsorted(node_x, x, side="right")
    last = element_nodes.shape[0] - 1
    for k in range(x.size):
        e = min(max(idx[k] - 1, 0), last)
        n1 = element_nodes[e, 0]
        n2 = element_nodes[e, 1]
        L = element_length[e]
        xi = min(max((x[k] - node_x[n1]) / L, 0.0), 1.0)
        N[k, 0], N[k, 1], N[k, 2], N[k, 3] = shape_values(xi, L, element_phi[e])
        dofs[k, 0] = rail_w[n1]
        dofs[k, 1] = rail_t[n1]
        dofs[k, 2] = rail_w[n2]
        dofs[k, 3] = rail_t[n2]


def assemble_track(
    length_m: float,
    regions: list[Region],
    voids: tuple[Void, ...] = (),
    gravity: bool = True,
    stiffness_factor: np.ndarray | None = None,
    tick: Callable[[], None] | None = None,
    support_factors: dict[str, np.ndarray] | None = None,
) -> TrackModel:
    """Mesh and assemble the track. ``regions[0]`` is the base track, covering everything.

    ``stiffness_factor`` (per sleeper, optional) scales the ballast and subgrade stiffness
    (the support under the sleeper): soft spots and transitions. ``tick()`` is called
    during the assembly (``assembly.assemble``). ``support_factors`` (per sleeper, by
    ``SeatSupport`` array name) scale single seat springs (a study's random support field).
    """
    mesh = build_mesh(length_m, regions)
    a = assemble(
        mesh,
        tuple(voids),
        gravity=gravity,
        stiffness_factor=stiffness_factor,
        tick=tick,
        support_factors=support_factors,
    )
    sup = a.support
    return TrackModel(
        length_m=length_m,
        node_x_m=mesh.node_x_m,
        element_nodes=mesh.element_nodes,
        element_length_m=mesh.element_length_m,
        element_phi=a.element_phi,
        rail_w_dof=mesh.rail_w_dof,
        rail_t_dof=mesh.rail_t_dof,
        sleeper_x_m=mesh.sleeper_x_m,
        sleeper_node=mesh.sleeper_node,
        sleeper_dof=mesh.sleeper_dof,
        ballast_dof=mesh.ballast_dof,
        pad_k=sup.pad_k,
        pad_c=sup.pad_c,
        ballast_k=sup.ballast_k,
        ballast_c=sup.ballast_c,
        subgrade_k=sup.subgrade_k,
        subgrade_c=sup.subgrade_c,
        bearing_area_m2=sup.bearing_area_m2,
        subgrade_area_m2=sup.subgrade_area_m2,
        voids=tuple(voids),
        mass=a.mass,
        damping=a.damping,
        stiffness=a.stiffness,
        gravity_N=a.gravity_N,
    )
