"""The scenario: what to simulate. A public JSON contract, validated with pydantic v2.

Every length is in metres, every mass in kg, every force in N unless the name says otherwise
(``speed_kmh``, ``loads_kN``, ``depth_mm``). Vertical displacement is positive downward.
Track parameters are per rail seat (one rail, half a sleeper); vehicle parameters per rail.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)

from .defects import KINDS as DEFECT_KINDS
from .defects import (
    Corrugation,
    Defect,
    RailDip,
    SoftSpot,
    StiffnessTransition,
    VoidedSleeper,
    WheelFlat,
)
from .errors import ScenarioError
from .fields import BeamTheory, Finite, NonNegative, Positive, Strict, TreadProfile
from .irregularity import SPECTRA
from .presets import TRACK_PRESETS, VEHICLE_PRESETS

# The defect models live in solver/defects/ (one module per type); re-exported here.
__all__ = [
    "Corrugation",
    "Defect",
    "RailDip",
    "Scenario",
    "SoftSpot",
    "StiffnessTransition",
    "VoidedSleeper",
    "WheelFlat",
    "load_scenario",
    "parse_scenario",
    "scenario_to_dict",
]


# --------------------------------------------------------------------------- track parameters


class RailParameters(Strict):
    """Rail (per rail): beam section, material, discretisation and Rayleigh damping."""

    E_Pa: Positive | None = Field(None, description="Young's modulus, Pa")
    I_m4: Positive | None = Field(None, description="second moment of area, m^4")
    area_m2: Positive | None = Field(None, description="cross-section area, m^2")
    mass_kg_per_m: Positive | None = Field(None, description="mass per length, kg/m")
    shear_modulus_Pa: Positive | None = Field(None, description="shear modulus, Pa (Timoshenko)")
    shear_coefficient: Annotated[float, Field(gt=0, le=1)] | None = Field(
        None, description="Timoshenko shear coefficient, -"
    )
    beam: BeamTheory | None = None
    elements_per_bay: Annotated[int, Field(ge=1, le=32)] | None = Field(
        None, description="finite elements per sleeper bay"
    )
    damping_ratio: Annotated[float, Field(ge=0, lt=1)] | None = Field(
        None, description="Rayleigh damping ratio reached at both damping frequencies, -"
    )
    damping_frequencies_Hz: tuple[Positive, Positive] | None = Field(
        None, description="the two frequencies of the Rayleigh fit, Hz"
    )

    @field_validator("damping_frequencies_Hz")
    @classmethod
    def _distinct(cls, v):
        if v is not None and not v[0] < v[1]:
            raise ValueError("must be two increasing frequencies [f1, f2] with f1 < f2")
        return v


class PadParameters(Strict):
    """Rail pad between rail and sleeper (per rail seat)."""

    stiffness_N_per_m: Positive | None = None
    damping_Ns_per_m: NonNegative | None = None


class SleeperParameters(Strict):
    """Half sleeper (per rail seat), rigid mass."""

    mass_kg: Positive | None = None
    spacing_m: Annotated[float, Field(gt=0.2, le=2.0)] | None = None
    effective_length_m: Positive | None = Field(None, description="support length l_e, m")
    width_m: Positive | None = Field(None, description="width of the underside l_b, m")


class BallastParameters(Strict):
    """Ballast block under one rail seat (Zhai's five-parameter model).

    ``mass_kg`` and ``stiffness_N_per_m`` may be left null to derive them from the geometry
    (seed eq. 17-18) with ``density_kg_per_m3`` and ``elastic_modulus_Pa``.
    """

    mass_kg: NonNegative | None = None
    stiffness_N_per_m: Positive | None = None
    damping_Ns_per_m: NonNegative | None = None
    shear_stiffness_N_per_m: NonNegative | None = None
    shear_damping_Ns_per_m: NonNegative | None = None
    density_kg_per_m3: Positive | None = None
    depth_m: Positive | None = None
    stress_angle_deg: Annotated[float, Field(gt=0, lt=80)] | None = None
    elastic_modulus_Pa: Positive | None = None


class SubgradeParameters(Strict):
    """Subgrade under the ballast block. ``rigid``: ballast spring on rigid ground.

    ``stiffness_N_per_m`` may be null to derive it from ``modulus_Pa_per_m`` (K30, eq. 21).
    """

    stiffness_N_per_m: Positive | None = None
    damping_Ns_per_m: NonNegative | None = None
    modulus_Pa_per_m: Positive | None = None
    rigid: bool | None = None


class TrackOverrides(Strict):
    """Track parameters by name; any subset (used for section overrides)."""

    rail: RailParameters = RailParameters()
    pad: PadParameters = PadParameters()
    sleeper: SleeperParameters = SleeperParameters()
    ballast: BallastParameters = BallastParameters()
    subgrade: SubgradeParameters = SubgradeParameters()


class TrackSpec(TrackOverrides):
    """A track: a preset and/or explicit parameters (explicit ones win)."""

    preset: str | None = None

    @field_validator("preset")
    @classmethod
    def _known(cls, v):
        if v is not None and v not in TRACK_PRESETS:
            raise ValueError(f"unknown track preset {v!r}; known: {', '.join(TRACK_PRESETS)}")
        return v


def _track_spec(value: Any) -> Any:
    return {"preset": value} if isinstance(value, str) else value


# --------------------------------------------------------------------------- vehicles
class MassInertia(Strict):
    mass_kg: Positive | None = None
    pitch_inertia_kg_m2: Positive | None = None


class Wheelset(Strict):
    mass_kg: Positive | None = None


class Suspension(Strict):
    stiffness_N_per_m: Positive | None = None
    damping_Ns_per_m: NonNegative | None = None


class ContactSettings(Strict):
    """Hertz contact: an explicit constant, or Zhai's formula from the wheel radius."""

    wheel_radius_m: Annotated[float, Field(gt=0.1, lt=2.0)] | None = None
    hertz_constant_N_per_m1_5: Positive | None = Field(
        None, description="C_H in P = C_H d^1.5, N/m^1.5; default from Zhai's G(R)"
    )
    tread: TreadProfile | None = None


class CarSpec(ContactSettings):
    """One car per rail: body and two bogies (bounce + pitch), four wheels (bounce)."""

    type: Literal["car"] = "car"
    preset: str | None = None
    car_body: MassInertia = MassInertia()
    bogie: MassInertia = MassInertia()
    wheelset: Wheelset = Wheelset()
    primary: Suspension = Suspension()
    secondary: Suspension = Suspension()
    bogie_spacing_m: Positive | None = Field(None, description="distance between bogie centres")
    wheelbase_m: Positive | None = Field(None, description="distance between a bogie's axles")
    length_m: Positive | None = Field(None, description="car length over buffers")

    @field_validator("preset")
    @classmethod
    def _known(cls, v):
        if v is not None and v not in VEHICLE_PRESETS:
            raise ValueError(f"unknown vehicle preset {v!r}; known: {', '.join(VEHICLE_PRESETS)}")
        return v


class MovingLoadSpec(Strict):
    """Constant vertical forces moving with the vehicle speed (no masses)."""

    type: Literal["moving_load"]
    loads_kN: list[Positive] = Field(min_length=1, max_length=64)
    offsets_m: list[NonNegative] | None = Field(
        None, description="each load's distance behind the leading one; default 0, 0, ..."
    )

    @model_validator(mode="after")
    def _match(self):
        if self.offsets_m is not None:
            if len(self.offsets_m) != len(self.loads_kN):
                raise ValueError("offsets_m must have one entry per load in loads_kN")
            if self.offsets_m[0] != 0:
                raise ValueError(
                    "offsets_m[0] must be 0: offsets are measured from the leading load"
                )
        return self


class SingleWheelSpec(ContactSettings):
    """One wheel (unsprung mass) carrying a constant static load through the contact."""

    type: Literal["single_wheel"]
    mass_kg: Positive
    static_load_kN: Positive = Field(description="total static wheel load incl. the wheel's weight")


class ConsistSpec(Strict):
    """Cars one after another (leading car first), ``gap_m`` between their ends."""

    type: Literal["consist"]
    cars: list[Annotated[str | CarSpec, Field()]] = Field(min_length=1, max_length=20)
    gap_m: NonNegative = 0.0

    @field_validator("cars")
    @classmethod
    def _known_names(cls, cars):
        """A car given by name names a preset (checked here, at parsing, like a car's preset)."""
        for i, car in enumerate(cars):
            if isinstance(car, str) and car not in VEHICLE_PRESETS:
                known = ", ".join(VEHICLE_PRESETS)
                raise ValueError(f"car {i}: unknown vehicle preset {car!r}; known: {known}")
        return cars


def _vehicle_tag(value: Any) -> str:
    if isinstance(value, str):
        return "preset"
    if isinstance(value, dict):
        return value.get("type", "car") if "preset" not in value else "car"
    return getattr(value, "type", "car")


VehicleSpec = Annotated[
    Annotated[CarSpec, Tag("car")]
    | Annotated[MovingLoadSpec, Tag("moving_load")]
    | Annotated[SingleWheelSpec, Tag("single_wheel")]
    | Annotated[ConsistSpec, Tag("consist")],
    Discriminator(_vehicle_tag),
]


# --------------------------------------------------------------------------- excitation
# The names of solver/irregularity.py SPECTRA (the one list of spectra), in its order.
SpectrumName = Literal[tuple(SPECTRA)]  # type: ignore[valid-type]


class RandomIrregularity(Strict):
    """Random vertical profile sampled from a PSD; the same rail under every wheel."""

    spectrum: SpectrumName
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    min_wavelength_m: Positive | None = Field(None, description="default: the spectrum's band")
    max_wavelength_m: Positive | None = None
    scale: NonNegative = Field(1.0, description="multiplies the sampled profile")

    @model_validator(mode="after")
    def _band(self):
        lo, hi = self.min_wavelength_m, self.max_wavelength_m
        if lo is not None and hi is not None and not lo < hi:
            raise ValueError("min_wavelength_m must be smaller than max_wavelength_m")
        return self


class MeasuredIrregularity(Strict):
    """A recorded profile: CSV text of ``x_m,z_mm`` rows or a list of [x_m, z_mm] pairs."""

    profile_csv: str | None = Field(None, max_length=5_000_000)
    profile: list[tuple[Finite, Finite]] | None = Field(None, max_length=500_000)
    scale: Finite = Field(1.0, description="multiplies the measured profile")

    @model_validator(mode="after")
    def _one(self):
        if (self.profile_csv is None) == (self.profile is None):
            raise ValueError("give exactly one of profile_csv or profile")
        return self


def _irregularity_tag(value: Any) -> str:
    if isinstance(value, dict):
        return "random" if "spectrum" in value else "measured"
    return "random" if isinstance(value, RandomIrregularity) else "measured"


IrregularitySpec = Annotated[
    Annotated[RandomIrregularity, Tag("random")] | Annotated[MeasuredIrregularity, Tag("measured")],
    Discriminator(_irregularity_tag),
]


# --------------------------------------------------------------------------- support variation
# The seat springs a support variation may scale (the one list; study/variability.py and the
# study request read it): scenario name -> the per-sleeper array of assembly.SeatSupport.
SUPPORT_PARAMETERS = {
    "pad.stiffness_N_per_m": "pad_k",
    "ballast.stiffness_N_per_m": "ballast_k",
    "subgrade.stiffness_N_per_m": "subgrade_k",
}
SupportParameter = Literal[tuple(SUPPORT_PARAMETERS)]  # type: ignore[valid-type]


class SupportVariation(Strict):
    """A factor on one seat spring along the chainage (a random support field of a line
    study): each sleeper takes the factor of the sample nearest to its chainage."""

    parameter: SupportParameter = Field(description="the seat spring the factor multiplies")
    chainage_m: list[Finite] = Field(min_length=1, max_length=100_000)
    factor: list[Positive] = Field(
        min_length=1, max_length=100_000, description="multiplies the parameter there, -"
    )

    @model_validator(mode="after")
    def _pairs(self):
        if len(self.chainage_m) != len(self.factor):
            raise ValueError("chainage_m and factor need the same number of values")
        if any(b <= a for a, b in itertools.pairwise(self.chainage_m)):
            raise ValueError("chainage_m must be strictly increasing")
        return self


# --------------------------------------------------------------------------- scenario
class SectionSpec(Strict):
    """A stretch of track with its own id, label and parameter overrides.

    ``assess: false`` makes it a property-only stretch: its overrides apply, but it is not
    reported (not in the result's ``sections``, not in coverage) and does not drive the
    automatic track start, track length, start position or duration. A line study uses it for
    the line's sections inside a window's run-in and run-out margins."""

    id: str = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.:\-]+$")
    label: str = Field("", max_length=200)
    start_m: NonNegative
    end_m: Positive
    track: TrackOverrides = TrackOverrides()
    assess: bool = Field(
        True, description="false: the overrides apply but the section is not reported or assessed"
    )

    @model_validator(mode="after")
    def _order(self):
        if not self.end_m > self.start_m:
            raise ValueError("end_m must be greater than start_m")
        return self


class SolverSettings(Strict):
    """Numerical settings of the Newmark / Newton-Raphson integrator."""

    newmark_gamma: Annotated[float, Field(ge=0.5, le=1.0)] = 0.5
    newmark_beta: Annotated[float, Field(ge=0.25, le=0.5)] = 0.25
    newton_tolerance_m: Annotated[float, Field(gt=0, le=1e-6)] = 1e-11
    max_newton_iterations: Annotated[int, Field(ge=2, le=200)] = 60
    moving_window: Literal["auto", "off"] = Field(
        "auto",
        description="auto: on a long model integrate only the track near the vehicle (a "
        "window that moves with the train; the rest holds still until the train is near or "
        "after it has passed); off: always the whole track",
    )


class Scenario(Strict):
    """What to simulate: a vehicle running over (or starting on) a stretch of track."""

    vehicle: VehicleSpec
    track: Annotated[TrackSpec, Field()] = TrackSpec(preset="zhai-2004")
    track_length_m: Annotated[float, Field(ge=3.0, le=5000.0)] | None = Field(
        None,
        description="length of rail modelled; default: the sections plus the margins the ends "
        "need, or 120 m without sections",
    )
    track_start_m: Annotated[float, Field(ge=-1e7, le=1e7)] | None = Field(
        None,
        description="chainage of the left rail end, m; default 0 when track_length_m is given "
        "or there are no sections, else the first section's start minus the margins",
    )
    sections: list[SectionSpec] = Field(default_factory=list, max_length=500)
    speed_kmh: Annotated[float, Field(ge=0, le=500)] | None = None
    speed_profile: list[tuple[NonNegative, Annotated[float, Field(ge=0, le=500)]]] | None = Field(
        None, description="[[time_s, speed_kmh], ...], linear in between, held after the last"
    )
    duration_s: Annotated[float, Field(gt=0, le=120)] | None = Field(
        None,
        description="simulated time, s; may be omitted at a constant speed > 0: the run then "
        "lasts until the last wheel is past the last section (or near the track end)",
    )
    time_step_s: Annotated[float, Field(ge=1e-6, le=0.01)] | None = Field(
        None,
        description="Newmark time step, s; default the largest plain step that resolves "
        "the model and the defects, at most 2.5e-4 s",
    )
    start_position_m: Finite | None = Field(
        None, description="leading wheel position at t = 0; default leaves 10 m behind the last"
    )
    initial_state: Literal["static_equilibrium", "unloaded"] = "static_equilibrium"
    track_gravity: bool = True
    monitored_points_m: list[NonNegative] | None = Field(None, max_length=50)
    output_interval_s: Positive | None = None
    irregularity: IrregularitySpec | None = None
    defects: list[Defect] = Field(default_factory=list, max_length=200)
    support_variation: list[SupportVariation] = Field(
        default_factory=list,
        max_length=len(SUPPORT_PARAMETERS),
        description="per-sleeper factors on seat springs along the chainage (random fields)",
    )
    solver: SolverSettings = SolverSettings()

    @field_validator("track", mode="before")
    @classmethod
    def _track_name(cls, v):
        return _track_spec(v)

    @field_validator("vehicle", mode="before")
    @classmethod
    def _vehicle_name(cls, v):
        return {"preset": v} if isinstance(v, str) else v

    @field_validator("speed_profile")
    @classmethod
    def _profile(cls, v):
        if v is None:
            return v
        if len(v) < 1:
            raise ValueError("needs at least one [time_s, speed_kmh] point")
        times = [p[0] for p in v]
        if times[0] != 0:
            raise ValueError("the first point must be at time_s = 0")
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError("times must increase strictly")
        return v


# --------------------------------------------------------------------------- loading
def _loc(err: dict) -> list:
    return [
        p
        for p in err["loc"]
        if not (isinstance(p, str) and (p in _UNION_TAGS or p.startswith("function-")))
    ]


_UNION_TAGS = {
    "car",
    "moving_load",
    "single_wheel",
    "consist",
    "random",
    "measured",
    *(k.type for k in DEFECT_KINDS),
}


def parse_scenario(data: dict | str | Path | Scenario) -> Scenario:
    """Stage 1 of resolving (``stages``): parse a scenario (dict, JSON text or path) field by
    field; raise ScenarioError.

    Parsing only: presets are merged by ``merge.merge_presets``, and the checks that need the
    merged parameters or the resolved model (positions on the track, time step, wheels that
    exist) are ``resolve.resolve``'s; the public ``stages.check_scenario`` does all four."""
    if isinstance(data, Scenario):
        scenario = data
    else:
        if isinstance(data, Path) or (isinstance(data, str) and not data.lstrip().startswith("{")):
            try:
                data = Path(data).read_text()
            except OSError as exc:
                raise ScenarioError(
                    [{"loc": [], "msg": f"cannot read scenario file: {exc}"}]
                ) from exc
        if isinstance(data, str):
            try:
                data = json.loads(data)
            except json.JSONDecodeError as exc:
                raise ScenarioError([{"loc": [], "msg": f"not valid JSON: {exc}"}]) from exc
        if not isinstance(data, dict):
            raise ScenarioError([{"loc": [], "msg": "a scenario is a JSON object"}])
        try:
            scenario = Scenario.model_validate(data)
        except ValidationError as exc:
            raise ScenarioError(
                [
                    {"loc": _loc(e), "msg": e["msg"].removeprefix("Value error, ")}
                    for e in exc.errors()
                ]
            ) from None
    return scenario


# Parsing only (kept for the modules and tests that import it from here); the checking
load_scenario = parse_scenario  # the public name: parsing only (``resolve`` checks the rest)


def scenario_to_dict(scenario: Scenario) -> dict:
    """The normalised scenario as JSON-ready data."""
    return scenario.model_dump(mode="json", exclude_none=True)
