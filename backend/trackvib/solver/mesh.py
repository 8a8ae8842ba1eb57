"""The track mesh: sleeper and rail-node chainages, elements, the regions' properties on each
element and seat, and the DOF numbering (the mesh and its basis, in scikit-fem's terms).

Sleepers sit at s/2, 3s/2, ... from the rail end. DOFs are numbered along the track, node by
node: rail (w, theta), then at a sleeper node the sleeper and its ballast block, which keeps
the matrices narrow-banded for the skyline factorisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .properties import Region, TrackProperties

# Element lengths are kept to the nanometre (chosen): the differences of the node chainages
# vary in their last bits with the chainage (by up to about 1e-12 m at 5 km and 1.5e-11 m at
# 100 km, the spacing of doubles there), rounded they are equal bit for bit for equal bays
# anywhere on the line, so equal stretches of track assemble equal matrices and the moving
# window's segments share their factors (integration.block_key). To the picometre, the
# windows past about 4 km of chainage stopped sharing. 1e-9 m moves a result by at most a
# unit of its last reported digit.
LENGTH_DECIMALS = 9


def props_at(regions: list[Region], x: float) -> TrackProperties:
    for r in reversed(regions):  # later regions (sections) override the base track
        if r.start_m <= x < r.end_m:
            return r.props
    return regions[0].props


def track_start_m(regions: list[Region]) -> float:
    """Chainage of the left rail end: the start of the base region ``regions[0]`` (0 if it is
    unbounded). The rail runs from there over ``length_m``; every position is a chainage."""
    x0 = regions[0].start_m
    return float(x0) if np.isfinite(x0) else 0.0


def sleeper_positions(length_m: float, regions: list[Region]) -> np.ndarray:
    """Sleeper chainages: the first half a spacing from the rail end, then one spacing at a
    time, while a half spacing of rail remains beyond the sleeper.

    The spacing is that of the region at the sleeper, so it changes only where a region
    starts or ends: between two such chainages the distances from the rail end are a running
    sum (``np.cumsum`` adds in order, as a loop over the sleepers would)."""
    x0 = track_start_m(regions)
    spacing = np.array([r.props.sleeper_spacing_m for r in regions])
    bounds = np.unique([b for r in regions for b in (r.start_m, r.end_m) if np.isfinite(b)])

    def spacing_at(k: float) -> float:
        return float(spacing[region_index(regions, np.array([x0 + k]))[0]])

    runs = []
    k = 0.0  # distance from the rail end; kept relative so large chainages lose no precision
    k += spacing_at(k) / 2
    while True:
        s = spacing_at(k)
        nxt = bounds[bounds > x0 + k]
        reach = min(float(nxt[0]) - x0 if nxt.size else np.inf, length_m) - k
        n = int(max(reach, 0.0) / s) + 2
        ks = np.cumsum(np.concatenate([[k], np.full(n, s)]))
        inside = x0 + ks < (nxt[0] if nxt.size else np.inf)
        fits = ks <= length_m - s / 2 + 1e-9
        stop = np.flatnonzero(~(inside & fits))[0]  # the last candidate is always beyond
        runs.append(ks[:stop])
        if inside[stop]:  # the rail ends in this region
            break
        k = float(ks[stop])  # the next region: its spacing decides from here
    return x0 + np.concatenate(runs)


def region_index(regions: list[Region], x: np.ndarray) -> np.ndarray:
    """``props_at`` for many chainages at once: the index of the region whose properties
    apply at each ``x`` (the last region holding it; the base track ``regions[0]`` else)."""
    idx = np.zeros(x.size, dtype=int)
    for i, r in enumerate(regions):
        idx[(r.start_m <= x) & (x < r.end_m)] = i
    return idx


def rail_nodes(length_m: float, sleepers: np.ndarray, regions: list[Region]):
    """Rail node chainages (every sleeper is a node) and the sleeper node indices. Each bay
    between cuts (rail end, sleepers, rail end) is split into ``elements_per_bay`` x its share
    of a spacing (at least one) equal elements, with the properties at the bay's middle."""
    x0 = track_start_m(regions)
    cuts = np.concatenate([[x0], sleepers, [x0 + length_m]])
    a, b = cuts[:-1], cuts[1:]
    idx = region_index(regions, 0.5 * (a + b))
    per_bay = np.array([r.props.elements_per_bay for r in regions])[idx]
    spacing = np.array([r.props.sleeper_spacing_m for r in regions])[idx]
    n_el = np.maximum(1, np.round(per_bay * (b - a) / spacing)).astype(int)
    ends = np.cumsum(n_el)
    k = np.arange(1, ends[-1] + 1) - np.repeat(ends - n_el, n_el)  # 1..n_el in each bay
    inner = np.repeat(a, n_el) + np.repeat(b - a, n_el) * k / np.repeat(n_el, n_el)
    return np.concatenate([[x0], inner]), ends[: len(sleepers)].astype(int)


@dataclass(frozen=True)
class TrackMesh:
    """Geometry, properties and DOF numbering of the track (no matrices)."""

    length_m: float
    node_x_m: np.ndarray  # (nodes,) rail node chainages
    element_nodes: np.ndarray  # (elements, 2)
    element_length_m: np.ndarray
    sleeper_x_m: np.ndarray  # (sleepers,)
    sleeper_node: np.ndarray  # rail node above each sleeper
    rail_w_dof: np.ndarray  # (nodes,) DOF of each rail node deflection
    rail_t_dof: np.ndarray  # (nodes,) DOF of each rail node rotation
    sleeper_dof: np.ndarray
    ballast_dof: np.ndarray  # -1 where the ballast block is fixed (rigid subgrade)
    n_dofs: int
    region_props: tuple[TrackProperties, ...]  # the properties of each region
    element_region: np.ndarray  # (elements,) the region at each element's middle
    seat_region: np.ndarray  # (sleepers,) the region at each sleeper

    @property
    def element_props(self) -> tuple[TrackProperties, ...]:
        """The properties at each element's middle."""
        return tuple(self.region_props[i] for i in self.element_region)

    @property
    def seat_props(self) -> tuple[TrackProperties, ...]:
        """The properties at each sleeper."""
        return tuple(self.region_props[i] for i in self.seat_region)


def dof_numbering(n_nodes: int, sleeper_node: np.ndarray, has_ballast: np.ndarray):
    """DOFs numbered along the track, node by node: the rail's deflection and rotation, then
    at a sleeper node the sleeper and (where ``has_ballast``, per sleeper) its ballast block.
    Returns (rail w DOF per node, rail theta DOF per node, sleeper DOF, ballast DOF or -1,
    number of DOFs)."""
    per_node = np.full(n_nodes, 2, dtype=int)
    per_node[sleeper_node] += 1 + has_ballast.astype(int)
    w_dof = np.concatenate([[0], np.cumsum(per_node)[:-1]]).astype(int)
    s_dof = w_dof[sleeper_node] + 2
    b_dof = np.where(has_ballast, s_dof + 1, -1)
    return w_dof, w_dof + 1, s_dof, b_dof, int(per_node.sum())


def build_mesh(length_m: float, regions: list[Region]) -> TrackMesh:
    """Mesh ``length_m`` of track from the chainage origin ``regions[0].start_m``;
    ``regions[0]`` is the base track, later regions override it."""
    sleepers = sleeper_positions(length_m, regions)
    node_x, sleeper_node = rail_nodes(length_m, sleepers, regions)
    n_nodes = node_x.size
    props = tuple(r.props for r in regions)
    seat_region = region_index(regions, sleepers)
    rigid = np.array([p.rigid_subgrade for p in props], dtype=bool)
    w_dof, t_dof, s_dof, b_dof, n = dof_numbering(n_nodes, sleeper_node, ~rigid[seat_region])

    n_el = n_nodes - 1
    return TrackMesh(
        length_m=length_m,
        node_x_m=node_x,
        element_nodes=np.stack([np.arange(n_el), np.arange(1, n_el + 1)], axis=1),
        element_length_m=np.round(np.diff(node_x), LENGTH_DECIMALS),
        sleeper_x_m=sleepers,
        sleeper_node=sleeper_node,
        rail_w_dof=w_dof,
        rail_t_dof=t_dof,
        sleeper_dof=s_dof,
        ballast_dof=b_dof,
        n_dofs=n,
        region_props=props,
        element_region=region_index(regions, 0.5 * (node_x[:-1] + node_x[1:])),
        seat_region=seat_region,
    )
