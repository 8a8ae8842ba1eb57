"""Whether a loaded deflection measured at a speed may be fitted with the quasi-static model.

A load moving at speed v on a beam on a Winkler foundation (bending stiffness E I, foundation
modulus k, mass m per metre) deflects, in the undamped steady state, under the load by

    w_dyn(0) = w_static(0) / sqrt(1 - (v / v_cr)^2),   v_cr = (4 k E I / m^2)^(1/4)

(Kenney 1954; Fryba 1999, ch. 1: the integral of 1 / (E I q^4 - m v^2 q^2 + k) over the
wavenumber q). The calibration's forward model is static (the dynamic forward model is not
implemented), so a deflection measured at a speed is fitted as if it were static, and the
fitted stiffness comes out low by about the amplification to the power 4/3 (w ~ k^(-3/4)).
This module gives that amplification on the line's track (the solver's
``active.critical_speed_m_per_s``: the seat springs in series per sleeper spacing, the rail
plus its sleeper and ballast block as the mass) and on the fitted one (each segment's value in
place of the line's), and the limit up to which the static model is taken to hold."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from trackvib.solver.active import critical_speed_m_per_s
from trackvib.solver.properties import Region, TrackProperties

# Amplification of the deflection up to which a measurement at speed is fitted with the
# static model (assumed, not sourced): 2 % in deflection, about 2.7 % in stiffness, well inside
# the 5 % noise of the synthetic test and the 10 % it asks for.
QUASI_STATIC_LIMIT = 1.02
SOURCE = (
    "undamped beam on a Winkler foundation under a moving load: Kenney, J. T. (1954), "
    "Steady-state vibrations of beam on elastic foundation for moving load, J. Appl. Mech. 21, "
    "359-364; Fryba, L. (1999), Vibration of Solids and Structures under Moving Loads, 3rd "
    "ed., Thomas Telford, ch. 1"
)


def amplification(speed_m_per_s: float, critical_m_per_s: float) -> float:
    """w_dyn / w_static under the load, 1 / sqrt(1 - (v / v_cr)^2) (inf at or above v_cr)."""
    a = speed_m_per_s / critical_m_per_s
    return math.inf if a >= 1.0 else 1.0 / math.sqrt(1.0 - a * a)


def highest_quasi_static_speed_kmh(critical_m_per_s: float) -> float:
    """The speed at which the amplification reaches QUASI_STATIC_LIMIT, km/h."""
    return 3.6 * critical_m_per_s * math.sqrt(1.0 - QUASI_STATIC_LIMIT**-2)


@dataclass(frozen=True)
class SpeedCheck:
    """The amplification of a deflection measured at ``speed_kmh`` on the softest track of
    the measured stretch (critical speed ``critical_speed_kmh``, found at ``at_m``)."""

    speed_kmh: float
    critical_speed_kmh: float
    at_m: float
    dynamic_amplification: float

    @property
    def holds(self) -> bool:
        return self.dynamic_amplification <= QUASI_STATIC_LIMIT

    @property
    def highest_speed_kmh(self) -> float:
        return highest_quasi_static_speed_kmh(self.critical_speed_kmh / 3.6)

    def to_dict(self) -> dict:
        a = self.dynamic_amplification
        return {
            "speed_kmh": self.speed_kmh,
            "critical_speed_kmh": self.critical_speed_kmh,
            "at_m": self.at_m,
            "dynamic_amplification": a if math.isfinite(a) else None,
            "limit": QUASI_STATIC_LIMIT,
            "limit_source": "assumed",
            "highest_quasi_static_speed_kmh": self.highest_speed_kmh,
            "quasi_static_holds": self.holds,
            "source": SOURCE,
        }

    def words(self) -> str:
        a = self.dynamic_amplification
        amp = f"{100 * (a - 1):.1f} %" if math.isfinite(a) else "without bound"
        return (
            f"speed_kmh {self.speed_kmh:g}: the lowest critical speed of the track is "
            f"{self.critical_speed_kmh:.0f} km/h (at {self.at_m:g} m), so the deflection under "
            f"the moving load is {amp} above the static one (a beam on a Winkler foundation, "
            f"undamped); the static model is used up to {100 * (QUASI_STATIC_LIMIT - 1):g} % "
            f"(assumed), that is up to {self.highest_speed_kmh:.0f} km/h here"
        )


def _worst(speed_kmh: float, places: Sequence[tuple[float, TrackProperties]]) -> SpeedCheck:
    crit = [(critical_speed_m_per_s(p), x) for x, p in places]
    v_cr, at = min(crit)
    return SpeedCheck(float(speed_kmh), 3.6 * v_cr, float(at), amplification(speed_kmh / 3.6, v_cr))


def _props_at(regions: list[Region], x: float) -> TrackProperties:
    """The properties at chainage ``x``: the last section region holding it, else the base."""
    for r in reversed(regions[1:]):
        if r.start_m <= x < r.end_m:
            return r.props
    return regions[0].props


def line_check(regions: list[Region], speed_kmh: float, start_m: float, end_m: float):
    """The check on the line's track as it stands, over [start_m, end_m]: every section
    region reaching the stretch, and the base track where the sections leave a gap."""
    reach = [r for r in regions[1:] if r.start_m < end_m and r.end_m > start_m]
    places = [(max(r.start_m, start_m), r.props) for r in reach]
    covered = sum(min(r.end_m, end_m) - max(r.start_m, start_m) for r in reach)
    if covered < end_m - start_m or not places:
        places.append((start_m, regions[0].props))
    return _worst(speed_kmh, places)


def fitted_check(
    regions: list[Region],
    speed_kmh: float,
    edges_m: np.ndarray,
    values: np.ndarray,
    parameter: str,
) -> SpeedCheck:
    """The check on the fitted track: on each segment, the track at its middle with the
    fitted spring ``parameter`` ("subgrade.stiffness_N_per_m") at the segment's value."""
    field = parameter.replace(".", "_")
    places = []
    for j, value in enumerate(values):
        mid = 0.5 * (float(edges_m[j]) + float(edges_m[j + 1]))
        props = dataclasses.replace(_props_at(regions, mid), **{field: float(value)})
        places.append((float(edges_m[j]), props))
    return _worst(speed_kmh, places)
