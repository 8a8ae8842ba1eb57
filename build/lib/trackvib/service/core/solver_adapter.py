"""The only place the service touches the solver (docs/architecture.md contract)."""

from __future__ import annotations

import copy
import logging
from typing import Any

log = logging.getLogger("trackvib.service")


class ScenarioInvalidError(Exception):
    """The scenario failed validation; ``errors`` is a list of {"loc", "msg"}."""

    def __init__(self, errors: list[dict[str, Any]]):
        super().__init__("invalid scenario")
        self.errors = errors


def solver():
    import trackvib.solver as s

    return s


def warm_up() -> None:
    """Run a tiny scenario so that the compiled kernels are loaded (or compiled) up front,
    not inside the first job's wall time."""
    from trackvib.solver.warmup import warm_up as solver_warm_up

    solver_warm_up()


def solver_available() -> bool:
    try:
        s = solver()
    except Exception:
        return False
    return all(hasattr(s, n) for n in ("simulate", "load_scenario", "estimate_cost"))


def validate(data: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return (normalised scenario as JSON, cost estimate) or raise ScenarioInvalidError."""
    s = solver()
    if not isinstance(data, dict):
        raise ScenarioInvalidError([{"loc": [], "msg": "a scenario must be a JSON object"}])
    try:
        # Parse, resolve once, and estimate the cost from that one Resolved (the worker
        # resolves again when it runs the job).
        from trackvib.solver.resolve import resolve

        scenario = s.parse_scenario(data)
        cost = s.estimate_cost(resolve(scenario))
    except s.ScenarioError as err:
        errors = list(getattr(err, "errors", None) or [{"loc": [], "msg": str(err)}])
        raise ScenarioInvalidError(errors) from err
    except ImportError:
        raise
    except Exception as err:  # the solver could not check this input: still the input's fault
        log.exception("scenario check raised %s", type(err).__name__)
        raise ScenarioInvalidError(
            [
                {
                    "loc": [],
                    "msg": f"scenario could not be checked: {type(err).__name__}: {err}",
                    "type": "scenario_check_failed",
                }
            ]
        ) from err
    to_dict = getattr(s, "scenario_to_dict", None)
    if to_dict is not None:
        normalised = to_dict(scenario)
    elif hasattr(scenario, "model_dump"):
        normalised = scenario.model_dump(mode="json", exclude_none=True)
    else:
        normalised = dict(data)
    return normalised, {
        "dofs": int(cost.dofs),
        "steps": int(cost.steps),
        "expected_seconds": float(cost.expected_seconds),
        "expected_peak_memory_MB": float(getattr(cost, "expected_peak_memory_MB", 0.0)),
        "result_size_MB": float(getattr(cost, "result_size_MB", 0.0)),
    }


def presets() -> dict[str, Any]:
    return solver().list_presets()


def defect_types() -> list[dict[str, Any]]:
    """The solver's defect types: ``{"type", "label", "description", "schema"}`` each."""
    from trackvib.solver.defects import describe

    return describe()


# ---- line studies (trackvib.study: the pure window planning and stitching) ---------------


def model_version() -> str:
    """The solver's version, recorded with each study (the report prints it)."""
    import trackvib

    return f"trackvib {trackvib.__version__}"


def spectrum_names() -> tuple[str, ...]:
    """The names of the irregularity spectra the solver knows (``irregularity.SPECTRA``)."""
    from trackvib.solver.irregularity import SPECTRA

    return tuple(SPECTRA)


def spectra() -> list[dict[str, Any]]:
    """The solver's irregularity spectra: ``{"name", "label", "family",
    "default_min_wavelength_m", "default_max_wavelength_m"}`` each, in the solver's order."""
    from trackvib.solver.irregularity import describe_spectra

    return describe_spectra()


def plan_study(
    track: Any,
    sections: list[dict[str, Any]],
    runs: list[tuple[Any, float]],
    from_m: float,
    to_m: float,
    window_m: float | None,
):
    """The windows of ``[from_m, to_m)`` with margins that suit every run (vehicle, speed);
    a WindowPlan. Raises ScenarioInvalidError naming ``["runs", i, ...]`` for a vehicle or
    speed the solver rejects."""
    s = solver()
    from trackvib import study

    margins = []
    for i, (vehicle, speed_kmh) in enumerate(runs):
        try:
            margins.append(study.margins_for(track, sections, vehicle, speed_kmh))
        except s.ScenarioError as err:
            raise ScenarioInvalidError(
                [
                    {"loc": ["runs", i, *list(e.get("loc") or [])], "msg": str(e.get("msg", ""))}
                    for e in (getattr(err, "errors", None) or [{"msg": str(err)}])
                ]
            ) from err
        except ValueError as err:
            raise ScenarioInvalidError([{"loc": ["runs", i], "msg": str(err)}]) from err
    try:
        return study.plan_windows(
            from_m,
            to_m,
            study.combined(margins),
            window_m,
            slowest_speed_kmh=min(speed for _, speed in runs),
        )
    except ValueError as err:
        raise ScenarioInvalidError([{"loc": ["window_m"], "msg": str(err)}]) from err


def study_windows(windows: list[dict[str, Any]]):
    """The stored windows of a study back as ``trackvib.study.Window`` objects."""
    from trackvib import study

    return [
        study.Window(
            index=int(w["index"]),
            from_m=float(w["from_m"]),
            to_m=float(w["to_m"]),
            model_from_m=float(w["model_from_m"]),
            model_to_m=float(w["model_to_m"]),
        )
        for w in windows
    ]


# A study shows each window's maxima and envelopes, which the solver takes at every step; the
# stored histories of a window are for a look only: 200 Hz (chosen, assumed) keeps the vehicle
# modes (below 20 Hz) and makes a window's stored result about ten times smaller.
WINDOW_OUTPUT_INTERVAL_S = 0.005


def support_variability() -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The seat springs a study's support variability may vary and its distributions
    (``study.variability``)."""
    from trackvib.study import variability

    return tuple(variability.SUPPORT_PARAMETERS), variability.DISTRIBUTIONS


# The grid a study's support field is drawn on along each window (the study planner's sleeper
# spacing, study.plan_windows; a sleeper of another spacing takes the nearest value), m
SUPPORT_FIELD_SPACING_M = 0.6


def sample_scenario(
    scenario: dict[str, Any], window, variability: dict[str, Any], seed: int
) -> dict[str, Any]:
    """A window's checked deterministic scenario as Monte Carlo sample ``seed`` draws it: the
    spectrum's seed replaced (``variability["irregularity"]`` not ``"none"``) and each support
    field drawn on the window's model stretch (``study.variability``). Raises
    ScenarioInvalidError when the solver refuses it."""
    from trackvib.study import variability as var

    out = copy.deepcopy(scenario)
    irregularity = out.get("irregularity")
    if (
        isinstance(irregularity, dict)
        and "spectrum" in irregularity
        and variability.get("irregularity") != "none"
    ):
        irregularity["seed"] = int(seed)
    specs = variability.get("support") or []
    if specs:
        out["support_variation"] = var.support_variation(
            specs, seed, window.model_from_m, window.model_to_m, SUPPORT_FIELD_SPACING_M
        )
    s = solver()
    try:
        s.parse_scenario(out)
    except s.ScenarioError as err:
        raise ScenarioInvalidError(list(getattr(err, "errors", None) or [])) from err
    return out


def sample_seed(study_seed: int, sample: int) -> int:
    """The seed of Monte Carlo sample ``sample`` (``study.variability.sample_seed``)."""
    from trackvib.study import variability as var

    return var.sample_seed(study_seed, sample)


def sample_statistics(
    values: list[float | None], limits: dict[str, float], direction: str
) -> dict[str, Any]:
    """Mean, std, p5, p50, p95, p99 and p_exceed per level (``study.variability.statistics``)."""
    from trackvib.study import variability as var

    return var.statistics(values, limits, direction)


def run_in_profiles() -> tuple[tuple[str, ...], str]:
    """What a study window meets beyond its recording: the names (``study.RUN_IN_PROFILES``)
    and the default."""
    from trackvib import study

    return study.RUN_IN_PROFILES, study.DEFAULT_RUN_IN_PROFILE


def run_in_profile_label(name: str) -> str:
    """The words for one run-in profile (``study.RUN_IN_PROFILE_LABELS``; the name if unknown)."""
    from trackvib import study

    return study.RUN_IN_PROFILE_LABELS.get(name, name)


def run_in_profile_choices() -> list[dict[str, Any]]:
    """The run-in profiles as a form offers them: ``[{"name", "label", "default"}]`` in the
    solver's order (``study.RUN_IN_PROFILES`` and ``RUN_IN_PROFILE_LABELS``)."""
    from trackvib import study

    return [
        {
            "name": n,
            "label": study.RUN_IN_PROFILE_LABELS[n],
            "default": n == study.DEFAULT_RUN_IN_PROFILE,
        }
        for n in study.RUN_IN_PROFILES
    ]


def study_unmeasured(
    windows, profile: tuple[Any, Any], run_in_profile: str
) -> tuple[dict[int, list[dict[str, float]]], list[dict[str, float]]]:
    """Where a study's windows model rail beyond the recording (chainage_m, level_mm): per
    window index, and merged over the study; ``{"start_m", "end_m"}`` each."""
    from trackvib import study

    rec = study.RecordedProfile(*profile, run_in_profile)

    def out(pieces) -> list[dict[str, float]]:
        return [{"start_m": float(a), "end_m": float(b)} for a, b in pieces]

    per_window = {w.index: out(rec.unmeasured(w.model_from_m, w.model_to_m)) for w in windows}
    return per_window, out(study.unmeasured_stretches(rec, windows))


def run_margins(track: Any, sections: list[dict[str, Any]], vehicle: Any, speed_kmh: float):
    """One run's own margins (``study.margins_for``), to build each of its windows with; the
    run was checked by ``plan_study``."""
    from trackvib import study

    return study.margins_for(track, sections, vehicle, speed_kmh)


def study_window_scenario(
    window,
    track: Any,
    sections: list[dict[str, Any]],
    vehicle: Any,
    speed_kmh: float,
    profile: tuple[Any, Any] | dict[str, Any] | None,
    run: int,
    run_in_profile: str | None = None,
    margins: Any = None,
) -> dict[str, Any]:
    """The scenario of one window x run. ``profile``: (chainage_m, level_mm) arrays of a
    recording (``run_in_profile``: what the margins meet beyond it, None: it must cover the
    model), a random-irregularity spec, or None. ``margins``: the run's ``run_margins``
    (computed here when None). Raises ScenarioInvalidError."""
    from trackvib import study

    irregularity = (
        study.RecordedProfile(*profile, run_in_profile) if isinstance(profile, tuple) else profile
    )
    try:
        return study.window_scenario(
            window,
            track=track,
            sections=sections,
            vehicle=vehicle,
            speed_kmh=speed_kmh,
            irregularity=irregularity,
            extra={"output_interval_s": WINDOW_OUTPUT_INTERVAL_S},
            margins=margins,
        )
    except ValueError as err:
        loc = ["recording_id"] if "record" in str(err).lower() else ["runs", run]
        raise ScenarioInvalidError([{"loc": loc, "msg": str(err)}]) from err


def stitch_study_run(
    windows, line_sections: list[dict[str, Any]], results: dict[int, dict[str, Any]]
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """One run's window results ({window index: result dict}) stitched: per line section
    values and the envelopes along the chainage. A window without a result leaves its
    sections not assessed."""
    from trackvib import study

    pieces = [(w, results[w.index]) for w in windows if w.index in results]
    return study.stitch_sections(line_sections, pieces), study.stitch_envelope(pieces)


def _pydantic_errors(err: Any) -> list[dict[str, Any]]:
    return [
        {"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")), "type": e.get("type", "")}
        for e in err.errors()
    ]


def validate_track(value: Any) -> Any:
    """A line's track (a preset name or a TrackSpec dict) checked by the solver's own
    ``TrackSpec``; returns it as given (a name stays a name, a dict is normalised, defaults
    left out). ScenarioInvalidError with loc inside the track on a bad one."""
    from pydantic import ValidationError

    from trackvib.solver.scenario import TrackSpec

    data = {"preset": value} if isinstance(value, str) else value
    if not isinstance(data, dict):
        raise ScenarioInvalidError([{"loc": [], "msg": "a preset name or an object"}])
    try:
        spec = TrackSpec.model_validate(data)
    except ValidationError as err:
        errors = _pydantic_errors(err)
        if isinstance(value, str):  # the name itself is the bad part
            errors = [{**e, "loc": []} for e in errors]
        raise ScenarioInvalidError(errors) from None
    return value if isinstance(value, str) else spec.model_dump(mode="json", exclude_none=True)


def sleeper_spacing_m(track: Any, overrides: dict[str, Any]) -> float | None:
    """The sleeper spacing (one sleeper bay), m, of a checked line track (a preset name or a
    TrackSpec dict) with a section's checked overrides; None when neither gives one."""
    from trackvib.solver.merge import merge_overrides
    from trackvib.solver.merge import preset_track_dict as merged
    from trackvib.solver.scenario import TrackOverrides, TrackSpec

    spec = TrackSpec.model_validate({"preset": track} if isinstance(track, str) else track)
    d = merge_overrides(merged(spec), TrackOverrides.model_validate(overrides))
    spacing = (d.get("sleeper") or {}).get("spacing_m")
    return float(spacing) if spacing is not None else None


def validate_track_overrides(value: Any) -> dict[str, Any]:
    """A section's track overrides checked by the solver's ``TrackOverrides``."""
    from pydantic import ValidationError

    from trackvib.solver.scenario import TrackOverrides

    try:
        spec = TrackOverrides.model_validate(value)
    except ValidationError as err:
        raise ScenarioInvalidError(_pydantic_errors(err)) from None
    return spec.model_dump(mode="json", exclude_none=True)


def check_line_track(track: Any, section_tracks: list[dict[str, Any]]) -> None:
    """A line's track and its sections' overrides checked together as a scenario's are (every
    override must take effect: none on a rigid subgrade's spring, say); ScenarioInvalidError
    with loc ``["track", ...]`` or ``["sections", i, "track", ...]``."""
    from trackvib.solver.errors import ScenarioError
    from trackvib.solver.resolve import check_track

    try:
        check_track(track, section_tracks)
    except ScenarioError as err:
        raise ScenarioInvalidError(err.errors) from None


# ---- calibration (trackvib.calibration: the track model fitted to a measurement) ----------


def calibration_choice(kind: str, parameters: list[str]) -> dict[str, Any]:
    """Which of ``parameters`` a measurement of ``kind`` can fit: ``{"fitted",
    "not_identified"}``; ScenarioInvalidError (loc ``["parameters"]``) when none can be."""
    from trackvib.calibration import choose

    try:
        c = choose(kind, list(parameters))
    except ValueError as err:
        raise ScenarioInvalidError([{"loc": ["parameters"], "msg": str(err)}]) from None
    return {"fitted": c.fitted, "not_identified": [dict(n) for n in c.not_identified]}


def calibration_edges(
    resolution: float | str, sections: list[dict[str, Any]], start_m: float, end_m: float
) -> list[float]:
    """The segment edges of a calibration, m: every ``resolution`` m from ``start_m``, or at
    the line's section boundaries (``"section"``)."""
    from trackvib.calibration import grid_edges, section_edges

    if resolution == "section":
        return section_edges(sections, start_m, end_m).tolist()
    return grid_edges(start_m, end_m, float(resolution)).tolist()


def check_calibration_track(
    track: Any, sections: list[dict[str, Any]], start_m: float, end_m: float, parameter: str
) -> None:
    """The line's track (as the solver runs it) has the spring ``parameter`` over the
    measured stretch (no rigid subgrade where its subgrade is fitted); ScenarioInvalidError
    (loc ``["parameters"]``) otherwise."""
    from trackvib.calibration import line_regions
    from trackvib.solver.errors import ScenarioError

    try:
        regions = line_regions(track, sections, start_m, end_m)
    except ScenarioError as err:
        raise ScenarioInvalidError(err.errors) from None
    if parameter != "subgrade.stiffness_N_per_m":
        return
    rigid = [
        r for r in regions if r.props.rigid_subgrade and r.start_m < end_m and r.end_m > start_m
    ]
    if rigid:
        raise ScenarioInvalidError(
            [
                {
                    "loc": ["parameters"],
                    "msg": f"the line's track has a rigid subgrade from {rigid[0].start_m:g} m: "
                    "there is no subgrade spring to fit (ask for ballast.stiffness_N_per_m)",
                }
            ]
        )


def calibration_speed_refusal(
    track: Any, sections: list[dict[str, Any]], start_m: float, end_m: float, speed_kmh: float
) -> str | None:
    """Why a loaded deflection measured at ``speed_kmh`` over [start_m, end_m] cannot be
    fitted with the quasi-static model on the line's track as it stands (None: it can):
    the deflection under the moving load is amplified beyond ``calibration.speed``'s limit."""
    from trackvib.calibration import line_regions
    from trackvib.calibration.speed import line_check

    chk = line_check(line_regions(track, sections, start_m, end_m), speed_kmh, start_m, end_m)
    if chk.holds:
        return None
    return (
        f"the calibration models a loaded deflection quasi-statically (the dynamic forward "
        f"model is not implemented), and this one was measured too fast for it: {chk.words()}"
    )


def calibrate_deflection(
    track: Any,
    sections: list[dict[str, Any]],
    chainage_m: Any,
    deflection_mm: Any,
    axle_load_kN: float,
    parameters: list[str],
    edges_m: list[float],
    *,
    bounds: dict[str, tuple[float, float]] | None = None,
    smoothing: float | None = None,
    speed_kmh: float | None = None,
    progress: Any = None,
) -> dict[str, Any]:
    """A loaded deflection's calibration (``calibration.calibrate_deflection`` on the line's
    regions): the fit's JSON (``DeflectionFit.to_dict``). ``progress(fraction)`` is called per
    forward solve and may raise to stop. ValueError / ScenarioError on input it refuses."""
    import numpy as np

    from trackvib.calibration import calibrate_deflection as fit
    from trackvib.calibration import line_regions

    x = np.asarray(chainage_m, dtype=float)
    lo, hi = float(min(x[0], edges_m[0])), float(max(x[-1], edges_m[-1]))
    regions = line_regions(track, sections, lo, hi)
    result = fit(
        regions,
        x,
        np.asarray(deflection_mm, dtype=float),
        float(axle_load_kN),
        list(parameters),
        np.asarray(edges_m, dtype=float),
        bounds=bounds,
        smoothing=smoothing,
        progress=progress,
        speed_kmh=speed_kmh,
    )
    return result.to_dict()


def acceleration_model_extent(
    track: Any,
    sections: list[dict[str, Any]],
    fields: dict[str, Any],
    start_m: float,
    end_m: float,
) -> tuple[float, float]:
    """The rail an axle-box acceleration's fit models, (start, end) m, for the measurement's
    ``fields`` (vehicle, speed_kmh, wheel, sampling) over ``[start_m, end_m]``; the stretch
    refused when longer than the fit models (ScenarioInvalidError, loc ``["measurement_id"]``)
    or a track or vehicle the solver refuses."""
    from trackvib.calibration import acceleration as acc
    from trackvib.solver.errors import ScenarioError

    if end_m - start_m > acc.MAX_STRETCH_M:
        msg = (
            f"the measured stretch is {end_m - start_m:g} m long: an acceleration calibration "
            f"models at most {acc.MAX_STRETCH_M:g} m (upload a shorter stretch)"
        )
        raise ScenarioInvalidError([{"loc": ["measurement_id"], "msg": msg}])
    speed = float(fields["speed_kmh"])
    try:
        (x0, x1), _ = acc.model_extent_m(
            track,
            sections,
            fields["vehicle"],
            speed,
            int(fields["wheel"]),
            (start_m, end_m),
            acc.sample_rate_of(fields, speed),
        )
    except ScenarioError as err:
        raise ScenarioInvalidError(err.errors) from None
    except ValueError as err:
        raise ScenarioInvalidError([{"loc": ["measurement_id"], "msg": str(err)}]) from None
    return x0, x1


def calibrate_acceleration(
    track: Any,
    sections: list[dict[str, Any]],
    columns: dict[str, Any],
    fields: dict[str, Any],
    profile: tuple[Any, Any] | None,
    parameters: list[str],
    edges_m: list[float],
    *,
    bounds: dict[str, tuple[float, float]] | None = None,
    smoothing: float | None = None,
    progress: Any = None,
) -> dict[str, Any]:
    """An axle-box acceleration's calibration (``calibration.calibrate_acceleration``: one
    spot's centre, length and factor) on the line's track with the rail ``profile``
    ((chainage_m, level mm down +) arrays): the fit's JSON (``AccelerationFit.to_dict``). The
    spot starts at the segments' median length. ValueError / ScenarioError on input it
    refuses."""
    import numpy as np

    from trackvib.calibration import acceleration as acc

    speed = float(fields["speed_kmh"])
    prof = None if profile is None else tuple(np.asarray(p, dtype=float) for p in profile)
    fit = acc.calibrate_acceleration(
        track,
        sections,
        np.asarray(columns["chainage_m"], dtype=float),
        np.asarray(columns["acceleration_m_per_s2"], dtype=float),
        vehicle=fields["vehicle"],
        speed_kmh=speed,
        wheel=int(fields["wheel"]),
        sample_rate_Hz=acc.sample_rate_of(fields, speed),
        profile=prof,
        parameters=list(parameters),
        start_length_m=float(np.median(np.diff(np.asarray(edges_m, dtype=float)))),
        bounds=bounds,
        smoothing=smoothing,
        progress=progress,
    )
    return fit.to_dict()


def section_spring_values(
    track: Any, sections: list[dict[str, Any]], parameter: str
) -> list[float]:
    """Each section's value of the seat spring ``parameter`` (N/m per rail seat; 0 for a rigid
    subgrade) as the solver runs the line's ``track`` with the sections' overrides."""
    from trackvib.calibration import line_regions
    from trackvib.solver.errors import ScenarioError

    attr = parameter.replace(".", "_")  # "subgrade.stiffness_N_per_m" -> TrackProperties field
    if not sections:
        return []
    start = min(float(s["start_m"]) for s in sections)
    end = max(float(s["end_m"]) for s in sections)
    try:
        regions = line_regions(track, sections, start, end)[1:]
    except ScenarioError as err:
        raise ScenarioInvalidError(err.errors) from None
    out = []
    for r in regions:
        rigid = attr.startswith("subgrade") and r.props.rigid_subgrade
        out.append(0.0 if rigid else float(getattr(r.props, attr)))
    return out
