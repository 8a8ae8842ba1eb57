"""From the scenario's irregularity and defects to what the engine needs: the profile met
by every wheel at every step, voided sleepers and support-stiffness factors per sleeper.

Each defect's part comes from its module in solver/defects/ through the registry's hooks
(rail profile, wheel profile, sleeper void, support factor); nothing here names a type."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import defects as registry
from . import irregularity as irr
from .defects.base import DrawTrack, decimate
from .resolve import Resolved
from .scenario import SUPPORT_PARAMETERS, MeasuredIrregularity, RandomIrregularity
from .track import Void, sleeper_positions

MAX_REPORTED_POINTS = 6000
RAIL_GRID_STEP_M = 0.01  # the rail profile's grid without short defects, m (assumed)


@dataclass(frozen=True)
class Excitation:
    """Profiles met at the contacts: per step and wheel, plus track changes."""

    contact_offset_m: np.ndarray  # (steps + 1, wheels): rail profile + wheel defect, down +
    voids: tuple[Void, ...] = ()
    stiffness_factor: np.ndarray | None = None  # per sleeper
    inputs: dict | None = None
    # per sleeper, by SeatSupport array name ("pad_k", "ballast_k", "subgrade_k"): the
    # scenario's support_variation
    support_factors: dict[str, np.ndarray] | None = None

    def support_factor_min(self) -> float:
        """The smallest factor on the support under any sleeper (1 without any), -."""
        low = 1.0
        if self.stiffness_factor is not None and np.size(self.stiffness_factor):
            low = min(low, float(np.min(self.stiffness_factor)))
        for f in (self.support_factors or {}).values():
            low = min(low, float(np.min(f)))
        return low


def support_factors(res: Resolved) -> dict[str, np.ndarray] | None:
    """The scenario's ``support_variation`` per sleeper: each sleeper takes the factor of the
    sample nearest to its chainage (entries on one parameter multiply); None without any."""
    s = res.scenario
    if not s.support_variation:
        return None
    sleepers_x = sleeper_positions(s.track_length_m, list(res.regions))  # chainage
    out: dict[str, np.ndarray] = {}
    for v in s.support_variation:
        x, f = np.asarray(v.chainage_m, dtype=float), np.asarray(v.factor, dtype=float)
        i = np.clip(np.searchsorted(x, sleepers_x), 1, max(x.size - 1, 1))
        if x.size > 1:
            nearest = np.where(sleepers_x - x[i - 1] <= x[i] - sleepers_x, i - 1, i)
        else:
            nearest = np.zeros(sleepers_x.size, dtype=int)
        key = SUPPORT_PARAMETERS[v.parameter]
        out[key] = out.get(key, np.ones(sleepers_x.size)) * f[nearest]
    return out


def _measured_samples(res: Resolved, spec: MeasuredIrregularity) -> tuple[np.ndarray, np.ndarray]:
    if res.measured_profile is not None:  # parsed once, by resolve
        return res.measured_profile
    if spec.profile_csv is not None:
        return irr.parse_profile_csv(spec.profile_csv)
    arr = np.asarray(spec.profile, dtype=float).reshape(-1, 2)
    return arr[:, 0], arr[:, 1]


def excitation_for(res: Resolved) -> Excitation:
    """Profiles at the contacts for every step, voids and stiffness factors."""
    s = res.scenario
    x0, L = s.track_start_m, s.track_length_m
    veh = res.vehicle
    kinds = [(d, registry.kind_of(d)) for d in s.defects]
    variation = support_factors(res)
    if s.irregularity is None and not s.defects:
        return Excitation(np.zeros((res.n_steps + 1, veh.n_wheels)), support_factors=variation)
    grid = _rail_grid(res, kinds)
    reported: list[tuple] = []
    rail = np.zeros(grid.size)
    irregularity_info = _add_irregularity(res, grid, rail)
    for d, kind in kinds:
        if kind.rail_profile is not None:
            rail += kind.rail_profile(d, grid)
            reported.append((d, kind, d.model_dump()))
    offset = _wheel_offsets(res, kinds, grid, rail, reported)
    sleepers_x = sleeper_positions(L, list(res.regions))
    voids, factor = _sleeper_changes(kinds, sleepers_x, reported)
    track = DrawTrack(x0_m=float(x0), x1_m=float(x0 + L), sleepers_x_m=sleepers_x)
    has_factor = bool(np.any(factor != 1.0))
    return Excitation(
        contact_offset_m=offset,
        voids=tuple(voids),
        stiffness_factor=factor if has_factor else None,
        inputs=_reported_inputs(grid, rail, irregularity_info, reported, track),
        support_factors=variation,
    )


def _rail_grid(res: Resolved, kinds: list[tuple]) -> np.ndarray:
    """The chainages (m) of the rail profile's grid: ``RAIL_GRID_STEP_M``, finer for a defect
    that asks for it or a random irregularity's shortest wavelength / 20."""
    s = res.scenario
    dx = RAIL_GRID_STEP_M
    for d, kind in kinds:
        if kind.rail_grid_step_m is not None:
            dx = min(dx, kind.rail_grid_step_m(d))
    spec = s.irregularity
    if isinstance(spec, RandomIrregularity):
        dx = min(dx, _wavelengths(spec)[0] / 20)
    n = int(np.ceil(s.track_length_m / dx)) + 1
    return s.track_start_m + np.linspace(0.0, s.track_length_m, n)  # chainage


def _wavelengths(spec: RandomIrregularity) -> tuple[float, float]:
    """The random irregularity's (shortest, longest) wavelength, m: given or the spectrum's."""
    band = irr.SPECTRA[spec.spectrum]
    lo = spec.min_wavelength_m or band.default_min_wavelength_m
    hi = spec.max_wavelength_m or band.default_max_wavelength_m
    return lo, hi


def _add_irregularity(res: Resolved, grid: np.ndarray, rail: np.ndarray) -> dict | None:
    """Add the scenario's irregularity (random or measured) to ``rail`` (m, on ``grid``) and
    return what the result reports of it (None without one)."""
    spec = res.scenario.irregularity
    if isinstance(spec, RandomIrregularity):
        lo, hi = _wavelengths(spec)
        rail += spec.scale * irr.sample_profile(spec.spectrum, spec.seed, lo, hi, grid)
        return {
            "kind": "random",
            "spectrum": spec.spectrum,
            "seed": spec.seed,
            "min_wavelength_m": lo,
            "max_wavelength_m": hi,
            "scale": spec.scale,
        }
    if isinstance(spec, MeasuredIrregularity):
        xs, zs = _measured_samples(res, spec)
        rail += irr.measured_profile(xs, zs, grid, spec.scale)
        return {"kind": "measured", "scale": spec.scale, "samples": int(xs.size)}
    return None


def _wheel_offsets(
    res: Resolved, kinds: list[tuple], grid: np.ndarray, rail: np.ndarray, reported: list
) -> np.ndarray:
    """Profile met by each wheel at each step (steps + 1, wheels; m): the rail's at its
    position plus the wheel defects' (reported in ``reported``)."""
    x_wheels = res.wheel_positions_m()
    offset = np.interp(x_wheels, grid, rail)
    for d, kind in kinds:
        if kind.wheel_profile is not None:
            w, z, report = kind.wheel_profile(d, x_wheels, res.vehicle)
            offset[:, w] += z
            reported.append((d, kind, report))
    return offset


def _sleeper_changes(
    kinds: list[tuple], sleepers_x: np.ndarray, reported: list
) -> tuple[list[Void], np.ndarray]:
    """The defects' voided sleepers and support factor per sleeper (reported in
    ``reported``, voids first)."""
    voids = []
    for d, kind in kinds:
        if kind.sleeper_void is not None:
            k, gap_m, report = kind.sleeper_void(d, sleepers_x)
            voids.append(Void(sleeper=k, gap_m=gap_m))
            reported.append((d, kind, report))
    factor = np.ones(sleepers_x.size)
    for d, kind in kinds:
        if kind.support_factor is not None:
            factor *= kind.support_factor(d, sleepers_x)
            reported.append((d, kind, d.model_dump()))
    return voids, factor


def _reported_inputs(
    grid: np.ndarray,
    rail: np.ndarray,
    irregularity_info: dict | None,
    reported: list,
    track: DrawTrack,
) -> dict:
    """The result's ``inputs``: the rail profile (decimated, mm) with the irregularity's
    description, and each defect's report with its drawing."""
    if irregularity_info is not None or np.any(rail != 0):
        xr, zr = decimate(grid, rail, MAX_REPORTED_POINTS)
        profile = {"x_m": xr.round(4).tolist(), "z_mm": (zr * 1e3).round(5).tolist()}
    else:
        profile = None
    return {
        "irregularity": None
        if profile is None
        else {**(irregularity_info or {}), "x_m": profile["x_m"], "z_mm": profile["z_mm"]},
        "defects": [
            {**report, "drawing": registry.drawing_for(d, kind, report, track)}
            for d, kind, report in reported
        ],
    }
