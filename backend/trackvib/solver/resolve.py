"""Stages 3 and 4 of resolving a scenario (parse -> merge presets -> **validate** ->
**resolve**), each a function of the previous stage's output:

- ``validate(Merged) -> Validated``: the merged track, sections and cars complete and checked
  (track properties derived, fields without effect refused, sections sorted, vehicle built);
- ``resolve_model(Validated) -> Resolved``: the run placed (time step, the model's origin and
  length, start, duration, sections on the track) and the irregularity and defects checked.

``resolve(Scenario)`` is both after ``merge.merge_presets``. Errors name the field and reason."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from pydantic import ValidationError

from . import defects as defect_registry
from . import irregularity as irr
from .contact import hertz_constant, linearised_stiffness
from .errors import ErrorList
from .merge import DERIVED_FROM, Merged, MergedTrack, TrackLevel, merge_presets, merge_track
from .scenario import (
    ConsistSpec,
    MeasuredIrregularity,
    MovingLoadSpec,
    Scenario,
    SectionSpec,
    SingleWheelSpec,
    TrackOverrides,
    TrackSpec,
    VehicleSpec,
)
from .track import Region, TrackProperties, sleeper_positions
from .vehicle import (
    CarParameters,
    VehicleModel,
    build_consist,
    build_moving_load,
    build_single_wheel,
)

# Rail beyond the extreme wheel positions: ~12 decay lengths 1/beta of the static deflection on
# the preset tracks (README "How long a track"); also the default rail behind the last wheel.
END_MARGIN_M = 10.0
# Chosen (assumed): the default start puts the leading wheel this far before the first section
# when the track length is left to the solver, so the start-up transient is over before a wheel
# enters a section.
RUN_IN_M = 10.0
# Chosen (assumed): an automatic duration ends with the last wheel this far beyond the end of the
# last section, ~6 decay lengths: its deflection bowl (and the uplift behind it) has died out at
# the section end, so the section's envelopes are complete.
RUN_OUT_M = 5.0
DEFAULT_TRACK_LENGTH_M = 120.0  # without sections and without track_length_m
MAX_STEPS = 1_000_000  # bounds the per-step contact tables (about 80 B per wheel and step)
STEPS_PER_PERIOD = 10
STEPS_PER_DEFECT = 20  # steps across the shortest dip, flat or corrugation wavelength
MAX_AUTO_TIME_STEP_S = 2.5e-4
MAX_DURATION_S = 120.0  # as the scenario's duration_s field allows


@dataclass(frozen=True)
class SectionInfo:
    id: str
    label: str
    start_m: float
    end_m: float


@dataclass(frozen=True)
class Resolved:
    """Everything the engine needs, in SI units. ``scenario`` has every default filled in."""

    scenario: Scenario
    vehicle: VehicleModel
    regions: tuple[Region, ...]  # base track first, then one region per section
    sections: tuple[SectionInfo, ...]
    start_position_m: float
    n_steps: int
    time_step_s: float
    output_every: int
    warnings: tuple[str, ...]
    # A measured irregularity's samples (x_m, z_m), parsed once here; None otherwise.
    measured_profile: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def track_start_m(self) -> float:
        """Chainage of the left rail end, m (the model's origin)."""
        return self.scenario.track_start_m

    @property
    def track_length_m(self) -> float:
        return self.scenario.track_length_m

    @property
    def duration_s(self) -> float:
        return self.n_steps * self.time_step_s

    def speed_m_per_s(self, t: np.ndarray) -> np.ndarray:
        s = self.scenario
        if s.speed_profile is None:
            return np.full_like(np.asarray(t, dtype=float), s.speed_kmh / 3.6)
        tp = np.array([p[0] for p in s.speed_profile])
        vp = np.array([p[1] for p in s.speed_profile]) / 3.6
        return np.interp(t, tp, vp)

    def leading_position_m(self, t: np.ndarray) -> np.ndarray:
        """Leading wheel position at times t (m), integrating the speed exactly per step."""
        t = np.asarray(t, dtype=float)
        v = self.speed_m_per_s(t)
        x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
        return self.start_position_m + x

    def step_times_s(self) -> np.ndarray:
        """Times of the n_steps + 1 time levels, s."""
        return np.linspace(0.0, self.n_steps * self.time_step_s, self.n_steps + 1)

    def wheel_positions_m(self) -> np.ndarray:
        """(n_steps + 1, wheels): every wheel's position at every time level, m."""
        x_lead = self.leading_position_m(self.step_times_s())
        return x_lead[:, None] - self.vehicle.wheel_offset_m[None, :]


@dataclass(frozen=True)
class Validated:
    """Stage 3's output: a scenario whose track, sections and vehicle are complete and checked.
    ``sections``: (index in the scenario, section) sorted by start_m; ``section_regions``: the
    track region of each section (in that order); ``warnings`` so far."""

    scenario: Scenario
    vehicle: VehicleModel
    base: TrackProperties
    sections: tuple[tuple[int, SectionSpec], ...]
    section_regions: tuple[Region, ...]
    warnings: tuple[str, ...]


# --------------------------------------------------------------------------- stage 3: validate

_TRACK_REQUIRED = {
    "rail": [
        "E_Pa",
        "I_m4",
        "mass_kg_per_m",
        "beam",
        "elements_per_bay",
        "damping_ratio",
        "damping_frequencies_Hz",
    ],
    "pad": ["stiffness_N_per_m", "damping_Ns_per_m"],
    "sleeper": ["mass_kg", "spacing_m", "effective_length_m", "width_m"],
    "ballast": ["damping_Ns_per_m", "depth_m", "stress_angle_deg"],
}


def _has_required_track_fields(d: dict, loc: list, errors: ErrorList) -> bool:
    """Whether the merged track dict gives every figure that has no derivation (each missing
    one is refused)."""
    n0 = len(errors.items)
    for group, names in _TRACK_REQUIRED.items():
        for name in names:
            if d.get(group, {}).get(name) is None:
                errors.add([*loc, group, name], "required (not given and no preset supplies it)")
    rail = d.get("rail", {})
    if rail.get("beam") == "timoshenko":
        for name in TIMOSHENKO_ONLY:
            if rail.get(name) is None:
                errors.add([*loc, "rail", name], "required for a Timoshenko beam")
    return len(errors.items) == n0


def _support(d: dict, loc: list, errors: ErrorList) -> tuple[float, float, float | None] | None:
    """(ballast mass kg, ballast stiffness N/m, subgrade stiffness N/m or None) of a merged
    track dict with its required fields, given or derived (eq. 17, 18, 21); None if refused."""
    sl, bal, sub = d["sleeper"], d["ballast"], d.get("subgrade", {})
    tan_a = math.tan(math.radians(bal["stress_angle_deg"]))
    h, le, lb = bal["depth_m"], sl["effective_length_m"], sl["width_m"]
    mass = bal.get("mass_kg")
    if mass is None:
        if bal.get("density_kg_per_m3") is None:
            errors.add([*loc, "ballast", "mass_kg"], "give mass_kg or density_kg_per_m3 (eq. 17)")
            return None
        mass = (
            bal["density_kg_per_m3"]
            * h
            * (le * lb + (le + lb) * h * tan_a + 4.0 / 3.0 * h * h * tan_a * tan_a)
        )
    kb = bal.get("stiffness_N_per_m")
    if kb is None:
        if bal.get("elastic_modulus_Pa") is None:
            errors.add(
                [*loc, "ballast", "stiffness_N_per_m"],
                "give stiffness_N_per_m or elastic_modulus_Pa (eq. 18)",
            )
            return None
        kb = (
            2
            * (le - lb)
            * tan_a
            * bal["elastic_modulus_Pa"]
            / math.log((le / lb) * (lb + 2 * h * tan_a) / (le + 2 * h * tan_a))
        )
    rigid = bool(sub.get("rigid"))
    ksg = sub.get("stiffness_N_per_m")
    if not rigid and ksg is None:
        if sub.get("modulus_Pa_per_m") is None:
            errors.add(
                [*loc, "subgrade", "stiffness_N_per_m"],
                "give stiffness_N_per_m, modulus_Pa_per_m (eq. 21) or rigid: true",
            )
            return None
        ksg = sub["modulus_Pa_per_m"] * (lb + 2 * h * tan_a) * (le + 2 * h * tan_a)
    if not rigid and mass <= 0:
        errors.add(
            [*loc, "ballast", "mass_kg"],
            "must be positive unless the subgrade is rigid (a massless block on springs)",
        )
        return None
    if not rigid and sub.get("damping_Ns_per_m") is None:
        errors.add([*loc, "subgrade", "damping_Ns_per_m"], "required")
        return None
    return mass, kb, ksg


def track_properties(d: dict, loc: list, errors: ErrorList) -> TrackProperties | None:
    """Complete TrackProperties from a merged track dict, deriving eq. 17, 18 and 21 values."""
    if not _has_required_track_fields(d, loc, errors):
        return None
    support = _support(d, loc, errors)
    if support is None:
        return None
    mass, kb, ksg = support
    rail, pad, sl = d["rail"], d["pad"], d["sleeper"]
    bal, sub = d["ballast"], d.get("subgrade", {})
    le, lb = sl["effective_length_m"], sl["width_m"]
    f1, f2 = rail["damping_frequencies_Hz"]
    return TrackProperties(
        E_Pa=rail["E_Pa"],
        I_m4=rail["I_m4"],
        area_m2=rail.get("area_m2") or 0.0,
        mass_kg_per_m=rail["mass_kg_per_m"],
        shear_modulus_Pa=rail.get("shear_modulus_Pa") or 0.0,
        shear_coefficient=rail.get("shear_coefficient") or 0.0,
        timoshenko=rail["beam"] == "timoshenko",
        elements_per_bay=rail["elements_per_bay"],
        damping_ratio=rail["damping_ratio"],
        damping_frequencies_Hz=(f1, f2),
        pad_stiffness_N_per_m=pad["stiffness_N_per_m"],
        pad_damping_Ns_per_m=pad["damping_Ns_per_m"],
        sleeper_mass_kg=sl["mass_kg"],
        sleeper_spacing_m=sl["spacing_m"],
        sleeper_effective_length_m=le,
        sleeper_width_m=lb,
        ballast_mass_kg=mass,
        ballast_stiffness_N_per_m=kb,
        ballast_damping_Ns_per_m=bal["damping_Ns_per_m"],
        ballast_shear_stiffness_N_per_m=bal.get("shear_stiffness_N_per_m") or 0.0,
        ballast_shear_damping_Ns_per_m=bal.get("shear_damping_Ns_per_m") or 0.0,
        ballast_depth_m=bal["depth_m"],
        ballast_stress_angle_deg=bal["stress_angle_deg"],
        subgrade_stiffness_N_per_m=ksg or 0.0,
        subgrade_damping_Ns_per_m=sub.get("damping_Ns_per_m") or 0.0,
        rigid_subgrade=bool(sub.get("rigid")),
    )


# Rail figures only a Timoshenko beam uses (shear stiffness k G A, rotary inertia m I / A).
TIMOSHENKO_ONLY = ("shear_modulus_Pa", "shear_coefficient", "area_m2")

# What a rigid subgrade leaves out: the ballast block is fixed (no mass, no shear coupling
# between blocks) and there is no subgrade spring or damper. A value other than 0 for one of
# these cannot take effect.
FIXED_BY_RIGID_SUBGRADE = (
    ("ballast", "mass_kg"),
    ("ballast", "density_kg_per_m3"),
    ("ballast", "shear_stiffness_N_per_m"),
    ("ballast", "shear_damping_Ns_per_m"),
    ("subgrade", "stiffness_N_per_m"),
    ("subgrade", "damping_Ns_per_m"),
    ("subgrade", "modulus_Pa_per_m"),
)

_EQUATION = {"density_kg_per_m3": "17", "elastic_modulus_Pa": "18", "modulus_Pa_per_m": "21"}


def fields_without_effect(merged: dict, given: dict, on_section: bool) -> list[tuple[list, str]]:
    """The fields of ``given`` (track parameters given at one level: a track or a section's
    overrides) that cannot take effect on the ``merged`` track: (path, why and the way out)."""
    out: list[tuple[list, str]] = []
    rail, g_rail = merged.get("rail", {}), given.get("rail", {})
    if rail.get("beam") != "timoshenko":
        for name in TIMOSHENKO_ONLY:
            if name in g_rail:
                out.append(
                    (
                        ["rail", name],
                        "has no effect on an Euler-Bernoulli rail (only a Timoshenko beam uses "
                        'it, for its shear stiffness and rotary inertia): set "rail": {"beam": '
                        '"timoshenko"} to use it, or leave it out',
                    )
                )
    if "damping_frequencies_Hz" in g_rail and rail.get("damping_ratio") == 0:
        out.append(
            (
                ["rail", "damping_frequencies_Hz"],
                'has no effect with "damping_ratio": 0 (no rail damping): give a damping_ratio '
                "above 0 to use it, or leave it out",
            )
        )
    flagged = set()
    if merged.get("subgrade", {}).get("rigid"):
        where = " on the track (it is the same on every section)" if on_section else ""
        for group, name in FIXED_BY_RIGID_SUBGRADE:
            if given.get(group, {}).get(name) not in (None, 0):
                flagged.add((group, name))
                out.append(
                    (
                        [group, name],
                        'has no effect: the subgrade is rigid ("subgrade": {"rigid": true}), so '
                        "the ballast spring stands on fixed ground (no ballast block mass, no "
                        "shear coupling between blocks, no subgrade spring or damper). To use "
                        f'it, set "subgrade": {{"rigid": false}}{where} with the subgrade\'s '
                        "stiffness_N_per_m and damping_Ns_per_m and a ballast mass_kg above 0",
                    )
                )
    for group, value, source in DERIVED_FROM:
        g = given.get(group, {})
        if source in g and value in g and (group, source) not in flagged:
            out.append(
                (
                    [group, source],
                    f"has no effect: {value} is given too and is used as it is ({source} only "
                    f"derives it, eq. {_EQUATION[source]}): give one of them",
                )
            )
    return out


def _report_without_effect(
    merged: dict, given: dict, loc: list, refuse: bool, errors: ErrorList, warnings: list
) -> None:
    """Refuse each given field that cannot take effect (``refuse``: an override of a preset or
    of the base track), else warn (a track given in full, e.g. a copy of a preset's figures)."""
    for path, why in fields_without_effect(merged, given, on_section=loc[0] == "sections"):
        if refuse:
            errors.add([*loc, *path], why)
        else:
            warnings.append(f"{'.'.join(str(p) for p in [*loc, *path])} {why}")


def base_track(track: MergedTrack, errors: ErrorList, warnings: list) -> TrackProperties | None:
    """The scenario's track properties; every given field that cannot take effect refused (on a
    preset) or warned about (a track given in full)."""
    level = track.track
    _report_without_effect(
        level.merged, level.given, ["track"], track.from_preset, errors, warnings
    )
    return track_properties(level.merged, ["track"], errors)


def section_track(
    level: TrackLevel,
    base: TrackProperties,
    loc: list,
    errors: ErrorList,
    warnings: list,
) -> TrackProperties | None:
    """A section's properties: its overrides on the track; an override that cannot take
    effect is refused, and so is a subgrade rigid on some sections only."""
    _report_without_effect(level.merged, level.given, loc, True, errors, warnings)
    props = track_properties(level.merged, loc, errors)
    if props is not None and props.rigid_subgrade != base.rigid_subgrade:
        errors.add(
            [*loc, "subgrade", "rigid"],
            "a rigid subgrade must be the same on every section: set it on the track",
        )
    return props


def check_track(track, section_tracks=()) -> tuple[str, ...]:
    """Check a track (a preset name or a TrackSpec dict) and its sections' overrides
    (TrackOverrides dicts) as a scenario's are checked: raise ScenarioError naming each field
    (loc ``["track", ...]`` or ``["sections", i, "track", ...]``); return the warnings."""
    errors, warnings = ErrorList(), []
    try:
        spec = TrackSpec.model_validate({"preset": track} if isinstance(track, str) else track)
    except ValidationError as exc:
        for e in exc.errors():
            errors.add(["track", *e["loc"]], e["msg"].removeprefix("Value error, "))
        errors.raise_if_any()
    overs = []
    for i, value in enumerate(section_tracks):
        try:
            overs.append(TrackOverrides.model_validate(value or {}))
        except ValidationError as exc:
            for e in exc.errors():
                errors.add(
                    ["sections", i, "track", *e["loc"]], e["msg"].removeprefix("Value error, ")
                )
    errors.raise_if_any()
    merged = merge_track(spec, overs)
    base = base_track(merged, errors, warnings)
    if base is not None:
        for i, level in enumerate(merged.sections):
            section_track(level, base, ["sections", i, "track"], errors, warnings)
    errors.raise_if_any()
    return tuple(warnings)


_CAR_REQUIRED = [
    ("car_body", "mass_kg"),
    ("car_body", "pitch_inertia_kg_m2"),
    ("bogie", "mass_kg"),
    ("bogie", "pitch_inertia_kg_m2"),
    ("wheelset", "mass_kg"),
    ("primary", "stiffness_N_per_m"),
    ("primary", "damping_Ns_per_m"),
    ("secondary", "stiffness_N_per_m"),
    ("secondary", "damping_Ns_per_m"),
    ("bogie_spacing_m",),
    ("wheelbase_m",),
]


def _contact_constant(d: dict, loc: list, errors: ErrorList) -> tuple[float, float]:
    radius = d.get("wheel_radius_m")
    if d.get("hertz_constant_N_per_m1_5") is not None:
        return float(d["hertz_constant_N_per_m1_5"]), float(radius or float("nan"))
    if radius is None:
        errors.add([*loc, "wheel_radius_m"], "required unless hertz_constant_N_per_m1_5 is given")
        return 0.0, float("nan")
    return hertz_constant(radius, d.get("tread") or "conical"), float(radius)


def car_parameters(d: dict, loc: list, errors: ErrorList) -> CarParameters | None:
    """A car's parameters from its merged dict (``merge.preset_vehicle_dict``), checked."""
    n0 = len(errors.items)
    for path in _CAR_REQUIRED:
        node = d
        for p in path:
            node = node.get(p) if isinstance(node, dict) else None
        if node is None:
            errors.add([*loc, *path], "required (not given and no preset supplies it)")
    C_H, radius = _contact_constant(d, loc, errors)
    if len(errors.items) > n0:
        return None
    length = d.get("length_m") or d["bogie_spacing_m"] + d["wheelbase_m"] + 2.0
    if length < d["bogie_spacing_m"] + d["wheelbase_m"]:
        errors.add([*loc, "length_m"], "shorter than bogie spacing plus wheelbase")
        return None
    if d["wheelbase_m"] >= d["bogie_spacing_m"]:
        errors.add([*loc, "wheelbase_m"], "must be smaller than bogie_spacing_m")
        return None
    return CarParameters(
        body_mass_kg=d["car_body"]["mass_kg"],
        body_pitch_inertia_kg_m2=d["car_body"]["pitch_inertia_kg_m2"],
        bogie_mass_kg=d["bogie"]["mass_kg"],
        bogie_pitch_inertia_kg_m2=d["bogie"]["pitch_inertia_kg_m2"],
        wheel_mass_kg=d["wheelset"]["mass_kg"],
        primary_stiffness_N_per_m=d["primary"]["stiffness_N_per_m"],
        primary_damping_Ns_per_m=d["primary"]["damping_Ns_per_m"],
        secondary_stiffness_N_per_m=d["secondary"]["stiffness_N_per_m"],
        secondary_damping_Ns_per_m=d["secondary"]["damping_Ns_per_m"],
        bogie_spacing_m=d["bogie_spacing_m"],
        wheelbase_m=d["wheelbase_m"],
        length_m=length,
        hertz_constant_N_per_m1_5=C_H,
        wheel_radius_m=radius,
    )


def vehicle_model(
    spec: VehicleSpec, cars: tuple[dict, ...], errors: ErrorList
) -> VehicleModel | None:
    """The vehicle model of a vehicle spec; ``cars``: its cars merged onto their presets
    (``merge.merge_cars``), used for a car or a consist."""
    loc = ["vehicle"]
    if isinstance(spec, MovingLoadSpec):
        offsets = spec.offsets_m or [0.0] * len(spec.loads_kN)
        if any(b < a for a, b in itertools.pairwise(offsets)):
            errors.add([*loc, "offsets_m"], "must not decrease (leading load first)")
            return None
        return build_moving_load([1e3 * p for p in spec.loads_kN], offsets)
    if isinstance(spec, SingleWheelSpec):
        C_H, radius = _contact_constant(spec.model_dump(), loc, errors)
        if spec.static_load_kN * 1e3 < spec.mass_kg * 9.81:
            errors.add(
                [*loc, "static_load_kN"], "must be at least the wheel's own weight (mass_kg * g)"
            )
        if errors.items:
            return None
        return build_single_wheel(spec.mass_kg, spec.static_load_kN * 1e3, C_H, radius)
    if isinstance(spec, ConsistSpec):
        params = [car_parameters(d, [*loc, "cars", i], errors) for i, d in enumerate(cars)]
        if any(c is None for c in params):
            return None
        return build_consist(params, spec.gap_m)
    if cars:  # a car
        car = car_parameters(cars[0], loc, errors)
        return None if car is None else build_consist([car])
    raise AssertionError(f"unhandled vehicle spec {type(spec)}")


def _sections_and_regions(
    s: Scenario, track: MergedTrack, base, errors: ErrorList, warnings: list
) -> tuple[list[tuple[int, SectionSpec]], list[Region]]:
    """Sections sorted by chainage with their own track regions (no bounds checks yet)."""
    sections, regions = [], []
    seen = set()
    for idx, sec in sorted(enumerate(s.sections), key=lambda p: p[1].start_m):
        loc = ["sections", idx]
        if sec.assess:  # ids name reported sections; property-only pieces may share one
            if sec.id in seen:
                errors.add([*loc, "id"], f"duplicate section id {sec.id!r}")
            seen.add(sec.id)
        if sections and sec.start_m < sections[-1][1].end_m - 1e-9:
            errors.add(
                [*loc, "start_m"],
                f"overlaps section {sections[-1][1].id!r} (ends at {sections[-1][1].end_m} m)",
            )
        sections.append((idx, sec))
        if base:
            level = track.sections[idx]
            props = section_track(level, base, [*loc, "track"], errors, warnings)
            if props is not None:
                regions.append(Region(sec.start_m, sec.end_m, props))
    return sections, regions


def _check_speed(s: Scenario, errors: ErrorList) -> None:
    """One of speed_kmh or speed_profile (raise at once), and a duration where one is needed."""
    if (s.speed_kmh is None) == (s.speed_profile is None):
        errors.add(["speed_kmh"], "give exactly one of speed_kmh or speed_profile")
        errors.raise_if_any()
    constant_speed = s.speed_profile is None and s.speed_kmh > 0
    if s.duration_s is None and not constant_speed:
        errors.add(
            ["duration_s"],
            "required with a speed profile or at zero speed (it may be omitted only at a "
            "constant speed_kmh above 0, to run until the train has crossed every section)",
        )


def validate(m: Merged) -> Validated:
    """Stage 3: check the merged scenario's speed, track, sections and vehicle, and derive the
    track properties and the vehicle model; raise ScenarioError with every problem found."""
    s = m.scenario
    errors = ErrorList()
    _check_speed(s, errors)
    warnings: list[str] = []
    base = base_track(m.track, errors, warnings)
    sec_specs, sec_regions = _sections_and_regions(s, m.track, base, errors, warnings)
    vehicle = vehicle_model(s.vehicle, m.cars, errors)
    errors.raise_if_any()
    return Validated(s, vehicle, base, tuple(sec_specs), tuple(sec_regions), tuple(warnings))


# --------------------------------------------------------------------------- stage 4: resolve


def plain_floor(x: float) -> float:
    """The largest plain value (1, 2, 2.5 or 5 times a power of ten) not above x (> 0)."""
    k = math.floor(math.log10(x))
    for kk in (k + 1, k):  # k + 1 guards against log10 rounding just below a power of ten
        for m in (5.0, 2.5, 2.0, 1.0):
            v = m * 10.0**kk
            if v <= x * (1 + 1e-12):
                return float(f"{v:.6g}")
    return float(f"{10.0 ** (k - 1):.6g}")


@dataclass(frozen=True)
class StepLimit:
    """An upper bound on the time step, s, and why. ``hard``: a given step above it is
    rejected; otherwise (defects) it only warns, and bounds the automatic step."""

    limit_s: float
    reason: str
    hard: bool = True


def top_speed_m_per_s(s: Scenario) -> float:
    """The run's top speed, m/s."""
    return max(s.speed_kmh or 0.0, max(p[1] for p in s.speed_profile or [[0, 0]])) / 3.6


def time_step_limits(s: Scenario, vehicle: VehicleModel, regions) -> list[StepLimit]:
    """Every bound on the time step: 10 steps per period of the wheel on its linearised Hertz
    spring and of one rail bay on its pad, at most one rail element crossed per step, and 20
    steps across the shortest dip length, wheel-flat length or corrugation wavelength."""
    limits = []
    loads = vehicle.static_wheel_loads_N()
    if vehicle.kind != "moving_load":
        masses = np.diag(vehicle.mass)[vehicle.wheel_dof]
        T = min(
            2 * math.pi * math.sqrt(m / linearised_stiffness(max(P, 1.0), C_H))
            for m, C_H, P in zip(masses, vehicle.hertz_constant, loads, strict=True)
        )
        limits.append(
            StepLimit(
                T / STEPS_PER_PERIOD,
                f"the wheel on its Hertz contact spring vibrates at {1 / T:.0f} Hz "
                f"(period {T * 1e3:.3g} ms; {STEPS_PER_PERIOD} steps per period)",
            )
        )
    T = min(
        2
        * math.pi
        * math.sqrt(
            r.props.mass_kg_per_m * r.props.sleeper_spacing_m / r.props.pad_stiffness_N_per_m
        )
        for r in regions
    )
    limits.append(
        StepLimit(
            T / STEPS_PER_PERIOD,
            f"one bay of rail on its pad vibrates at {1 / T:.0f} Hz "
            f"(period {T * 1e3:.3g} ms; {STEPS_PER_PERIOD} steps per period)",
        )
    )
    v_max = top_speed_m_per_s(s)
    if v_max > 0:
        min_el = min(r.props.sleeper_spacing_m / r.props.elements_per_bay for r in regions)
        limits.append(
            StepLimit(
                min_el / v_max,
                f"the wheel must not cross more than one rail element ({min_el:.3f} m) per "
                f"step at {v_max * 3.6:.0f} km/h",
            )
        )
        lengths = []
        for d in s.defects:
            hook = defect_registry.kind_of(d).time_step_length
            if hook is not None:
                lengths.append(hook(d))
        if lengths:
            length, what = min(lengths)
            limits.append(
                StepLimit(
                    length / (STEPS_PER_DEFECT * v_max),
                    f"{STEPS_PER_DEFECT} steps across the shortest {what} ({length:g} m) "
                    f"at {v_max * 3.6:.0f} km/h",
                    hard=False,
                )
            )
    return limits


def _floor3(x: float) -> str:
    """x rounded down to 3 significant digits, as text (a limit must not be overstated)."""
    k = math.floor(math.log10(x)) - 2
    return f"{math.floor(x / 10.0**k * (1 + 1e-12)) * 10.0**k:.3g}"


def _choose_time_step(s: Scenario, limits: list[StepLimit], errors: ErrorList, warnings: list):
    """The given step, checked against the limits, or the largest plain step within them."""
    auto = plain_floor(min([MAX_AUTO_TIME_STEP_S, *(lim.limit_s for lim in limits)]))
    dt = s.time_step_s
    if dt is None:
        return auto
    hard = min(lim.limit_s for lim in limits if lim.hard)
    for lim in limits:
        if dt > lim.limit_s:
            if lim.hard:
                errors.add(
                    ["time_step_s"],
                    f"{dt:g} s cannot resolve the model: {lim.reason}. The largest acceptable "
                    f"value is {_floor3(hard)} s (or omit time_step_s: the solver then picks "
                    f"{auto:g} s)",
                )
            else:
                warnings.append(
                    f"time_step_s = {dt:g} s gives fewer than {lim.reason}; "
                    f"{_floor3(lim.limit_s)} s or less would resolve it"
                )
    return dt


def _travel_m(s: Scenario, duration_s: float) -> float:
    """Distance the leading wheel runs in duration_s, m (exact for piecewise-linear speed)."""
    if s.speed_profile is None:
        return s.speed_kmh / 3.6 * duration_s
    tp = np.array([p[0] for p in s.speed_profile])
    vp = np.array([p[1] for p in s.speed_profile]) / 3.6
    knots = np.array(sorted({0.0, duration_s, *[t for t in tp if t < duration_s]}))
    v = np.interp(knots, tp, vp)
    return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(knots)))


def implicit_section(
    x0: float, x1: float, start_m: float, extent_m: float, travel_m: float
) -> SectionInfo:
    """The one section of a scenario that names none: the stretch every wheel passes over
    (from the leading wheel's start to the last wheel's end), so that it can be assessed; the
    whole track when the run passes no stretch with every wheel (a vehicle standing still)."""
    lo, hi = max(start_m, x0), min(start_m - extent_m + travel_m, x1)
    if hi - lo > 1e-6:
        return SectionInfo("track", "stretch passed by every wheel", lo, hi)
    return SectionInfo("track", "whole track", x0, x1)


@dataclass(frozen=True)
class _Run:
    """Where and how long the run is: the model's origin ``x0`` and ``length_m``, the leading
    wheel's start ``start_m`` and ``travel_m`` (m), ``duration_s``, ``n_steps`` of
    ``time_step_s``."""

    x0: float
    length_m: float
    start_m: float
    duration_s: float
    travel_m: float
    n_steps: int
    time_step_s: float


def _origin(s: Scenario, lo: float | None, extent: float) -> tuple[float | None, float]:
    """The track length (None: to be chosen from the run) and the model's origin x0, m."""
    L = s.track_length_m
    if L is None and lo is None:
        L = DEFAULT_TRACK_LENGTH_M
    if s.track_start_m is not None:
        x0 = s.track_start_m
    elif L is not None:
        x0 = 0.0
    else:
        lead0 = s.start_position_m if s.start_position_m is not None else lo - RUN_IN_M
        x0 = float(math.floor(min(lo, lead0 - extent - END_MARGIN_M)))
    return L, x0


def _start_position(
    s: Scenario, x0: float, L: float | None, extent: float, travel: float | None, errors
) -> float:
    """The leading wheel's start, m: given, or END_MARGIN_M of rail behind the last wheel (less
    when the run fits on the given track only so)."""
    if s.start_position_m is not None:
        return s.start_position_m
    if L is None or travel is None:
        return x0 + extent + END_MARGIN_M
    margin = min(END_MARGIN_M, (L - extent - travel) / 2)
    if margin < 0:
        errors.add(
            ["duration_s"],
            f"the vehicle ({extent:.2f} m of wheels) travels "
            f"{travel:.2f} m and does not fit on the {L} m track",
        )
    return x0 + extent + margin


def _auto_duration(
    s: Scenario,
    x0: float,
    L: float | None,
    hi: float | None,
    start: float,
    extent: float,
    dt: float,
    errors: ErrorList,
) -> tuple[int, float, float]:
    """(n_steps, duration_s, travel_m) of a run at constant speed lasting until the last wheel
    is RUN_OUT_M past the last section (or the leading wheel END_MARGIN_M from the track end)."""
    v = s.speed_kmh / 3.6
    if hi is not None:
        goal = hi + RUN_OUT_M - (start - extent)  # the last wheel RUN_OUT_M past the end
        why = f"the last wheel passes {hi + RUN_OUT_M:g} m ({RUN_OUT_M:g} m past the last section)"
    else:
        goal = x0 + L - END_MARGIN_M - start  # the leading wheel END_MARGIN_M from the end
        why = f"the leading wheel is {END_MARGIN_M:g} m from the track end"
    if goal <= 0:
        errors.add(
            ["duration_s"],
            f"cannot be chosen: the run would stop as soon as it starts ({why}); give duration_s",
        )
        errors.raise_if_any()
    n_steps = math.ceil(goal / (v * dt) * (1 - 1e-12))
    duration = n_steps * dt
    travel = v * duration
    if duration > MAX_DURATION_S:
        errors.add(
            ["duration_s"],
            f"running until {why} takes {duration:.1f} s, more than the "
            f"{MAX_DURATION_S:g} s one run may last: give duration_s or fewer sections",
        )
    if L is not None and start + travel > x0 + L + 1e-9:
        errors.add(
            ["duration_s"],
            f"running until {why} takes the leading wheel to {start + travel:.2f} m, beyond "
            f"the track end ({x0 + L:g} m): give duration_s, a longer track_length_m, "
            "or omit track_length_m",
        )
    return n_steps, duration, travel


def _steps(s: Scenario, duration: float, dt: float) -> tuple[int, float]:
    """(n_steps, time_step_s) of a given duration: the automatic step shortened to divide it,
    or the given step adjusted to the nearest whole number of steps; a step that divides the
    duration (to 1e-9 of it) is kept as it is, to the last bit (``duration / n_steps`` may
    differ from it in the last bit: runs of other durations, such as a study's windows, then
    get the same step, and so the same effective matrices to share)."""
    if s.time_step_s is None:
        n_steps = max(1, math.ceil(duration / dt * (1 - 1e-9)))
    else:
        n_steps = max(1, round(duration / dt))
    if abs(n_steps * dt - duration) <= 1e-9 * duration:
        return n_steps, dt
    return n_steps, duration / n_steps


def _auto_length(hi: float | None, x0: float, end_of_run: float, errors: ErrorList) -> float:
    """The track length the sections and the run need (with END_MARGIN_M ahead), m."""
    end = max(hi, end_of_run + END_MARGIN_M)
    L = float(math.ceil(end - x0))
    if L > 5000.0:
        errors.add(
            ["track_length_m"],
            f"the sections, the run and the end margins need {L:g} m of track, more than "
            "the 5000 m one model may have",
        )
    return L


def _run(v: Validated, dt: float, errors: ErrorList) -> _Run:
    """The model's origin and extent, the start position and the duration. Only the assessed
    sections drive the automatic extent, start and duration."""
    s, extent = v.scenario, v.vehicle.wheel_extent_m
    lo = min((sec.start_m for _, sec in v.sections if sec.assess), default=None)
    hi = max((sec.end_m for _, sec in v.sections if sec.assess), default=None)
    L, x0 = _origin(s, lo, extent)
    duration = s.duration_s
    travel = None if duration is None else _travel_m(s, duration)
    start = _start_position(s, x0, L, extent, travel, errors)
    if duration is None:
        n_steps, duration, travel = _auto_duration(s, x0, L, hi, start, extent, dt, errors)
    else:
        n_steps, dt = _steps(s, duration, dt)
    if L is None:
        L = _auto_length(hi, x0, start + travel, errors)
    if n_steps > MAX_STEPS:
        errors.add(
            ["time_step_s"],
            f"{n_steps:,} time steps ({duration:g} s at {dt:g} s) is "
            f"more than the {MAX_STEPS:,} one run may take",
        )
    return _Run(x0, L, start, duration, travel, n_steps, dt)


def _place_sections(v: Validated, run: _Run, errors: ErrorList) -> list[SectionInfo]:
    """The assessed sections, each checked to lie on the track (or the implicit one)."""
    x0, L = run.x0, run.length_m
    x1 = x0 + L
    sections = []
    for idx, sec in v.sections:
        loc = ["sections", idx]
        if sec.start_m < x0 - 1e-9:
            errors.add([*loc, "start_m"], f"{sec.start_m} m is before the track start ({x0:g} m)")
        if sec.end_m > x1 + 1e-9:
            errors.add(
                [*loc, "end_m"],
                f"{sec.end_m} m is outside the track (it ends at {x1:g} m; track_length_m = "
                f"{L:g} m)",
            )
        if sec.assess:
            sections.append(SectionInfo(sec.id, sec.label, sec.start_m, min(sec.end_m, x1)))
    if not sections:
        extent = v.vehicle.wheel_extent_m
        sections = [implicit_section(x0, x1, run.start_m, extent, run.travel_m)]
    return sections


def _check_positions(s: Scenario, run: _Run, extent: float, errors: ErrorList) -> None:
    """The wheels, the given start and the monitored points on the track."""
    x0, L, start, travel = run.x0, run.length_m, run.start_m, run.travel_m
    x1 = x0 + L
    if extent > L:
        errors.add(
            ["vehicle"],
            f"the vehicle's wheels span {extent:.2f} m, longer than the "
            f"track (track_length_m = {L:g} m)",
        )
    if s.start_position_m is not None:
        if start - extent < x0 - 1e-9:
            errors.add(
                ["start_position_m"],
                f"puts the last wheel at {start - extent:.2f} m, "
                f"behind the start of the track (x = {x0:g} m)",
            )
        if start + travel > x1 + 1e-9 and s.duration_s is not None:
            errors.add(
                ["duration_s"],
                f"the leading wheel reaches {start + travel:.2f} m, beyond "
                f"the end of the track ({x1:g} m)",
            )
    for j, x in enumerate(s.monitored_points_m or []):
        if not x0 - 1e-9 <= x <= x1 + 1e-9:
            errors.add(
                ["monitored_points_m", j], f"{x} m is outside the track ({x0:g} to {x1:g} m)"
            )


def _filled_in(s: Scenario, run: _Run) -> Scenario:
    """The scenario with every automatic value filled in."""
    return s.model_copy(
        update={
            "track_start_m": run.x0,
            "track_length_m": run.length_m,
            "duration_s": run.duration_s,
            "time_step_s": run.time_step_s,
            "start_position_m": run.start_m,
            "monitored_points_m": list(s.monitored_points_m or [run.x0 + run.length_m / 2]),
        }
    )


def _check_excitation(full: Scenario, regions, vehicle: VehicleModel, errors: ErrorList):
    """The irregularity and the defects checked on the placed model; a measured profile's
    samples (x_m, z_m), else None."""
    measured = _check_irregularity(full, errors)
    if full.defects:
        x0, L = full.track_start_m, full.track_length_m
        n_sleepers = sleeper_positions(L, list(regions)).size
        ctx = defect_registry.TrackContext(x0, x0 + L, n_sleepers, vehicle)
        defect_registry.check_defects(full.defects, ctx, errors)
    return measured


def _check_irregularity(s: Scenario, errors: ErrorList):
    """A measured profile's samples (x_m, z_m), checked to cover the rail; None otherwise."""
    spec = s.irregularity
    if not isinstance(spec, MeasuredIrregularity):
        return None
    x0 = s.track_start_m
    x1 = x0 + s.track_length_m
    field = "profile_csv" if spec.profile_csv is not None else "profile"
    try:
        if spec.profile_csv is not None:
            xs, zs = irr.parse_profile_csv(spec.profile_csv)
        else:
            arr = np.asarray(spec.profile, dtype=float).reshape(-1, 2)
            xs, zs = arr[:, 0], arr[:, 1]
        irr.measured_profile(xs, zs, np.array([x0, x1]))
    except ValueError as exc:
        errors.add(["irregularity", field], str(exc))
        return None
    return xs, zs


def resolve_model(v: Validated) -> Resolved:
    """Stage 4: place the validated scenario's run (time step, the model's origin and length,
    start, duration, sections) and check what lies on the track; raise ScenarioError."""
    s, vehicle = v.scenario, v.vehicle
    extent = vehicle.wheel_extent_m
    errors, warnings = ErrorList(), list(v.warnings)
    # The time step (it depends on the speed, the vehicle and the track, not on the geometry).
    all_regions = [Region(-math.inf, math.inf, v.base), *v.section_regions]
    dt = _choose_time_step(s, time_step_limits(s, vehicle, all_regions), errors, warnings)
    run = _run(v, dt, errors)
    x0, x1 = run.x0, run.x0 + run.length_m
    sections = _place_sections(v, run, errors)
    regions = (Region(x0, x1, v.base), *v.section_regions)
    _check_positions(s, run, extent, errors)
    errors.raise_if_any()
    full = _filled_in(s, run)
    measured = _check_excitation(full, regions, vehicle, errors)
    errors.raise_if_any()
    near = END_MARGIN_M - 1e-6  # m; a margin of exactly END_MARGIN_M is enough
    if run.start_m - extent - x0 < near or x1 - (run.start_m + run.travel_m) < near:
        warnings.append(
            f"a wheel comes within {END_MARGIN_M:g} m of a track end: waves reflected "
            "by the end may affect the results there"
        )
    out_dt = s.output_interval_s or max(run.time_step_s, 5e-4)
    out_every = max(1, round(out_dt / run.time_step_s))
    return Resolved(
        full,
        vehicle,
        regions,
        tuple(sections),
        run.start_m,
        run.n_steps,
        run.time_step_s,
        out_every,
        tuple(warnings),
        measured,
    )


# --------------------------------------------------------------------------- all stages
def resolve(s: Scenario) -> Resolved:
    """Check a scenario in depth and resolve it into model inputs; raise ScenarioError:
    ``resolve_model(validate(merge_presets(s)))``.

    ``Resolved.scenario`` is the scenario with every automatic value filled in: the model's
    origin ``track_start_m`` and ``track_length_m``, ``duration_s``, ``time_step_s``,
    ``start_position_m`` and ``monitored_points_m``. Every position, in the scenario and in the
    model, is a chainage; the rail runs from ``track_start_m`` to ``track_start_m +
    track_length_m``.
    """
    return resolve_model(validate(merge_presets(s)))
