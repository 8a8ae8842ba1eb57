"""Sourced parameter sets (see shared reference ``parameters.md``), per rail unless stated.

Every vehicle preset is one car on one rail line: masses and inertias are the share carried
by one rail, suspension springs are per wheel (primary) and per bogie side (secondary).
Track presets are per rail seat: one rail, half a sleeper, the ballast block under it.
"""

from __future__ import annotations

import copy

from .fields import PARAMETER_CHOICES

VEHICLE_PRESETS: dict[str, dict] = {
    "cc2600": {
        "description": (
            "CC 2600 locomotive (seed paper, Table 1) on one rail line, read as the paper's "
            "model: the full 18.8 t body on two bogies and four wheels, which gives a static "
            "wheel load of about 115 kN (paper: 110 kN). Assumptions: pitch inertias are "
            "M*L^2/12 of the 23.54 m body and of a 3.5 m bogie frame; wheel radius 0.5 m; "
            "springs per wheel (primary) and per bogie (secondary)."
        ),
        "source": "seed-paper.txt Table 1 (Lezin et al. 2012); inertias and radius assumed",
        "params": {
            "type": "car",
            "car_body": {"mass_kg": 18800.0, "pitch_inertia_kg_m2": 18800.0 * 23.54**2 / 12},
            "bogie": {"mass_kg": 3000.0, "pitch_inertia_kg_m2": 3000.0 * 3.5**2 / 12},
            "wheelset": {"mass_kg": 5500.0},
            "primary": {"stiffness_N_per_m": 0.86e6, "damping_Ns_per_m": 3.0e3},
            "secondary": {"stiffness_N_per_m": 12.0e6, "damping_Ns_per_m": 15.0e3},
            "bogie_spacing_m": 17.0,
            "wheelbase_m": 2.5,
            "length_m": 23.54,
            "wheel_radius_m": 0.5,
            "tread": "conical",
        },
    },
    "manchester-coach": {
        "description": (
            "Manchester benchmark passenger coach (Iwnicki 1998), per rail: half the body, "
            "bogie and wheelset masses and inertias, springs per axle box (primary) and per "
            "bogie side (secondary). Car length 24 m assumed (for consists and overhang)."
        ),
        "source": "Iwnicki (1998) Manchester benchmarks; length assumed",
        "params": {
            "type": "car",
            "car_body": {"mass_kg": 16000.0, "pitch_inertia_kg_m2": 0.985e6},
            "bogie": {"mass_kg": 1307.5, "pitch_inertia_kg_m2": 738.0},
            "wheelset": {"mass_kg": 906.5},
            "primary": {"stiffness_N_per_m": 1.2e6, "damping_Ns_per_m": 4.0e3},
            "secondary": {"stiffness_N_per_m": 430.0e3, "damping_Ns_per_m": 20.0e3},
            "bogie_spacing_m": 19.0,
            "wheelbase_m": 2.56,
            "length_m": 24.0,
            "wheel_radius_m": 0.46,
            "tread": "conical",
        },
    },
}

_RAIL_DAMPING = {"damping_ratio": 0.02, "damping_frequencies_Hz": (50.0, 1500.0)}

TRACK_PRESETS: dict[str, dict] = {
    "seed-ballasted": {
        "description": (
            "The seed paper's ballasted track (Table 2), per rail seat. Rail shear modulus "
            "81 GPa and shear coefficient 0.34 assumed (not in the table). Subgrade stiffness "
            "is the table's 7.68e7 N/m; eq. 21 with K30 = 9e7 Pa/m would give 1.32e8 N/m."
        ),
        "source": "seed-paper.txt Table 2 (Lezin et al. 2012; De Man 2000)",
        "params": {
            "rail": {
                "E_Pa": 210e9,
                "I_m4": 2127e-8,
                "area_m2": 69.34e-4,
                "mass_kg_per_m": 54.0,
                "shear_modulus_Pa": 81e9,
                "shear_coefficient": 0.34,
                "beam": "euler-bernoulli",
                "elements_per_bay": 4,
                **_RAIL_DAMPING,
            },
            "pad": {"stiffness_N_per_m": 1.192e9, "damping_Ns_per_m": 29.28e3},
            "sleeper": {
                "mass_kg": 125.5,
                "spacing_m": 0.60,
                "effective_length_m": 0.95,
                "width_m": 0.30,
            },
            "ballast": {
                "mass_kg": 700.0,
                "stiffness_N_per_m": 2.4e8,
                "damping_Ns_per_m": 58.8e3,
                "shear_stiffness_N_per_m": 7.2e7,
                "shear_damping_Ns_per_m": 17.64e3,
                "depth_m": 0.45,
                "stress_angle_deg": 35.0,
            },
            "subgrade": {
                "stiffness_N_per_m": 7.68e7,
                "damping_Ns_per_m": 64.6e3,
                "modulus_Pa_per_m": 9e7,
            },
        },
    },
    "zhai-2004": {
        "description": (
            "Zhai, Wang and Lin (2004), J. Sound Vib. 270, per rail seat (CHN60 rail). Rail "
            "area 77.45 cm^2, shear modulus 79 GPa, shear coefficient 0.4, sleeper effective "
            "length 0.95 m and width 0.275 m, ballast depth 0.45 m and stress angle 35 deg are "
            "assumed; the ballast shear figures are recalled, not checked against the source."
        ),
        "source": "Zhai, Wang & Lin (2004) J. Sound Vib. 270; shear figures recalled",
        "params": {
            "rail": {
                "E_Pa": 2.059e11,
                "I_m4": 3.217e-5,
                "area_m2": 77.45e-4,
                "mass_kg_per_m": 60.64,
                "shear_modulus_Pa": 79e9,
                "shear_coefficient": 0.4,
                "beam": "euler-bernoulli",
                "elements_per_bay": 4,
                **_RAIL_DAMPING,
            },
            "pad": {"stiffness_N_per_m": 6.5e7, "damping_Ns_per_m": 7.5e4},
            "sleeper": {
                "mass_kg": 125.5,
                "spacing_m": 0.60,
                "effective_length_m": 0.95,
                "width_m": 0.275,
            },
            "ballast": {
                "mass_kg": 531.4,
                "stiffness_N_per_m": 1.3775e8,
                "damping_Ns_per_m": 5.88e4,
                "shear_stiffness_N_per_m": 7.84e7,
                "shear_damping_Ns_per_m": 8.0e4,
                "depth_m": 0.45,
                "stress_angle_deg": 35.0,
            },
            "subgrade": {"stiffness_N_per_m": 7.75e7, "damping_Ns_per_m": 3.115e4},
        },
    },
    "uic60-b90": {
        "description": (
            "UIC60 rail on B90 concrete sleepers (railFE defaults), per rail seat: a two-layer "
            "support, pad and sleeper on one ballast spring to rigid ground (no ballast mass, "
            "no shear coupling). Sleeper effective length 0.95 m and width 0.26 m assumed for "
            "the ballast pressure."
        ),
        "source": "railFE default track (UIC60, B90)",
        "params": {
            "rail": {
                "E_Pa": 210e9,
                "I_m4": 3055e-8,
                "area_m2": 76.9e-4,
                "mass_kg_per_m": 60.2,
                "shear_modulus_Pa": 77e9,
                "shear_coefficient": 0.38,
                "beam": "timoshenko",
                "elements_per_bay": 4,
                **_RAIL_DAMPING,
            },
            "pad": {"stiffness_N_per_m": 2.0e8, "damping_Ns_per_m": 28e3},
            "sleeper": {
                "mass_kg": 177.5,
                "spacing_m": 0.60,
                "effective_length_m": 0.95,
                "width_m": 0.26,
            },
            "ballast": {
                "mass_kg": 0.0,
                "stiffness_N_per_m": 4.0e7,
                "damping_Ns_per_m": 47e3,
                "shear_stiffness_N_per_m": 0.0,
                "shear_damping_Ns_per_m": 0.0,
                "depth_m": 0.30,
                "stress_angle_deg": 35.0,
            },
            "subgrade": {"rigid": True},
        },
    },
}


def vehicle_preset(name: str) -> dict:
    """A deep copy of a vehicle preset's parameters."""
    return copy.deepcopy(VEHICLE_PRESETS[name]["params"])


def track_preset(name: str) -> dict:
    """A deep copy of a track preset's parameters."""
    params = copy.deepcopy(TRACK_PRESETS[name]["params"])
    params["rail"]["damping_frequencies_Hz"] = list(params["rail"]["damping_frequencies_Hz"])
    return params


def list_presets() -> dict:
    """Every preset with its description, source and parameters (JSON-ready)."""

    def entry(preset: dict, params: dict) -> dict:
        return {
            "description": preset["description"],
            "source": preset["source"],
            "parameters": params,
        }

    return {
        "vehicles": {n: entry(p, vehicle_preset(n)) for n, p in VEHICLE_PRESETS.items()},
        "tracks": {n: entry(p, track_preset(n)) for n, p in TRACK_PRESETS.items()},
        # the parameters that take a name, and their names
        "choices": {k: list(v) for k, v in PARAMETER_CHOICES.items()},
    }


GRAVITY_M_PER_S2 = 9.81
