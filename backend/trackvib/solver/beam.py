"""Rail beam elements: Euler-Bernoulli (Hermite cubic) and Timoshenko (Friedman-Kosmatka).

Both use two nodes with (deflection w, rotation theta); the Timoshenko element's shape
functions depend on phi = 12 EI / (kappa G A L^2) and reduce to Hermite cubics at phi = 0.
Mass matrices are consistent; the Timoshenko one includes rotary inertia.
"""

from __future__ import annotations

import numba
import numpy as np

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_GAUSS_XI = 0.5 * (_GAUSS_X + 1.0)
_GAUSS_WI = 0.5 * _GAUSS_W


def shear_parameter(EI: float, kappa_GA: float | None, length_m: float) -> float:
    """phi = 12 EI / (kappa G A L^2); zero for an Euler-Bernoulli element."""
    return 0.0 if kappa_GA is None else 12.0 * EI / (kappa_GA * length_m**2)


@numba.njit(cache=True, inline="always")
def shape_values(xi: float, length_m: float, phi: float) -> tuple[float, float, float, float]:
    """The four deflection shape functions (w1, t1, w2, t2) at one xi in [0, 1] of an element
    of ``length_m`` and shear parameter ``phi`` (compiled: the contact tables evaluate them
    at every step and wheel)."""
    d = 1.0 / (1.0 + phi)
    x2 = xi * xi
    x3 = xi * xi * xi
    return (
        d * (2 * x3 - 3 * x2 - phi * xi + 1 + phi),
        length_m * d * (x3 - (2 + phi / 2) * x2 + (1 + phi / 2) * xi),
        -d * (2 * x3 - 3 * x2 - phi * xi),
        length_m * d * (x3 - (1 - phi / 2) * x2 - (phi / 2) * xi),
    )


@numba.njit(cache=True)
def _deflection_shapes(xi, length_m, phi, out):
    for k in range(xi.size):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = shape_values(xi[k], length_m[k], phi[k])


def deflection_shape(xi: np.ndarray, length_m, phi) -> np.ndarray:
    """Deflection shape functions N(xi), xi in [0, 1]; returns (..., 4) for (w1, t1, w2, t2)."""
    args = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (xi, length_m, phi)))
    flat = [np.ascontiguousarray(a).ravel() for a in args]
    out = np.empty((flat[0].size, 4))
    _deflection_shapes(*flat, out)
    return out.reshape((*args[0].shape, 4))


def rotation_shape(xi: np.ndarray, length_m: float, phi: float) -> np.ndarray:
    """Rotation shape functions (..., 4) of the Friedman-Kosmatka element."""
    xi = np.asarray(xi, dtype=float)
    L, p = float(length_m), float(phi)
    d = 1.0 / (1.0 + p)
    return np.stack(
        [
            6 * d / L * (xi * xi - xi),
            d * (3 * xi * xi - (4 + p) * xi + 1 + p),
            -6 * d / L * (xi * xi - xi),
            d * (3 * xi * xi - (2 - p) * xi),
        ],
        axis=-1,
    )


def element_stiffness(EI: float, length_m: float, phi: float) -> np.ndarray:
    """4x4 bending stiffness, N/m units per DOF pair (exact for both theories)."""
    L, p = length_m, phi
    c = EI / ((1 + p) * L**3)
    return c * np.array(
        [
            [12, 6 * L, -12, 6 * L],
            [6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2],
            [-12, -6 * L, 12, -6 * L],
            [6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2],
        ]
    )


def element_mass(
    mass_per_m: float, rotary_inertia_per_m: float, length_m: float, phi: float
) -> np.ndarray:
    """4x4 consistent mass: m int N^T N dx + (rho I) int Nt^T Nt dx (Gauss quadrature)."""
    Nw = deflection_shape(_GAUSS_XI, length_m, phi)
    Nt = rotation_shape(_GAUSS_XI, length_m, phi)
    w = _GAUSS_WI * length_m
    return mass_per_m * (Nw.T * w) @ Nw + rotary_inertia_per_m * (Nt.T * w) @ Nt


def rayleigh_coefficients(damping_ratio: float, f1_Hz: float, f2_Hz: float) -> tuple[float, float]:
    """(alpha in 1/s, beta in s) giving the damping ratio at both frequencies.

    Solves (1/2) [[1/w1, w1], [1/w2, w2]] [alpha, beta] = [zeta, zeta] (seed eq. 11, corrected).
    """
    w1, w2 = 2 * np.pi * f1_Hz, 2 * np.pi * f2_Hz
    a = 0.5 * np.array([[1 / w1, w1], [1 / w2, w2]])
    alpha, beta = np.linalg.solve(a, [damping_ratio, damping_ratio])
    return float(alpha), float(beta)
