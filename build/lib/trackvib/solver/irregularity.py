"""Random vertical track irregularity and measured rail profiles.

Pure numpy/scipy, SI units inside. A profile ``z`` is in metres, positive where the rail
surface lies lower than nominal (a dip), the same convention as :mod:`trackvib.solver.defects`.

Spectra are one-sided spatial power spectral densities ``S(Omega)`` in m^2/(rad/m) of the
spatial angular frequency ``Omega = 2 pi / wavelength`` in rad/m, so that the variance over a
wavelength band is ``integral S(Omega) dOmega`` over that band (no factor 2 or 2 pi).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Literal

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

CM2_TO_M2 = 1e-4
"""cm^2 -> m^2: the FRA formula and its A_v are given in cm^2."""

REPEAT_LENGTH_M = 3000.0
"""Target repeat length of a sampled profile [m]; sets the default number of components."""

MIN_COMPONENTS = 256
MAX_COMPONENTS = 20_000

_BLOCK_ELEMENTS = 2_000_000
"""Work-array size per chunk (complex or float elements): about 32 MB, keeps memory flat."""

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


def fra_psd(
    omega_rad_per_m: npt.ArrayLike,
    a_v_cm2_rad_per_m: float,
    omega_c_rad_per_m: float = 0.8245,
    k: float = 0.25,
) -> FloatArray:
    """US FRA vertical profile PSD in m^2/(rad/m).

    ``S = k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2))``, which the source gives in
    cm^2/(rad/m) with ``A_v`` in cm^2 rad/m; the result is converted to m^2/(rad/m) (x 1e-4).
    """
    w2 = np.asarray(omega_rad_per_m, dtype=float) ** 2
    wc2 = omega_c_rad_per_m**2
    return CM2_TO_M2 * k * a_v_cm2_rad_per_m * wc2 / (w2 * (w2 + wc2))


def german_psd(
    omega_rad_per_m: npt.ArrayLike,
    a_v_m2_rad_per_m: float,
    omega_c_rad_per_m: float = 0.8246,
    omega_r_rad_per_m: float = 0.0206,
) -> FloatArray:
    """German (ERRI) vertical PSD in m^2/(rad/m).

    ``S = A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))`` with ``A_v`` in
    m^2 rad/m.
    """
    w2 = np.asarray(omega_rad_per_m, dtype=float) ** 2
    wc2 = omega_c_rad_per_m**2
    return a_v_m2_rad_per_m * wc2 / ((w2 + omega_r_rad_per_m**2) * (w2 + wc2))


@dataclass(frozen=True)
class Spectrum:
    """One named irregularity spectrum with its source parameters and default band.

    ``a_v`` is in the unit of its family's source formula: cm^2 rad/m for ``"fra"``,
    m^2 rad/m for ``"german"``. :meth:`psd` always returns m^2/(rad/m).

    Default bands: FRA uses the 1.524-304.8 m band it is defined on (5 ft to 1000 ft).
    The German spectra default to 1-120 m (an assumption, configurable): below about 1 m
    the short-wave content is what rail dips and corrugation describe, and the spectrum is
    not meant for it; 120 m covers car-body bounce (about 0.7-1 Hz) up to about 300 km/h
    (wavelength = speed / frequency) and the EN 13848 D1/D2 bands (3-70 m), while staying of
    the order of the modelled track length.
    """

    name: str
    label: str
    family: Literal["fra", "german"]
    a_v: float
    omega_c_rad_per_m: float
    omega_r_rad_per_m: float = 0.0
    k: float = 1.0
    default_min_wavelength_m: float = 1.0
    default_max_wavelength_m: float = 120.0

    def psd(self, omega_rad_per_m: npt.ArrayLike) -> FloatArray:
        """One-sided PSD in m^2/(rad/m) at ``omega_rad_per_m`` [rad/m]."""
        if self.family == "fra":
            return fra_psd(omega_rad_per_m, self.a_v, self.omega_c_rad_per_m, self.k)
        return german_psd(omega_rad_per_m, self.a_v, self.omega_c_rad_per_m, self.omega_r_rad_per_m)


_FRA_A_V_CM2 = (1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339)

SPECTRA: Mapping[str, Spectrum] = MappingProxyType(
    {
        **{
            f"fra-{cls}": Spectrum(
                name=f"fra-{cls}",
                label=f"US FRA class {cls}",
                family="fra",
                a_v=a_v,
                omega_c_rad_per_m=0.8245,
                k=0.25,
                default_min_wavelength_m=1.524,
                default_max_wavelength_m=304.8,
            )
            for cls, a_v in enumerate(_FRA_A_V_CM2, start=1)
        },
        "german-low": Spectrum(
            name="german-low",
            label="German (ERRI) low disturbance",
            family="german",
            a_v=4.032e-7,
            omega_c_rad_per_m=0.8246,
            omega_r_rad_per_m=0.0206,
        ),
        "german-high": Spectrum(
            name="german-high",
            label="German (ERRI) high disturbance",
            family="german",
            a_v=1.080e-6,
            omega_c_rad_per_m=0.8246,
            omega_r_rad_per_m=0.0206,
        ),
    }
)
"""FRA classes 1-6 (class 6 is the best track) and the German low/high disturbance spectra.

The one list of spectra: the scenario's ``spectrum`` names, the service's ``GET /presets``
``spectra`` and the dashboard's spectrum selects all come from it (:func:`describe_spectra`)."""


def describe_spectra() -> list[dict[str, str | float]]:
    """The spectra as JSON-ready rows in :data:`SPECTRA` order: ``name``, human ``label``,
    ``family`` and the default wavelength band [m]."""
    return [
        {
            "name": s.name,
            "label": s.label,
            "family": s.family,
            "default_min_wavelength_m": s.default_min_wavelength_m,
            "default_max_wavelength_m": s.default_max_wavelength_m,
        }
        for s in SPECTRA.values()
    ]


@dataclass(frozen=True)
class Components:
    """Harmonic components of a sampled profile: ``z = sum a_k cos(Omega_k x + phi_k)``."""

    omega_rad_per_m: FloatArray
    amplitude_m: FloatArray
    phase_rad: FloatArray

    @property
    def variance_m2(self) -> float:
        """Ensemble variance of the profile [m^2] (``sum a_k^2 / 2``)."""
        return float(0.5 * np.sum(self.amplitude_m**2))


def get_spectrum(spectrum: str) -> Spectrum:
    """Look up a spectrum by name; ValueError naming the valid choices otherwise."""
    try:
        return SPECTRA[spectrum]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown irregularity spectrum {spectrum!r}; choose one of {', '.join(SPECTRA)}"
        ) from None


def psd(spectrum: str, omega_rad_per_m: npt.ArrayLike) -> FloatArray:
    """One-sided PSD of ``spectrum`` in m^2/(rad/m) at ``omega_rad_per_m`` > 0 [rad/m]."""
    omega = np.asarray(omega_rad_per_m, dtype=float)
    if not np.all(omega > 0):
        raise ValueError("spatial frequency omega_rad_per_m must be > 0")
    return get_spectrum(spectrum).psd(omega)


def _band(min_wavelength_m: float, max_wavelength_m: float) -> tuple[float, float]:
    """Wavelength band [m] -> (omega_min, omega_max) [rad/m], validated."""
    lo, hi = float(min_wavelength_m), float(max_wavelength_m)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise ValueError(
            "wavelength band must satisfy 0 < min_wavelength_m < max_wavelength_m, "
            f"got {min_wavelength_m!r} and {max_wavelength_m!r}"
        )
    return 2 * math.pi / hi, 2 * math.pi / lo


def band_variance(spectrum: str, min_wavelength_m: float, max_wavelength_m: float) -> float:
    """Variance [m^2] of ``spectrum`` over a wavelength band: integral of S dOmega.

    Integrated by adaptive quadrature in ``ln Omega`` (S dOmega = S Omega d ln Omega).
    """
    spec = get_spectrum(spectrum)
    w_lo, w_hi = _band(min_wavelength_m, max_wavelength_m)

    def integrand(u: float) -> float:
        w = math.exp(u)
        return float(spec.psd(w)) * w

    from scipy import integrate  # here: importing scipy.integrate costs 0.35 s at start-up

    value, _ = integrate.quad(
        integrand, math.log(w_lo), math.log(w_hi), epsabs=0.0, epsrel=1e-10, limit=200
    )
    return float(value)


def default_n_components(min_wavelength_m: float, max_wavelength_m: float) -> int:
    """Default number of components: a uniform grid that repeats after ~3 km.

    ``N = REPEAT_LENGTH_M (1/lambda_min - 1/lambda_max)``, clipped to 256..20000. Components
    on a uniform grid of spacing dOmega are orthogonal over 2 pi / dOmega, so a sample of that
    length has exactly the band variance, and shorter samples converge quickly.
    """
    _band(min_wavelength_m, max_wavelength_m)
    n = math.ceil(REPEAT_LENGTH_M * (1.0 / min_wavelength_m - 1.0 / max_wavelength_m))
    return int(min(max(n, MIN_COMPONENTS), MAX_COMPONENTS))


def components(
    spectrum: str,
    seed: int,
    min_wavelength_m: float,
    max_wavelength_m: float,
    n_components: int | None = None,
) -> Components:
    """Harmonic components of a random profile over a wavelength band [m].

    The band ``[2 pi/lambda_max, 2 pi/lambda_min]`` is cut into ``n_components`` equal bins;
    each component sits at its bin centre with amplitude ``sqrt(2 P_k)``, ``P_k`` the PSD
    integrated over the bin (8-point Gauss in ln Omega), so ``sum a_k^2 / 2`` equals
    :func:`band_variance`. Phases are uniform on [0, 2 pi) from
    ``numpy.random.default_rng(seed)``: the same arguments give the same components.
    """
    spec = get_spectrum(spectrum)
    w_lo, w_hi = _band(min_wavelength_m, max_wavelength_m)
    n = n_components
    if n is None:
        n = default_n_components(min_wavelength_m, max_wavelength_m)
    if int(n) != n or n < 1:
        raise ValueError(f"n_components must be a positive integer, got {n_components!r}")
    n = int(n)
    edges = np.linspace(w_lo, w_hi, n + 1)
    u_lo, u_hi = np.log(edges[:-1]), np.log(edges[1:])
    half = 0.5 * (u_hi - u_lo)[:, None]
    u = 0.5 * (u_lo + u_hi)[:, None] + half * _GAUSS_NODES
    w_nodes = np.exp(u)
    power = np.sum(half * _GAUSS_WEIGHTS * spec.psd(w_nodes) * w_nodes, axis=1)
    rng = np.random.default_rng(seed)
    return Components(
        omega_rad_per_m=0.5 * (edges[:-1] + edges[1:]),
        amplitude_m=np.sqrt(2.0 * power),
        phase_rad=rng.uniform(0.0, 2.0 * math.pi, n),
    )


def _evaluate_uniform(comp: Components, x0: float, dx: float, n_x: int) -> FloatArray:
    """Profile at ``x0 + j dx``, j < n_x, by blocked complex matrix products.

    z(x_b + xi_j) = Re sum_k [exp(i W_k xi_j)] [a_k exp(i (W_k x_b + phi_k))].
    """
    w = comp.omega_rad_per_m
    coef = comp.amplitude_m * np.exp(1j * comp.phase_rad)
    m = max(1, min(n_x, _BLOCK_ELEMENTS // w.size))
    basis = np.exp(1j * np.multiply.outer(np.arange(m) * dx, w))  # (m, N)
    n_blocks = -(-n_x // m)
    group = max(1, min(_BLOCK_ELEMENTS // w.size, _BLOCK_ELEMENTS // m))
    out = np.empty(n_blocks * m)
    for g0 in range(0, n_blocks, group):
        starts = x0 + np.arange(g0, min(g0 + group, n_blocks)) * (m * dx)
        block_coef = coef[:, None] * np.exp(1j * np.multiply.outer(w, starts))  # (N, G)
        z = (basis @ block_coef).real  # (m, G)
        out[g0 * m : (g0 + starts.size) * m] = z.T.ravel()
    return out[:n_x]


def _evaluate_general(comp: Components, x: FloatArray) -> FloatArray:
    """Profile at arbitrary points, chunked over x so the cosine array stays small."""
    w, a, phi = comp.omega_rad_per_m, comp.amplitude_m, comp.phase_rad
    chunk = max(1, _BLOCK_ELEMENTS // w.size)
    out = np.empty(x.size)
    for i in range(0, x.size, chunk):
        arg = np.multiply.outer(x[i : i + chunk], w)
        arg += phi
        np.cos(arg, out=arg)
        out[i : i + chunk] = arg @ a
    return out


def evaluate(comp: Components, x_m: npt.ArrayLike) -> FloatArray:
    """Profile z [m] of ``comp`` at positions ``x_m`` [m] (any shape; same shape out)."""
    x = np.asarray(x_m, dtype=float)
    flat = x.ravel()
    if not np.all(np.isfinite(flat)):
        raise ValueError("x_m must be finite")
    if flat.size >= 2:
        dx = (flat[-1] - flat[0]) / (flat.size - 1)
        grid = flat[0] + np.arange(flat.size) * dx
        if dx != 0 and np.max(np.abs(flat - grid)) <= 1e-9:
            return _evaluate_uniform(comp, float(flat[0]), float(dx), flat.size).reshape(x.shape)
    return _evaluate_general(comp, flat).reshape(x.shape)


def sample_profile(
    spectrum: str,
    seed: int,
    min_wavelength_m: float,
    max_wavelength_m: float,
    x_m: npt.ArrayLike,
    n_components: int | None = None,
) -> FloatArray:
    """Random profile z [m] (positive = dip) at ``x_m`` [m], deterministic for ``seed``.

    ``z(x) = sum_k sqrt(2 S(W_k) dW) cos(W_k x + phi_k)`` with bin-integrated power, see
    :func:`components`. The same seed, band and ``n_components`` give the same profile at a
    given x whatever points are asked for, so every wheel meets the same rail. Evenly spaced
    x (600 m at 1 cm with ~2000 components: well under a second, ~100 MB) takes a blocked
    matrix-product path; other x are evaluated directly in chunks.
    """
    comp = components(spectrum, seed, min_wavelength_m, max_wavelength_m, n_components)
    return evaluate(comp, x_m)


def measured_profile(
    x_m_samples: npt.ArrayLike,
    z_mm_samples: npt.ArrayLike,
    x_m: npt.ArrayLike,
    scale: float = 1.0,
) -> FloatArray:
    """Measured profile [mm, positive = dip] linearly interpolated onto ``x_m`` [m] -> z [m].

    ``scale`` (dimensionless) multiplies the measured values (use -1 for data recorded with
    positive = up). Raises ValueError if the samples are not strictly increasing in x or if
    any requested x lies outside the measured stretch.
    """
    xs = np.asarray(x_m_samples, dtype=float)
    zs = np.asarray(z_mm_samples, dtype=float)
    x = np.asarray(x_m, dtype=float)
    if xs.ndim != 1 or zs.shape != xs.shape:
        raise ValueError(
            "profile samples must be two 1-D sequences of equal length (x_m, z_mm), "
            f"got shapes {xs.shape} and {zs.shape}"
        )
    if xs.size < 2:
        raise ValueError(f"a measured profile needs at least 2 samples, got {xs.size}")
    if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(zs))):
        raise ValueError("profile samples must be finite numbers")
    bad = np.flatnonzero(np.diff(xs) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(
            "profile x_m samples must be strictly increasing: "
            f"sample {i} (x = {xs[i]:g} m) does not exceed sample {i - 1} (x = {xs[i - 1]:g} m)"
        )
    if not math.isfinite(scale):
        raise ValueError(f"scale must be a finite number, got {scale!r}")
    if x.size and not np.all(np.isfinite(x)):
        raise ValueError("x_m must be finite")
    if x.size:
        lo, hi = float(np.min(x)), float(np.max(x))
        tol = 1e-9
        if lo < xs[0] - tol or hi > xs[-1] + tol:
            raise ValueError(
                f"the track needs the profile over x = {lo:g} .. {hi:g} m but the measured "
                f"profile only covers x = {xs[0]:g} .. {xs[-1]:g} m"
            )
    return scale * 1e-3 * np.interp(x, xs, zs)


def parse_profile_csv(text: str) -> tuple[FloatArray, FloatArray]:
    """Parse ``x_m,z_mm`` CSV text into (x [m], z [mm]) arrays.

    An optional header line ``x_m,z_mm`` may come first; blank lines and lines starting
    with ``#`` are skipped. Every other line is two comma-separated numbers with x strictly
    increasing. Errors are ValueErrors naming the 1-based line number.
    """
    xs: list[float] = []
    zs: list[float] = []
    seen_data_or_header = False
    for lineno, raw in enumerate(text.lstrip("\ufeff").splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if not seen_data_or_header:
            seen_data_or_header = True
            if [f.lower() for f in fields] == ["x_m", "z_mm"]:
                continue
        if len(fields) != 2:
            raise ValueError(
                f"line {lineno}: expected 2 comma-separated values 'x_m,z_mm', "
                f"got {len(fields)}: {line!r}"
            )
        try:
            x, z = float(fields[0]), float(fields[1])
        except ValueError:
            raise ValueError(
                f"line {lineno}: expected two numbers 'x_m,z_mm' (the header 'x_m,z_mm' is "
                f"only allowed on the first line), got {line!r}"
            ) from None
        if not (math.isfinite(x) and math.isfinite(z)):
            raise ValueError(f"line {lineno}: values must be finite numbers, got {line!r}")
        if xs and x <= xs[-1]:
            raise ValueError(
                f"line {lineno}: x_m must be strictly increasing, {x:g} m follows {xs[-1]:g} m"
            )
        xs.append(x)
        zs.append(z)
    if len(xs) < 2:
        raise ValueError(f"a measured profile needs at least 2 data rows, got {len(xs)}")
    return np.array(xs), np.array(zs)
