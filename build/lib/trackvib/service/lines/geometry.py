"""A line's place on the earth (issue 25): a GeoJSON LineString in WGS84 (RFC 7946, positions
[longitude, latitude(, altitude)] in degrees) with the chainage of its first vertex
(``start_m``) or one chainage per vertex (``chainage_m``, linear referencing). Lengths are
geodesic on the WGS84 ellipsoid (Vincenty's inverse formula) and the cut ends of a section are
placed on each segment's geodesic (Vincenty's direct formula): no projection error, also on
lines of 100 km. Self-crossing is checked by ``shapely`` in a local plane (below). No web."""

from __future__ import annotations

import itertools
import math
from bisect import bisect_right
from dataclasses import dataclass
from typing import Any

from shapely.geometry import LineString

# WGS84 ellipsoid: semi-major axis a and flattening f (NIMA TR8350.2, 3rd ed., 2000, table 3.1)
WGS84_A_M = 6378137.0
WGS84_F = 1 / 298.257223563
WGS84_B_M = (1 - WGS84_F) * WGS84_A_M
LENGTH_TOLERANCE = 0.01  # issue 25: geometry and sections' range may differ by 1 % at most
COORD_DECIMALS = 9  # 1e-9 degree is at most 0.11 mm: cut ends well inside 1 cm
MAX_ITERATIONS = 200


@dataclass(frozen=True)
class GeometryProblem:
    loc: list[str | int]  # inside the body, e.g. ["geometry", "coordinates"]
    msg: str
    type: str = "value_error"


def _series(u2: float) -> tuple[float, float]:
    """Vincenty's A and B of u^2 (Vincenty 1975, eqs. 3 and 4)."""
    a = 1 + u2 / 16384 * (4096 + u2 * (-768 + u2 * (320 - 175 * u2)))
    b = u2 / 1024 * (256 + u2 * (-128 + u2 * (74 - 47 * u2)))
    return a, b


def _delta_sigma(b: float, sin_s: float, cos_s: float, cos2sm: float) -> float:
    """Vincenty's delta sigma (1975, eq. 6)."""
    return (
        b
        * sin_s
        * (
            cos2sm
            + b
            / 4
            * (
                cos_s * (-1 + 2 * cos2sm**2)
                - b / 6 * cos2sm * (-3 + 4 * sin_s**2) * (-3 + 4 * cos2sm**2)
            )
        )
    )


def inverse(lon1: float, lat1: float, lon2: float, lat2: float) -> tuple[float, float]:
    """(distance m, forward azimuth rad) from point 1 to point 2 (degrees) on WGS84: Vincenty,
    T., "Direct and inverse solutions of geodesics on the ellipsoid with application of nested
    equations", Survey Review 23(176), 88-93, 1975 (its inverse formula, accurate to 0.5 mm).
    Raises ValueError for nearly antipodal points (where it does not converge)."""
    f = WGS84_F
    big_l = math.radians(lon2 - lon1)
    u1 = math.atan((1 - f) * math.tan(math.radians(lat1)))
    u2 = math.atan((1 - f) * math.tan(math.radians(lat2)))
    su1, cu1, su2, cu2 = math.sin(u1), math.cos(u1), math.sin(u2), math.cos(u2)
    lam = big_l
    for _ in range(MAX_ITERATIONS):
        sl, cl = math.sin(lam), math.cos(lam)
        sin_s = math.hypot(cu2 * sl, cu1 * su2 - su1 * cu2 * cl)
        if sin_s == 0:
            return 0.0, 0.0  # the same point
        cos_s = su1 * su2 + cu1 * cu2 * cl
        sigma = math.atan2(sin_s, cos_s)
        sin_a = cu1 * cu2 * sl / sin_s
        cos2a = 1 - sin_a**2
        cos2sm = cos_s - 2 * su1 * su2 / cos2a if cos2a else 0.0  # on the equator
        c = f / 16 * cos2a * (4 + f * (4 - 3 * cos2a))
        prev = lam
        lam = big_l + (1 - c) * f * sin_a * (
            sigma + c * sin_s * (cos2sm + c * cos_s * (-1 + 2 * cos2sm**2))
        )
        if abs(lam - prev) < 1e-12:
            break
    else:
        raise ValueError("the geodesic did not converge (nearly antipodal points)")
    a, b = _series(cos2a * (WGS84_A_M**2 - WGS84_B_M**2) / WGS84_B_M**2)
    s = WGS84_B_M * a * (sigma - _delta_sigma(b, sin_s, cos_s, cos2sm))
    azimuth = math.atan2(cu2 * math.sin(lam), cu1 * su2 - su1 * cu2 * math.cos(lam))
    return s, azimuth


def direct(lon1: float, lat1: float, azimuth: float, s: float) -> tuple[float, float]:
    """(lon, lat) degrees at ``s`` m from (lon1, lat1) along the forward ``azimuth`` (rad) on
    WGS84: Vincenty's direct formula (the same paper as ``inverse``)."""
    f = WGS84_F
    sa1, ca1 = math.sin(azimuth), math.cos(azimuth)
    tu1 = (1 - f) * math.tan(math.radians(lat1))
    cu1 = 1 / math.sqrt(1 + tu1**2)
    su1 = tu1 * cu1
    sigma1 = math.atan2(tu1, ca1)
    sin_a = cu1 * sa1
    cos2a = 1 - sin_a**2
    a, b = _series(cos2a * (WGS84_A_M**2 - WGS84_B_M**2) / WGS84_B_M**2)
    sigma = s / (WGS84_B_M * a)
    for _ in range(MAX_ITERATIONS):
        cos2sm = math.cos(2 * sigma1 + sigma)
        prev = sigma
        sigma = s / (WGS84_B_M * a) + _delta_sigma(b, math.sin(sigma), math.cos(sigma), cos2sm)
        if abs(sigma - prev) < 1e-12:
            break
    cos2sm = math.cos(2 * sigma1 + sigma)
    sin_s, cos_s = math.sin(sigma), math.cos(sigma)
    tmp = su1 * sin_s - cu1 * cos_s * ca1
    lat2 = math.atan2(su1 * cos_s + cu1 * sin_s * ca1, (1 - f) * math.hypot(sin_a, tmp))
    lam = math.atan2(sin_s * sa1, cu1 * cos_s - su1 * sin_s * ca1)
    c = f / 16 * cos2a * (4 + f * (4 - 3 * cos2a))
    big_l = lam - (1 - c) * f * sin_a * (
        sigma + c * sin_s * (cos2sm + c * cos_s * (-1 + 2 * cos2sm**2))
    )
    lon2 = (lon1 + math.degrees(big_l) + 180) % 360 - 180
    return lon2, math.degrees(lat2)


def segment_lengths(coords: list[list[float]]) -> list[tuple[float, float]]:
    """(geodesic length m, forward azimuth rad) of each segment of ``coords`` ([lon, lat, ...])."""
    return [inverse(p[0], p[1], q[0], q[1]) for p, q in itertools.pairwise(coords)]


def local_plane(coords: list[list[float]]) -> list[tuple[float, float]]:
    """``coords`` in metres in an equirectangular plane about their centroid, scaled by the
    WGS84 meridian and prime-vertical radii there. Used only for the shape checks (crossing,
    zero length), which a smooth local map keeps; lengths and cuts are geodesic."""
    lon0 = sum(p[0] for p in coords) / len(coords)
    lat0 = sum(p[1] for p in coords) / len(coords)
    e2 = WGS84_F * (2 - WGS84_F)
    w = math.sqrt(1 - e2 * math.sin(math.radians(lat0)) ** 2)
    meridian = WGS84_A_M * (1 - e2) / w**3
    prime = WGS84_A_M / w
    kx = math.radians(1) * prime * math.cos(math.radians(lat0))
    ky = math.radians(1) * meridian
    return [((p[0] - lon0) * kx, (p[1] - lat0) * ky) for p in coords]


def vertex_chainages(geometry: dict[str, Any]) -> list[float]:
    """The chainage (m) of each vertex of a stored geometry: its ``chainage_m``, else
    ``start_m`` plus the geodesic distance along the line."""
    if geometry.get("chainage_m") is not None:
        return [float(c) for c in geometry["chainage_m"]]
    out = [float(geometry.get("start_m") or 0.0)]
    for s, _ in segment_lengths(geometry["coordinates"]):
        out.append(out[-1] + s)
    return out


def check_geometry(
    geometry: dict[str, Any], sections: list[dict[str, Any]]
) -> tuple[dict[str, Any] | None, list[GeometryProblem]]:
    """(the geometry as stored, problems). Positions in range, ``chainage_m`` one per vertex
    and increasing, not both it and ``start_m``; a line neither zero-length nor crossing
    itself (shapely); its geodesic length within 1 % of the sections' range unless chainage
    per vertex is given (then the vertices' chainages must cover the sections)."""
    coords = [list(p) for p in geometry["coordinates"]]
    chain = geometry.get("chainage_m")
    start = geometry.get("start_m")
    problems = _position_problems(coords)
    if chain is not None:
        problems += _chainage_problems(chain, start, len(coords))
    if problems:
        return None, problems
    shape = _shape_problem(coords)
    if shape is not None:
        return None, [shape]
    stored: dict[str, Any] = {"type": "LineString", "coordinates": coords}
    if not sections:
        if chain is not None:
            stored["chainage_m"] = [float(c) for c in chain]
        else:
            stored["start_m"] = float(start or 0.0)
        return stored, []
    first = min(s["start_m"] for s in sections)
    last = max(s["end_m"] for s in sections)
    if chain is not None:
        stored["chainage_m"] = [float(c) for c in chain]
        problems = _chainage_range_problems(chain, first, last)
    else:
        stored["start_m"] = float(first if start is None else start)
        problems = _length_problems(coords, first, last)
    return (None if problems else stored), problems


def _position_problems(coords: list[list[float]]) -> list[GeometryProblem]:
    """A problem per position that is not 2 or 3 numbers, or not a WGS84 lon/lat."""
    problems = []
    for i, p in enumerate(coords):
        if len(p) not in (2, 3):
            problems.append(
                GeometryProblem(
                    ["geometry", "coordinates", i],
                    f"a position is [longitude, latitude] or [longitude, latitude, altitude] "
                    f"(RFC 7946 3.1.1), not {len(p)} numbers",
                )
            )
        elif not (-180 <= p[0] <= 180 and -90 <= p[1] <= 90):
            problems.append(
                GeometryProblem(
                    ["geometry", "coordinates", i],
                    f"[{p[0]:g}, {p[1]:g}] is not a WGS84 [longitude, latitude] in degrees "
                    "(longitude -180..180, latitude -90..90; RFC 7946 order: longitude first)",
                    "out_of_range",
                )
            )
    return problems


def _chainage_problems(chain: list, start: Any, n_vertices: int) -> list[GeometryProblem]:
    """Problems of a given ``chainage_m``: given with ``start_m``, not one per vertex, or not
    increasing (the first place it does not)."""
    problems = []
    if start is not None:
        problems.append(
            GeometryProblem(
                ["geometry", "start_m"],
                "give either start_m (the first vertex's chainage) or chainage_m (one per "
                "vertex), not both",
                "conflicting_chainage",
            )
        )
    if len(chain) != n_vertices:
        problems.append(
            GeometryProblem(
                ["geometry", "chainage_m"],
                f"chainage_m has {len(chain)} values for {n_vertices} vertices: one per vertex",
                "chainage_count",
            )
        )
    for i in range(1, len(chain)):
        if not chain[i] > chain[i - 1]:
            problems.append(
                GeometryProblem(
                    ["geometry", "chainage_m", i],
                    f"chainage_m must increase along the line: {chain[i]:g} m after "
                    f"{chain[i - 1]:g} m",
                    "chainage_not_increasing",
                )
            )
            break
    return problems


def _shape_problem(coords: list[list[float]]) -> GeometryProblem | None:
    """The line's zero length or self-crossing (shapely, in a local plane), or None."""
    plane = LineString(local_plane(coords))
    if plane.length == 0:
        return GeometryProblem(
            ["geometry", "coordinates"],
            "the line has zero length: its vertices are all the same point",
            "zero_length",
        )
    if not plane.is_simple:
        return GeometryProblem(
            ["geometry", "coordinates"],
            "the line crosses itself (shapely: not simple): a railway line's outline is one "
            "path; split a loop or a branch into lines of their own",
            "self_crossing",
        )
    return None


def _chainage_range_problems(chain: list, first: float, last: float) -> list[GeometryProblem]:
    """The problem of vertex chainages that do not cover the sections' ``first``..``last``."""
    if first < chain[0] - 1e-6 or last > chain[-1] + 1e-6:
        return [
            GeometryProblem(
                ["geometry", "chainage_m"],
                f"the vertices' chainages run {chain[0]:g} to {chain[-1]:g} m but the "
                f"sections {first:g} to {last:g} m: the geometry must cover them",
                "chainage_range",
            )
        ]
    return []


def _length_problems(coords: list[list[float]], first: float, last: float) -> list[GeometryProblem]:
    """The problem of a geodesic length more than ``LENGTH_TOLERANCE`` off the sections' span
    ``first``..``last`` (m)."""
    length = sum(s for s, _ in segment_lengths(coords))
    span = last - first
    if abs(length - span) > LENGTH_TOLERANCE * span:
        return [
            GeometryProblem(
                ["geometry"],
                f"the line is {length:.1f} m long (geodesic on WGS84) but its sections "
                f"span {span:g} m ({first:g} to {last:g} m): more than 1 % apart. Fix "
                "the sections or the coordinates, or give chainage_m per vertex",
                "length_mismatch",
            )
        ]
    return []


def _point_at(
    coords: list[list[float]], chain: list[float], segs: list[tuple[float, float]], x: float
) -> tuple[int, list[float]]:
    """(segment index, [lon, lat]) of chainage ``x`` (clamped to the line), on the segment's
    geodesic at the fraction of its chainage span (linear referencing)."""
    x = min(max(x, chain[0]), chain[-1])
    i = min(max(bisect_right(chain, x) - 1, 0), len(coords) - 2)
    span = chain[i + 1] - chain[i]
    frac = (x - chain[i]) / span if span > 0 else 0.0
    length, azimuth = segs[i]
    lon, lat = direct(coords[i][0], coords[i][1], azimuth, frac * length)
    return i, [round(lon, COORD_DECIMALS), round(lat, COORD_DECIMALS)]


def cut(
    geometry: dict[str, Any], ranges: list[tuple[float, float]]
) -> list[list[list[float]] | None]:
    """Per (start_m, end_m) the piece of the line between those chainages as GeoJSON positions
    [lon, lat] (the cut ends on the line, the vertices between kept), or None when the range
    lies wholly outside the line's chainages."""
    coords = geometry["coordinates"]
    chain = vertex_chainages(geometry)
    segs = segment_lengths(coords)
    out: list[list[list[float]] | None] = []
    for start, end in ranges:
        if end <= chain[0] or start >= chain[-1]:
            out.append(None)
            continue
        i, a = _point_at(coords, chain, segs, start)
        j, b = _point_at(coords, chain, segs, end)
        inner = [
            [round(p[0], COORD_DECIMALS), round(p[1], COORD_DECIMALS)]
            for k, p in enumerate(coords)
            if i < k <= j and start < chain[k] < end
        ]
        out.append([a, *inner, b])
    return out
