"""Track parameter derivations: Rayleigh damping (corrected eq. 11), ballast geometry
(eq. 17-18), subgrade from K30 (corrected eq. 21), and the mesh."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trackvib.solver.beam import rayleigh_coefficients
from trackvib.solver.presets import track_preset
from trackvib.solver.resolve import ErrorList, track_properties
from trackvib.solver.track import Region, assemble_track, rail_nodes, sleeper_positions


@pytest.mark.parametrize(("zeta", "f1", "f2"), [(0.02, 50.0, 1500.0), (0.05, 10.0, 300.0)])
def test_rayleigh_damping_reaches_the_ratio_at_both_frequencies(zeta, f1, f2):
    alpha, beta = rayleigh_coefficients(zeta, f1, f2)
    for f in (f1, f2):
        w = 2 * math.pi * f
        assert alpha / (2 * w) + beta * w / 2 == pytest.approx(zeta, rel=1e-12)
    w_mid = 2 * math.pi * math.sqrt(f1 * f2)
    assert alpha / (2 * w_mid) + beta * w_mid / 2 < zeta  # lower in between


def test_ballast_and_subgrade_from_geometry():
    """Seed eq. 17 (mass), 18 (stiffness) and corrected eq. 21 (subgrade from K30)."""
    d = track_preset("seed-ballasted")
    rho, E_b, K30 = 1900.0, 1.1e8, 9e7
    d["ballast"].update(
        {
            "mass_kg": None,
            "stiffness_N_per_m": None,
            "density_kg_per_m3": rho,
            "elastic_modulus_Pa": E_b,
        }
    )
    d["subgrade"].update({"stiffness_N_per_m": None, "modulus_Pa_per_m": K30})
    p = track_properties(d, [], ErrorList())
    h, a = 0.45, math.radians(35.0)
    le, lb = 0.95, 0.30
    t = math.tan(a)
    mass = rho * h * (le * lb + (le + lb) * h * t + 4 / 3 * h * h * t * t)
    k_b = 2 * (le - lb) * t * E_b / math.log((le / lb) * (lb + 2 * h * t) / (le + 2 * h * t))
    k_f = K30 * (lb + 2 * h * t) * (le + 2 * h * t)
    assert p.ballast_mass_kg == pytest.approx(mass, rel=1e-12)
    assert p.ballast_stiffness_N_per_m == pytest.approx(k_b, rel=1e-12)
    assert p.subgrade_stiffness_N_per_m == pytest.approx(k_f, rel=1e-12)
    assert p.subgrade_area_m2 == pytest.approx((lb + 2 * h * t) * (le + 2 * h * t))


def test_mesh_places_sleepers_and_elements():
    p = track_properties(track_preset("zhai-2004"), [], ErrorList())
    regions = [Region(0.0, 120.0, p)]
    x = sleeper_positions(120.0, regions)
    assert x.size == 200
    assert np.allclose(np.diff(x), 0.6) and x[0] == pytest.approx(0.3)
    nodes, sleeper_node = rail_nodes(120.0, x, regions)
    assert np.allclose(nodes[sleeper_node], x)
    assert np.allclose(np.diff(nodes), 0.15)  # 4 elements per bay, half bays at the ends
    track = assemble_track(120.0, regions)
    assert track.n_dofs == 2 * nodes.size + 2 * x.size


def test_section_with_other_spacing_moves_its_sleepers():
    base = track_properties(track_preset("zhai-2004"), [], ErrorList())
    d = track_preset("zhai-2004")
    d["sleeper"]["spacing_m"] = 0.5
    wide = track_properties(d, [], ErrorList())
    x = sleeper_positions(60.0, [Region(0.0, 60.0, base), Region(30.0, 60.0, wide)])
    gaps = np.diff(x)
    assert np.allclose(gaps[x[:-1] < 29.9], 0.6)
    assert np.allclose(gaps[x[:-1] > 30.0], 0.5)
