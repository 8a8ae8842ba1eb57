"""Stage 2 of resolving a scenario: presets merged (parse -> **merge presets** -> validate ->
resolve). From a parsed Scenario to plain dicts of parameters, each track level and each car
merged onto its preset; nothing is checked here (``resolve.validate`` checks the dicts)."""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass

from .presets import track_preset, vehicle_preset
from .scenario import CarSpec, ConsistSpec, Scenario, TrackOverrides, TrackSpec, VehicleSpec

# Values the solver derives when they are not given: (group, value, the input it is derived
# from) of seed eq. 17 (ballast mass), 18 (ballast stiffness) and 21 (subgrade from K30).
DERIVED_FROM: tuple[tuple[str, str, str], ...] = (
    ("ballast", "mass_kg", "density_kg_per_m3"),
    ("ballast", "stiffness_N_per_m", "elastic_modulus_Pa"),
    ("subgrade", "stiffness_N_per_m", "modulus_Pa_per_m"),
)


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _merge_track(base: dict, over: dict) -> dict:
    """Track overrides applied on a track dict. An input of a derivation given without the
    value it derives replaces that value from below (preset or base track): the explicit input
    takes effect (a density given on a preset that states a ballast mass derives the mass)."""
    out = _deep_merge(base, over)
    for group, value, source in DERIVED_FROM:
        given = over.get(group, {})
        if source in given and value not in given:
            out.get(group, {}).pop(value, None)
    return out


def preset_track_dict(spec: TrackSpec) -> dict:
    """A track spec merged onto its preset (if any) as a plain dict."""
    base = track_preset(spec.preset) if spec.preset else {}
    return _merge_track(base, _track_given(spec))


def merge_overrides(base: dict, overrides: TrackOverrides) -> dict:
    """Section overrides applied on a resolved track dict."""
    return _merge_track(base, overrides.model_dump(exclude_none=True))


def preset_vehicle_dict(spec: CarSpec) -> dict:
    """A car spec merged onto its preset (if any) as a plain dict."""
    base = vehicle_preset(spec.preset) if spec.preset else {}
    over = spec.model_dump(exclude_none=True, exclude_defaults=False)
    over.pop("preset", None)
    return _deep_merge(base, {k: v for k, v in over.items() if v not in ({}, None)})


def _track_given(spec: TrackSpec) -> dict:
    given = spec.model_dump(exclude_none=True)
    given.pop("preset", None)
    return given


@dataclass(frozen=True)
class TrackLevel:
    """One level of track parameters: ``merged`` (the whole track at that level) and
    ``given`` (the fields given at that level only, those a check of their effect names)."""

    merged: dict
    given: dict


@dataclass(frozen=True)
class MergedTrack:
    """A track and its sections' overrides merged: ``track`` on its preset, each of
    ``sections`` (in the order given) on ``track``. ``from_preset``: the track names one."""

    track: TrackLevel
    from_preset: bool
    sections: tuple[TrackLevel, ...]


@dataclass(frozen=True)
class Merged:
    """Stage 2's output: the scenario, its track merged and each car of a car or consist
    vehicle merged onto its preset (``cars`` is empty for a moving load or a single wheel)."""

    scenario: Scenario
    track: MergedTrack
    cars: tuple[dict, ...]


def merge_track(spec: TrackSpec, overrides: Sequence[TrackOverrides] = ()) -> MergedTrack:
    """A track spec merged onto its preset and each section's overrides onto the track."""
    base = preset_track_dict(spec)
    sections = tuple(
        TrackLevel(merge_overrides(base, over), over.model_dump(exclude_none=True))
        for over in overrides
    )
    return MergedTrack(TrackLevel(base, _track_given(spec)), spec.preset is not None, sections)


def merge_cars(spec: VehicleSpec) -> tuple[dict, ...]:
    """Each car of a car or consist vehicle merged onto its preset; () for other vehicles."""
    if isinstance(spec, CarSpec):
        return (preset_vehicle_dict(spec),)
    if isinstance(spec, ConsistSpec):
        return tuple(
            preset_vehicle_dict(CarSpec(preset=c) if isinstance(c, str) else c) for c in spec.cars
        )
    return ()


def merge_presets(s: Scenario) -> Merged:
    """Stage 2: the parsed scenario with its track, sections and cars merged onto presets."""
    return Merged(s, merge_track(s.track, [sec.track for sec in s.sections]), merge_cars(s.vehicle))
