"""Track parameters: the properties of one rail seat, the regions they apply on, and voids."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class TrackProperties:
    """Complete parameters of one rail seat (SI units)."""

    E_Pa: float
    I_m4: float
    area_m2: float
    mass_kg_per_m: float
    shear_modulus_Pa: float
    shear_coefficient: float
    timoshenko: bool
    elements_per_bay: int
    damping_ratio: float
    damping_frequencies_Hz: tuple[float, float]
    pad_stiffness_N_per_m: float
    pad_damping_Ns_per_m: float
    sleeper_mass_kg: float
    sleeper_spacing_m: float
    sleeper_effective_length_m: float
    sleeper_width_m: float
    ballast_mass_kg: float
    ballast_stiffness_N_per_m: float
    ballast_damping_Ns_per_m: float
    ballast_shear_stiffness_N_per_m: float
    ballast_shear_damping_Ns_per_m: float
    ballast_depth_m: float
    ballast_stress_angle_deg: float
    subgrade_stiffness_N_per_m: float
    subgrade_damping_Ns_per_m: float
    rigid_subgrade: bool

    @property
    def bearing_area_m2(self) -> float:
        """Sleeper-ballast contact area of one rail seat, m^2."""
        return self.sleeper_effective_length_m * self.sleeper_width_m

    @property
    def subgrade_area_m2(self) -> float:
        """Area on the subgrade after spreading through the ballast depth, m^2."""
        spread = 2 * self.ballast_depth_m * math.tan(math.radians(self.ballast_stress_angle_deg))
        return (self.sleeper_width_m + spread) * (self.sleeper_effective_length_m + spread)

    @property
    def support_stiffness_N_per_m(self) -> float:
        """Series static stiffness of pad, ballast and subgrade of one seat, N/m."""
        parts = [self.pad_stiffness_N_per_m, self.ballast_stiffness_N_per_m]
        if not self.rigid_subgrade:
            parts.append(self.subgrade_stiffness_N_per_m)
        return 1.0 / sum(1.0 / k for k in parts)


@dataclass(frozen=True)
class Region:
    """Track properties that apply on [start_m, end_m)."""

    start_m: float
    end_m: float
    props: TrackProperties


@dataclass(frozen=True)
class Void:
    """A voided sleeper: unilateral gap between sleeper and ballast."""

    sleeper: int
    gap_m: float
