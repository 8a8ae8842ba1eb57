"""Support stiffness per segment fitted to a loaded deflection measured along the chainage.

Forward model: ``solver.deflection.LoadedDeflection``, the line's track (per rail) under a
static point load of half the axle load moved along the measured chainages. Unknowns: the
natural log of the fitted seat spring's stiffness on each segment (every seat in a segment
takes the segment's value). Residuals: modelled minus measured deflection (mm) at each
point, plus one smoothing row per pair of neighbouring segments,

    sqrt(weight * m) * u_rms * (ln k[j+1] - ln k[j]),

with m the mean number of points per segment and u_rms the RMS measured deflection (mm): a
weight of 1 makes a jump of e-fold between neighbours cost as much as missing every point of
one segment by its full deflection. Solved with ``scipy.optimize.least_squares`` (trust region
reflective, the bounds in log space, the sparse Jacobian from the solve itself). The 95 %
interval of each segment is ln k +- 1.96 sigma with the covariance s^2 (J^T J)^-1 of the
regularised problem at the solution (s^2: the data rows' residual variance).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.optimize import least_squares

from trackvib.solver.deflection import DEFAULT_MARGIN_M, LoadedDeflection
from trackvib.solver.properties import Region

from .parameters import choose, curve_key, residual_key
from .speed import fitted_check

KIND = "loaded_deflection"  # the measurement kind this module fits

# Smoothing weight between neighbouring segments (assumed, not sourced): small enough that a
# step of 0.4x in stiffness between two 10 m segments is kept within a segment (the test of
# issue 22), large enough to carry values over a segment without points.
DEFAULT_SMOOTHING = 1e-3
# Default bounds, as factors on the line's median value of the fitted spring (assumed).
DEFAULT_BOUND_FACTORS = (0.02, 50.0)
Z95 = 1.959963984540054  # two-sided 95 % quantile of the standard normal
MAX_EVALUATIONS = 60  # forward solves at most (chosen); the fit reports when it stopped


def grid_edges(start_m: float, end_m: float, resolution_m: float) -> np.ndarray:
    """Segment edges every ``resolution_m`` from ``start_m``; the last segment ends at
    ``end_m`` (shorter if the length is not a multiple)."""
    if not resolution_m > 0:
        raise ValueError(f"resolution_m must be above 0, got {resolution_m!r}")
    n = max(1, math.ceil((end_m - start_m) / resolution_m - 1e-9))
    edges = start_m + resolution_m * np.arange(n + 1)
    edges[-1] = end_m
    return edges


def section_edges(sections: list[dict], start_m: float, end_m: float) -> np.ndarray:
    """Segment edges at the line's section boundaries within [start_m, end_m] (a stretch
    between sections is a segment of its own)."""
    cuts = {float(start_m), float(end_m)}
    for s in sections:
        for x in (float(s["start_m"]), float(s["end_m"])):
            if start_m < x < end_m:
                cuts.add(x)
    return np.array(sorted(cuts))


@dataclass(frozen=True)
class DeflectionFit:
    """A fitted loaded deflection: the segments with their values and intervals, and the
    curves. ``to_dict`` is the JSON the service stores and serves."""

    parameter: str
    not_identified: tuple[dict, ...]
    edges_m: np.ndarray
    value: np.ndarray  # per segment, N/m
    low_95: np.ndarray
    high_95: np.ndarray
    residual_rms_mm: list[float | None]
    chainage_m: np.ndarray
    measured_mm: np.ndarray
    modelled_mm: np.ndarray
    initial_mm: np.ndarray
    smoothing: float
    load_per_rail_kN: float
    evaluations: int
    message: str
    wall_s: float
    notes: tuple[str, ...] = ()
    speed: dict | None = None  # the quasi-static check of a speed given (speed.SpeedCheck)

    def to_dict(self) -> dict:
        segs = []
        for j in range(self.value.size):
            est = {"value": float(self.value[j])}
            est["low_95"] = float(self.low_95[j])
            est["high_95"] = float(self.high_95[j])
            segs.append(
                {
                    "start_m": float(self.edges_m[j]),
                    "end_m": float(self.edges_m[j + 1]),
                    "parameters": {self.parameter: est},
                    "residual_rms": self.residual_rms_mm[j],
                }
            )
        r = self.modelled_mm - self.measured_mm
        return {
            "kind": KIND,
            "fitted": [self.parameter],
            "not_identified": list(self.not_identified),
            "model": {
                "forward": "static solve of the line's track (per rail) under a point load "
                "moved along the chainage",
                "quasi_static": True,
                "load_per_rail_kN": self.load_per_rail_kN,
                "margin_m": DEFAULT_MARGIN_M,
                "speed": self.speed,
            },
            "smoothing": {"weight": self.smoothing, "source": "assumed"},
            "segments": segs,
            "curves": {
                "chainage_m": self.chainage_m.tolist(),
                curve_key(KIND, "measured"): self.measured_mm.tolist(),
                curve_key(KIND, "modelled"): self.modelled_mm.tolist(),
                curve_key(KIND, "initial"): self.initial_mm.tolist(),
            },
            "fit": {
                residual_key(KIND): float(np.sqrt(np.mean(r * r))),
                "evaluations": self.evaluations,
                "message": self.message,
                "wall_s": self.wall_s,
            },
            "notes": list(self.notes),
        }


class _Problem:
    """Residuals and Jacobian in the log stiffness per segment, one solve per new point."""

    def __init__(
        self,
        fwd: LoadedDeflection,
        seg_of_seat: np.ndarray,
        n_seg: int,
        measured_mm: np.ndarray,
        smooth_row: float,
        ref: np.ndarray,
        progress: Callable[[float], None] | None,
    ) -> None:
        self.fwd, self.seg, self.n = fwd, seg_of_seat, n_seg
        self.meas, self.ref = measured_mm, ref
        D = sp.diags([-np.ones(n_seg - 1), np.ones(n_seg - 1)], [0, 1], shape=(n_seg - 1, n_seg))
        self.D = (smooth_row * D).tocsr()
        self.d0 = self.D @ np.log(ref)  # the smoothing acts on ln k = ln ref + z
        self.progress = progress
        self.evaluations = 0
        self._z: np.ndarray | None = None

    def seat_k(self, z: np.ndarray) -> np.ndarray:
        return (self.ref * np.exp(z))[self.seg]

    def _eval(self, z: np.ndarray) -> None:
        if self._z is not None and np.array_equal(z, self._z):
            return
        w, S = self.fwd.solve(self.seat_k(z), groups=self.seg)
        self._w_mm, self._S = w * 1e3, S
        self._z = z.copy()
        self.evaluations += 1
        if self.progress is not None:
            self.progress(min(0.95, 0.05 + 0.9 * self.evaluations / MAX_EVALUATIONS))

    def residuals(self, z: np.ndarray) -> np.ndarray:
        self._eval(z)
        return np.concatenate([self._w_mm - self.meas, self.D @ z + self.d0])

    def jacobian(self, z: np.ndarray) -> sp.csr_matrix:
        self._eval(z)
        theta = self.ref * np.exp(z)
        J = self._S @ sp.diags(theta * 1e3)
        return sp.vstack([J, self.D]).tocsr()


def _check_inputs(
    x: np.ndarray, u: np.ndarray, edges: np.ndarray, axle_load_kN: float, smoothing
) -> float:
    """Refuse bad measured points, segment edges, load or smoothing (ValueError); return the
    smoothing weight to use."""
    if x.ndim != 1 or x.shape != u.shape or x.size < 2:
        raise ValueError("chainage_m and deflection_mm must be two equal lists of 2 or more")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        raise ValueError("chainage_m and deflection_mm must be finite numbers")
    if edges.size < 2 or not np.all(np.diff(edges) > 0):
        raise ValueError("segment edges must increase")
    if not axle_load_kN > 0:
        raise ValueError(f"axle_load_kN must be above 0, got {axle_load_kN!r}")
    w = DEFAULT_SMOOTHING if smoothing is None else float(smoothing)
    if not (w >= 0 and math.isfinite(w)):
        raise ValueError(f"smoothing must be a finite number >= 0, got {smoothing!r}")
    return w


def _fit_bounds(
    parameter: str, bounds: dict[str, tuple[float, float]] | None, ref: float
) -> tuple[float, float]:
    """(low, high) of the fitted spring in N/m: the given ones, else the default factors on
    the line's median ``ref``; ValueError unless 0 < low < high."""
    lo_b, hi_b = (bounds or {}).get(
        parameter, (ref * DEFAULT_BOUND_FACTORS[0], ref * DEFAULT_BOUND_FACTORS[1])
    )
    if not (0 < lo_b < hi_b and math.isfinite(hi_b)):
        raise ValueError(f"bounds of {parameter} must be 0 < low < high, got {lo_b}, {hi_b}")
    return lo_b, hi_b


def _initial_stiffness(
    fwd: LoadedDeflection, seg: np.ndarray, n: int, ref: float, lo_b: float, hi_b: float
) -> np.ndarray:
    """Start value per segment (N/m): the geometric mean of the line's seats in it (``ref``
    where it has none), kept just inside the bounds."""
    init = np.array(
        [
            np.exp(np.mean(np.log(fwd.base_k[seg == j]))) if np.any(seg == j) else ref
            for j in range(n)
        ]
    )
    return np.clip(init, lo_b * (1 + 1e-6), hi_b * (1 - 1e-6))


def _log_sigma(rd: np.ndarray, J: sp.csr_matrix, n: int) -> np.ndarray:
    """Standard error of ln k per segment: sqrt of the diagonal of s^2 (J^T J)^-1, s^2 the
    data residuals' (``rd``, mm) variance."""
    dof = max(1, rd.size - n)
    s2 = float(rd @ rd) / dof
    JtJ = (J.T @ J).toarray()
    cov = s2 * np.linalg.pinv(JtJ)
    return np.sqrt(np.clip(np.diag(cov), 0.0, None))


def _segment_rms(edges: np.ndarray, x: np.ndarray, rd: np.ndarray) -> list[float | None]:
    """RMS residual (mm) of the points in each segment, None for a segment without points."""
    n = edges.size - 1
    pt_seg = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, n - 1)
    rms: list[float | None] = []
    for j in range(n):
        sel = pt_seg == j
        rms.append(float(np.sqrt(np.mean(rd[sel] ** 2))) if np.any(sel) else None)
    return rms


def _speed_check(
    regions: list[Region], speed_kmh: float | None, edges: np.ndarray, value, parameter: str
) -> tuple[dict | None, tuple[str, ...]]:
    """A given speed checked on the fitted track (speed.py): its dict for the result's model
    and the note that says the deflection was modelled quasi-statically and why."""
    if speed_kmh is None:
        return None, ()
    chk = fitted_check(regions, speed_kmh, edges, value, parameter)
    how = "within" if chk.holds else "beyond"
    note = (
        f"the deflection is modelled quasi-statically (the dynamic forward model is not "
        f"implemented), {how} the limit on the fitted track: {chk.words()}"
    )
    if not chk.holds:
        note += "; the fitted stiffness is low there by about the amplification to the power 4/3"
    return chk.to_dict(), (note,)


def _solve(prob: _Problem, z_lo: np.ndarray, z_hi: np.ndarray):
    """Run the bounded least-squares fit from z = 0 (trust region reflective, lsmr)."""
    return least_squares(
        prob.residuals,
        np.zeros(z_lo.size),
        jac=prob.jacobian,
        bounds=(z_lo, z_hi),
        method="trf",
        tr_solver="lsmr",
        max_nfev=MAX_EVALUATIONS,
    )


def calibrate_deflection(
    regions: list[Region],
    chainage_m,
    deflection_mm,
    axle_load_kN: float,
    parameters: list[str],
    edges_m: np.ndarray,
    bounds: dict[str, tuple[float, float]] | None = None,
    smoothing: float | None = None,
    progress: Callable[[float], None] | None = None,
    speed_kmh: float | None = None,
) -> DeflectionFit:
    """Fit the support stiffness per segment (``edges_m``, m) to a loaded deflection
    (``deflection_mm``, down +, at ``chainage_m``) under ``axle_load_kN`` on the line's track
    ``regions`` (base track first: its properties apply beyond the sections). ``bounds``:
    {parameter: (low, high)} in N/m. ``progress(fraction)`` is called per forward solve (it
    may raise to stop). Raises ValueError on bad input."""
    t0 = time.perf_counter()
    choice = choose(KIND, parameters)
    x = np.asarray(chainage_m, dtype=float)
    u = np.asarray(deflection_mm, dtype=float)
    edges = np.asarray(edges_m, dtype=float)
    w = _check_inputs(x, u, edges, axle_load_kN, smoothing)
    x0 = min(x.min(), edges[0]) - DEFAULT_MARGIN_M
    x1 = max(x.max(), edges[-1]) + DEFAULT_MARGIN_M
    regs = [Region(x0, x1, regions[0].props), *regions[1:]]
    load_N = 0.5 * axle_load_kN * 1e3
    fwd = LoadedDeflection(regs, x1 - x0, x, load_N, choice.fitted)
    n = edges.size - 1
    seg = np.clip(np.searchsorted(edges, fwd.seat_x_m, side="right") - 1, 0, n - 1)
    ref = float(np.median(fwd.base_k))
    lo_b, hi_b = _fit_bounds(choice.fitted, bounds, ref)
    init = _initial_stiffness(fwd, seg, n, ref, lo_b, hi_b)
    # z = ln(k / init) per segment, 0 at the start: trf's first trust radius is then one unit
    # of z (it is |z0| otherwise, and a z0 near 0 would stall it)
    z_lo, z_hi = np.log(lo_b / init), np.log(hi_b / init)
    m_bar = x.size / n
    u_rms = float(np.sqrt(np.mean(u * u))) or 1.0
    prob = _Problem(fwd, seg, n, u, math.sqrt(w * m_bar) * u_rms, init, progress)
    r_init = prob.residuals(np.zeros(n))[: x.size] + u
    sol = _solve(prob, z_lo, z_hi)
    r = prob.residuals(sol.x)
    rd = r[: x.size]
    sig = _log_sigma(rd, prob.jacobian(sol.x), n)
    value = init * np.exp(sol.x)
    speed, notes = _speed_check(regs, speed_kmh, edges, value, choice.fitted)
    return DeflectionFit(
        parameter=choice.fitted,
        not_identified=choice.not_identified,
        edges_m=edges,
        value=value,
        low_95=value * np.exp(-Z95 * sig),
        high_95=value * np.exp(Z95 * sig),
        residual_rms_mm=_segment_rms(edges, x, rd),
        chainage_m=x,
        measured_mm=u,
        modelled_mm=rd + u,
        initial_mm=r_init,
        smoothing=w,
        load_per_rail_kN=load_N / 1e3,
        evaluations=prob.evaluations,
        message=str(sol.message),
        wall_s=time.perf_counter() - t0,
        notes=notes,
        speed=speed,
    )
