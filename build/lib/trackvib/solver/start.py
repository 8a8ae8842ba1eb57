"""The state at t = 0: static equilibrium of the vehicle on the deflected track (the loaded
start), or everything at rest with gravity switched on (the unloaded start)."""

from __future__ import annotations

import numpy as np

from .contact import static_compression
from .errors import SolverError
from .kernel import State
from .model import Model
from .statics import static_track


def loaded_at_start(model: Model, wheel_loads_N: np.ndarray) -> np.ndarray:
    """Track self-weight plus the given wheel loads as consistent nodal forces at t = 0, N."""
    f = model.track.gravity_N.copy()
    np.add.at(
        f, model.contact_dofs[0].ravel(), (model.contact_shape[0] * wheel_loads_N[:, None]).ravel()
    )
    return f


def initial_state(model: Model) -> State:
    """Static equilibrium (vehicle resting on the deflected track) or the unloaded start."""
    res, track, veh = model.res, model.track, model.res.vehicle
    offset0 = model.excitation.contact_offset_m[0]
    nT, nV, nW = track.n_dofs, veh.n_dofs, veh.n_wheels
    wheel_rows = np.flatnonzero(veh.wheel_dof >= 0)
    n_void = len(model.excitation.voids)
    st = State(
        np.zeros(nT),
        np.zeros(nT),
        np.zeros(nT),
        np.zeros(nV),
        np.zeros(nV),
        np.zeros(nV),
        np.zeros(nW),
        np.zeros(n_void),
        np.zeros(wheel_rows.size + n_void),
    )
    loads = model.static_wheel_loads_N
    if res.scenario.initial_state == "static_equilibrium":
        uT, fvoid = static_track(track, loaded_at_start(model, loads), factor=model.static_factor)
        st.uT[:] = uT
        st.fvoid[:] = fvoid
        st.P[:] = loads
        if nV:
            rail = np.einsum("wq,wq->w", model.contact_shape[0], uT[model.contact_dofs[0]])
            comp = np.array(
                [
                    static_compression(p, ch) if ch > 0 else 0.0
                    for p, ch in zip(loads, veh.hertz_constant, strict=True)
                ]
            )
            st.uV[:] = veh.static_state(rail + offset0 + comp)
            st.delta[: wheel_rows.size] = comp[wheel_rows]
            residual = veh.force_N - veh.stiffness @ st.uV
            residual[veh.wheel_dof[wheel_rows]] -= loads[wheel_rows]
            if np.abs(residual).max() > 1e-6 * max(1.0, loads.max()):
                raise SolverError("the vehicle has no statically determinate equilibrium", 0.0)
        if n_void:
            k = np.array([track.ballast_k[v.sleeper] for v in model.excitation.voids])
            st.delta[wheel_rows.size :] = fvoid / k
    else:
        # Unloaded: everything at rest, wheels just touching, gravity switched on at t = 0.
        import scipy.sparse.linalg as spla  # where used

        M = track.mass
        has_mass = np.flatnonzero(M.diagonal() > 0)
        Mf = M.tocsc()[has_mass][:, has_mass]
        f = loaded_at_start(model, veh.prescribed_load_N)
        st.aT[has_mass] = spla.spsolve(Mf.tocsc(), f[has_mass])
        st.P[:] = veh.prescribed_load_N
        if nV:
            st.uV[:] = veh.rest_state(offset0.copy())
            st.aV[:] = np.linalg.solve(veh.mass, veh.force_N - veh.stiffness @ st.uV)
    return st
