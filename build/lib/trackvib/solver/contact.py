"""Nonlinear Hertz wheel-rail contact: P = C_H d^1.5 for d > 0, zero otherwise."""

from __future__ import annotations

import numpy as np

# Zhai's contact coefficient G = a * R^b in m/N^(2/3), R the wheel radius in m.
ZHAI_G = {"conical": (4.57e-8, -0.149), "worn": (3.86e-8, -0.115)}


def hertz_constant(wheel_radius_m: float, tread: str = "conical") -> float:
    """C_H = G^(-3/2) in N/m^1.5 from Zhai's formula for a conical or worn tread."""
    a, b = ZHAI_G[tread]
    return float((a * wheel_radius_m**b) ** -1.5)


def hertz_force(compression_m, hertz_constant_N_per_m1_5: float):
    """Contact force in N; zero where the wheel has lost contact (compression <= 0)."""
    d = np.maximum(np.asarray(compression_m, dtype=float), 0.0)
    return hertz_constant_N_per_m1_5 * d**1.5


def static_compression(load_N: float, hertz_constant_N_per_m1_5: float) -> float:
    """Static Hertz compression d0 = (P / C_H)^(2/3) in m."""
    return float((load_N / hertz_constant_N_per_m1_5) ** (2.0 / 3.0))


def linearised_stiffness(load_N: float, hertz_constant_N_per_m1_5: float) -> float:
    """Tangent contact stiffness k_H = 1.5 C_H^(2/3) P^(1/3) in N/m."""
    return float(1.5 * hertz_constant_N_per_m1_5 ** (2.0 / 3.0) * load_N ** (1.0 / 3.0))
