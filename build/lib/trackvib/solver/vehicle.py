"""Vehicle multibody model (per rail): cars of body + 2 bogies + 4 wheels, or moving loads.

Degrees of freedom per car: body bounce z and pitch theta, each bogie's bounce and pitch,
each wheel's bounce; z is positive downward and a point at distance s ahead of a body's
centre moves by z + s * theta. Springs and dampers are assembled from incidence vectors
(Newton's laws via potential energy), which avoids the coupling errors of seed eq. (2)-(4).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .presets import GRAVITY_M_PER_S2


@dataclass(frozen=True)
class CarParameters:
    """A complete car per rail, SI units."""

    body_mass_kg: float
    body_pitch_inertia_kg_m2: float
    bogie_mass_kg: float
    bogie_pitch_inertia_kg_m2: float
    wheel_mass_kg: float
    primary_stiffness_N_per_m: float
    primary_damping_Ns_per_m: float
    secondary_stiffness_N_per_m: float
    secondary_damping_Ns_per_m: float
    bogie_spacing_m: float
    wheelbase_m: float
    length_m: float
    hertz_constant_N_per_m1_5: float
    wheel_radius_m: float


@dataclass(frozen=True)
class VehicleModel:
    """Matrices and wheel data of the whole vehicle; wheels ordered leading first."""

    kind: str  # "car", "moving_load", "single_wheel"
    mass: np.ndarray  # (n, n) kg
    damping: np.ndarray  # (n, n) N s/m
    stiffness: np.ndarray  # (n, n) N/m
    force_N: np.ndarray  # (n,) constant external force: gravity and constant loads
    wheel_dof: np.ndarray  # (w,) vehicle DOF of each wheel, -1 for a prescribed load
    wheel_offset_m: np.ndarray  # (w,) distance behind the leading wheel
    hertz_constant: np.ndarray  # (w,) N/m^1.5 (0 for prescribed loads)
    wheel_radius_m: np.ndarray  # (w,) (nan for prescribed loads)
    prescribed_load_N: np.ndarray  # (w,) constant force of a moving load (0 for wheels)
    body_dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    body_pitch_dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    bogie_dofs: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    front_overhang_m: float = 0.0
    rear_overhang_m: float = 0.0

    @property
    def n_dofs(self) -> int:
        return self.mass.shape[0]

    @property
    def n_wheels(self) -> int:
        return self.wheel_offset_m.size

    @property
    def wheel_extent_m(self) -> float:
        return float(self.wheel_offset_m.max())

    def static_wheel_loads_N(self) -> np.ndarray:
        """Static wheel loads from the vehicle alone (its supports are statically determinate)."""
        loads = self.prescribed_load_N.copy()
        wheels = np.flatnonzero(self.wheel_dof >= 0)
        if wheels.size:
            w = self.wheel_dof[wheels]
            o = np.setdiff1d(np.arange(self.n_dofs), w)
            K, F = self.stiffness, self.force_N
            u_o = np.linalg.solve(K[np.ix_(o, o)], F[o]) if o.size else np.zeros(0)
            loads[wheels] = F[w] - K[np.ix_(w, o)] @ u_o
        return loads

    def rest_state(self, wheel_displacement_m: np.ndarray) -> np.ndarray:
        """Vehicle displacements with the wheels at given positions and every spring unstressed."""
        u = np.zeros(self.n_dofs)
        wheels = np.flatnonzero(self.wheel_dof >= 0)
        w = self.wheel_dof[wheels]
        u[w] = wheel_displacement_m[wheels]
        o = np.setdiff1d(np.arange(self.n_dofs), w)
        if o.size:
            K = self.stiffness
            u[o] = np.linalg.solve(K[np.ix_(o, o)], -K[np.ix_(o, w)] @ u[w])
        return u

    def static_state(self, wheel_displacement_m: np.ndarray) -> np.ndarray:
        """Vehicle displacements in equilibrium under its weight, wheels at given positions."""
        u = self.rest_state(wheel_displacement_m)
        w = self.wheel_dof[self.wheel_dof >= 0]
        o = np.setdiff1d(np.arange(self.n_dofs), w)
        if o.size:
            K, F = self.stiffness, self.force_N
            u[o] = np.linalg.solve(K[np.ix_(o, o)], F[o] - K[np.ix_(o, w)] @ u[w])
        return u


def _spring(K: np.ndarray, g: np.ndarray, k: float) -> None:
    K += k * np.outer(g, g)


def car_matrices(car: CarParameters, first_dof: int, n: int):
    """Mass, damping, stiffness (n x n) and gravity for one car whose DOFs start at first_dof.

    DOF order: body z, body theta, bogie 1 z, theta, bogie 2 z, theta, wheels 1-4 (leading first).
    """
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    F = np.zeros(n)
    d = first_dof
    body_z, body_t = d, d + 1
    bogies = [(d + 2, d + 3), (d + 4, d + 5)]
    wheels = [d + 6, d + 7, d + 8, d + 9]
    g = GRAVITY_M_PER_S2
    M[body_z, body_z] = car.body_mass_kg
    M[body_t, body_t] = car.body_pitch_inertia_kg_m2
    F[body_z] = car.body_mass_kg * g
    half_b, half_w = car.bogie_spacing_m / 2, car.wheelbase_m / 2
    for ib, (bz, bt) in enumerate(bogies):
        M[bz, bz] = car.bogie_mass_kg
        M[bt, bt] = car.bogie_pitch_inertia_kg_m2
        F[bz] = car.bogie_mass_kg * g
        s_bogie = half_b if ib == 0 else -half_b
        inc = np.zeros(n)
        inc[body_z], inc[body_t], inc[bz] = 1.0, s_bogie, -1.0
        _spring(K, inc, car.secondary_stiffness_N_per_m)
        _spring(C, inc, car.secondary_damping_Ns_per_m)
        for iw, s_wheel in enumerate((half_w, -half_w)):
            wdof = wheels[2 * ib + iw]
            M[wdof, wdof] = car.wheel_mass_kg
            F[wdof] = car.wheel_mass_kg * g
            inc = np.zeros(n)
            inc[bz], inc[bt], inc[wdof] = 1.0, s_wheel, -1.0
            _spring(K, inc, car.primary_stiffness_N_per_m)
            _spring(C, inc, car.primary_damping_Ns_per_m)
    overhang = (car.length_m - car.bogie_spacing_m - car.wheelbase_m) / 2
    offsets = np.array(
        [0.0, car.wheelbase_m, car.bogie_spacing_m, car.bogie_spacing_m + car.wheelbase_m]
    )
    return M, C, K, F, np.array(wheels), offsets, overhang


def build_consist(cars: list[CarParameters], gap_m: float = 0.0) -> VehicleModel:
    """Cars one after another, leading car first, ``gap_m`` between their ends."""
    n = 10 * len(cars)
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    F = np.zeros(n)
    wheel_dof, offsets, C_H, radius = [], [], [], []
    front = 0.0  # position of the current car's front end, measured backwards
    first_overhang = last_overhang = 0.0
    for i, car in enumerate(cars):
        Mi, Ci, Ki, Fi, wd, off, overhang = car_matrices(car, 10 * i, n)
        M += Mi
        C += Ci
        K += Ki
        F += Fi
        if i == 0:
            first_overhang = overhang
        last_overhang = overhang
        wheel_dof.extend(wd)
        offsets.extend(front + overhang + off)
        C_H.extend([car.hertz_constant_N_per_m1_5] * 4)
        radius.extend([car.wheel_radius_m] * 4)
        front += car.length_m + gap_m
    offsets = np.array(offsets) - first_overhang
    return VehicleModel(
        kind="car",
        mass=M,
        damping=C,
        stiffness=K,
        force_N=F,
        wheel_dof=np.array(wheel_dof),
        wheel_offset_m=offsets,
        hertz_constant=np.array(C_H),
        wheel_radius_m=np.array(radius),
        prescribed_load_N=np.zeros(len(offsets)),
        body_dofs=np.arange(0, n, 10),
        body_pitch_dofs=np.arange(1, n, 10),
        bogie_dofs=np.sort(np.concatenate([np.arange(2, n, 10), np.arange(4, n, 10)])),
        front_overhang_m=max(first_overhang, 0.0),
        rear_overhang_m=max(last_overhang, 0.0),
    )


def build_moving_load(loads_N: list[float], offsets_m: list[float]) -> VehicleModel:
    """Constant forces travelling along the rail; no vehicle DOFs."""
    w = len(loads_N)
    return VehicleModel(
        kind="moving_load",
        mass=np.zeros((0, 0)),
        damping=np.zeros((0, 0)),
        stiffness=np.zeros((0, 0)),
        force_N=np.zeros(0),
        wheel_dof=-np.ones(w, dtype=int),
        wheel_offset_m=np.asarray(offsets_m, dtype=float),
        hertz_constant=np.zeros(w),
        wheel_radius_m=np.full(w, np.nan),
        prescribed_load_N=np.asarray(loads_N, dtype=float),
    )


def build_single_wheel(
    mass_kg: float, static_load_N: float, hertz_constant_N_per_m1_5: float, wheel_radius_m: float
) -> VehicleModel:
    """An unsprung wheel mass pressed on the rail by its weight plus a constant sprung load."""
    return VehicleModel(
        kind="single_wheel",
        mass=np.array([[mass_kg]]),
        damping=np.zeros((1, 1)),
        stiffness=np.zeros((1, 1)),
        force_N=np.array([static_load_N]),
        wheel_dof=np.array([0]),
        wheel_offset_m=np.zeros(1),
        hertz_constant=np.array([hertz_constant_N_per_m1_5]),
        wheel_radius_m=np.array([wheel_radius_m]),
        prescribed_load_N=np.zeros(1),
    )
