"""The solver's one entry point: ``simulate(scenario) -> SimulationResult``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import coverage as cov
from .engine import RawRun, run
from .excitation import Excitation, excitation_for
from .outputs import (
    MAX_BALLAST_DISPLACEMENT,
    MAX_BALLAST_PRESSURE,
    MAX_PAD_FORCE,
    MAX_RAIL_DEFLECTION,
    MAX_SLEEPER_DISPLACEMENT,
    MAX_SPEED,
    MAX_STATIC_LOAD,
    MAX_SUBGRADE_PRESSURE,
    MAX_WHEEL_FORCE,
    MIN_RAIL_DEFLECTION,
    MIN_WHEEL_FORCE,
)
from .resolve import Resolved, resolve
from .scenario import Scenario, parse_scenario


@dataclass(frozen=True)
class SimulationResult:
    """What a run reports (JSON-ready dicts; displacements in mm, forces in kN)."""

    summary: dict
    sections: list[dict]
    envelopes: dict
    histories: dict
    inputs: dict
    run: dict

    def to_dict(self) -> dict:
        return {
            "summary": self.summary,
            "sections": self.sections,
            "envelopes": self.envelopes,
            "histories": self.histories,
            "inputs": self.inputs,
            "run": self.run,
        }


def build_excitation(res: Resolved) -> Excitation:
    """Rail profile and wheel defects met by each wheel at each step, voids, soft spots."""
    return excitation_for(res)


def _r(a) -> list:
    """Plain list for JSON, keeping 8 significant digits of the array's largest value."""
    a = np.asarray(a, dtype=float).ravel()
    finite = np.isfinite(a)
    peak = np.abs(a[finite]).max() if finite.any() else 0.0
    decimals = 8 - int(np.ceil(np.log10(peak))) if peak > 0 else 8
    out = np.round(a, max(decimals, 0)).tolist()
    if finite.all():  # the common case: no second list
        return out
    return [v if f else None for v, f in zip(out, finite, strict=True)]


def _pos(a) -> list:
    """Chainages for JSON: a fixed 1 um resolution, however large the chainage (8 significant
    digits would leave only mm at 12+345 km)."""
    return np.round(np.asarray(a, dtype=float).ravel(), 6).tolist()


def _chainage(x: float) -> float:
    """One chainage for JSON, to 1 um like ``_pos``."""
    return round(float(x), 6)


def _rows(a) -> list[list]:
    return [_r(row) for row in np.atleast_2d(a)]


def _sig(v: float) -> float:
    """A scalar to 8 significant digits."""
    return float(f"{float(v):.8g}")


def _coverage(res: Resolved, sections: list[dict], defects: list[dict]) -> list[str]:
    """Add ``assessed``, ``covered_from_m``, ``covered_to_m`` to each section entry and
    ``reached`` to each defect entry (in place); return the warnings naming what was not."""
    # Each wheel runs the leading wheel's path shifted by its offset, so its first and last
    # positions are enough: no (steps, wheels) array for this.
    x_lead = res.leading_position_m(res.step_times_s())
    ends = np.array([x_lead.min(), x_lead.max()])[:, None] - res.vehicle.wheel_offset_m[None, :]
    run_cov = cov.run_stretch(ends)
    warnings = []
    for entry in sections:
        c = cov.section_coverage(run_cov, entry["start_m"], entry["end_m"])
        entry["assessed"] = c.assessed
        entry["covered_from_m"] = None if c.covered is None else _chainage(c.covered.from_m)
        entry["covered_to_m"] = None if c.covered is None else _chainage(c.covered.to_m)
        entry["coverage_note"] = cov.coverage_note(c, run_cov)
        if not c.assessed:
            warnings.append(
                f"section {entry['id']} ({entry['start_m']:g} to {entry['end_m']:g} m) not "
                f"assessed: {entry['coverage_note']} by every wheel; its maxima are not a check"
            )
    for i, d in enumerate(defects):
        d["reached"] = cov.defect_reached(d, run_cov, ends)
        if not d["reached"]:
            where = cov.defect_extent_m(d)
            at = (
                f"on wheel {d.get('wheel')}"
                if where is None
                else f"at {where[0]:g} m"
                if where[0] == where[1]
                else f"at {where[0]:g} to {where[1]:g} m"
            )
            warnings.append(
                f"defect {i + 1} ({d.get('type')} {at}) not reached by every wheel during the run"
            )
    return warnings


def _summaries(res: Resolved, raw: RawRun) -> tuple[dict, list[dict], dict]:
    tr = raw.track
    rows = _envelope_rows(raw)
    envelopes = {
        "x_m": _pos(tr.sleeper_x_m),
        "section_id": _section_of_sleeper(res, tr.sleeper_x_m),
        **{key: _r(row) for key, row in rows.items()},
    }
    static_kN = raw.static_wheel_loads_N / 1e3
    contact_loss = bool(raw.force_extremes_N[1] <= 0.0 and res.vehicle.kind != "moving_load")
    speeds = res.speed_m_per_s(raw.time_s) * 3.6
    summary = {
        "static_wheel_loads_kN": _r(static_kN),
        MAX_WHEEL_FORCE.key: _sig(raw.force_extremes_N[0] / 1e3),
        MIN_WHEEL_FORCE.key: _sig(raw.force_extremes_N[1] / 1e3),
        **_maxima(rows, np.ones(tr.sleeper_x_m.size, dtype=bool), raw.rail_max_m[-1]),
        "contact_loss": contact_loss,
        MAX_SPEED.key: _sig(speeds.max()),
    }
    sections = [
        _section_summary(res, raw, i, rows, static_kN, summary[MAX_SPEED.key])
        for i in range(len(res.sections))
    ]
    return summary, sections, envelopes


def _section_of_sleeper(res: Resolved, sleeper_x_m: np.ndarray) -> list[str | None]:
    """The id of the section each sleeper lies in (None: in none)."""
    sec_of_sleeper = [None] * sleeper_x_m.size
    for sec in res.sections:
        for k in np.flatnonzero((sleeper_x_m >= sec.start_m) & (sleeper_x_m < sec.end_m)):
            sec_of_sleeper[k] = sec.id
    return sec_of_sleeper


def _envelope_rows(raw: RawRun) -> dict[str, np.ndarray]:
    """The envelope rows per sleeper (outputs.py names them) in their output units, unrounded;
    the section maxima read these."""
    tr = raw.track
    env = raw.envelope
    mm = 1e3
    return {
        MAX_RAIL_DEFLECTION.envelope: env[0] * mm,
        MIN_RAIL_DEFLECTION.envelope: env[1] * mm,
        MAX_SLEEPER_DISPLACEMENT.envelope: env[2] * mm,
        MAX_BALLAST_DISPLACEMENT.envelope: env[3] * mm,
        MAX_PAD_FORCE.envelope: env[4] / 1e3,
        MAX_BALLAST_PRESSURE.envelope: env[5] / tr.bearing_area_m2 / 1e3,
        MAX_SUBGRADE_PRESSURE.envelope: env[6] / tr.subgrade_area_m2 / 1e3,
        # max / min of any wheel's contact force binned by its nearest sleeper (null: no wheel)
        MAX_WHEEL_FORCE.envelope: raw.wheel_force_envelope_N[0] / 1e3,
        MIN_WHEEL_FORCE.envelope: raw.wheel_force_envelope_N[1] / 1e3,
    }


# the outputs that are their envelope's largest value over the section's sleepers
_FROM_ENVELOPE = (
    MAX_SLEEPER_DISPLACEMENT,
    MAX_BALLAST_DISPLACEMENT,
    MAX_PAD_FORCE,
    MAX_BALLAST_PRESSURE,
    MAX_SUBGRADE_PRESSURE,
)


def _maxima(rows: dict[str, np.ndarray], mask: np.ndarray, rail_max_m: float) -> dict:
    """The maxima over the sleepers in ``mask``: the rail deflection's true peak (rail nodes
    and contact points, ``rail_max_m``), not the envelope above the sleepers, which is kept
    for plotting; the others their envelope's largest value (None without a sleeper)."""
    if not mask.any():
        return dict.fromkeys(o.key for o in (MAX_RAIL_DEFLECTION, *_FROM_ENVELOPE))
    return {
        MAX_RAIL_DEFLECTION.key: _sig(rail_max_m * 1e3) if np.isfinite(rail_max_m) else None,
        **{o.key: _sig(rows[o.envelope][mask].max()) for o in _FROM_ENVELOPE},
    }


def _section_summary(
    res: Resolved,
    raw: RawRun,
    i: int,
    rows: dict[str, np.ndarray],
    static_kN: np.ndarray,
    max_speed: float | None,
) -> dict:
    """Section ``i``'s result entry: its wheel-rail force extremes (None if no wheel entered)
    and where, its maxima, and the run's static load and speed."""
    sec = res.sections[i]
    tr = raw.track
    mask = (tr.sleeper_x_m >= sec.start_m) & (tr.sleeper_x_m < sec.end_m)
    fmax, fmin = raw.section_force_N[:, i]
    fmax_at, fmin_at = raw.section_force_at_m[:, i]
    entered = np.isfinite(fmax)
    # the rail deflection's chainage: the sleeper of the section with the largest envelope
    # value (to one sleeper spacing; the value itself is the true peak between sleepers)
    env0 = raw.envelope[0]
    rail_at = _chainage(tr.sleeper_x_m[mask][np.argmax(env0[mask])]) if mask.any() else None
    return {
        "id": sec.id,
        "label": sec.label,
        "start_m": sec.start_m,
        "end_m": sec.end_m,
        MAX_WHEEL_FORCE.key: _sig(fmax / 1e3) if entered else None,
        MIN_WHEEL_FORCE.key: _sig(fmin / 1e3) if entered else None,
        MAX_STATIC_LOAD.key: _sig(static_kN.max()),
        "contact_loss": bool(entered and fmin <= 0.0 and res.vehicle.kind != "moving_load"),
        MAX_SPEED.key: max_speed,
        **_maxima(rows, mask, raw.rail_max_m[i]),
        MAX_WHEEL_FORCE.at: _chainage(fmax_at) if entered else None,
        MIN_WHEEL_FORCE.at: _chainage(fmin_at) if entered else None,
        MAX_RAIL_DEFLECTION.at: rail_at,
    }


def _histories(res: Resolved, raw: RawRun) -> dict:
    veh = res.vehicle
    mm = 1e3
    wheels = veh.wheel_dof
    has_dofs = veh.n_dofs > 0
    vehicle = {}
    if has_dofs:
        u, v, a = raw.vehicle[:, 0], raw.vehicle[:, 1], raw.vehicle[:, 2]
        groups = [("wheel", wheels[wheels >= 0])]
        if veh.body_dofs.size:
            groups += [("car_body", veh.body_dofs), ("bogie", veh.bogie_dofs)]
        for name, dofs in groups:
            vehicle[f"{name}_displacement_mm"] = _rows(u[:, dofs].T * mm)
            vehicle[f"{name}_velocity_m_per_s"] = _rows(v[:, dofs].T)
            vehicle[f"{name}_acceleration_m_per_s2"] = _rows(a[:, dofs].T)
        if veh.body_dofs.size:
            vehicle["car_body_pitch_mrad"] = _rows(u[:, veh.body_pitch_dofs].T * 1e3)
    mon = raw.monitored
    return {
        "time_s": _r(raw.time_s),
        "leading_wheel_position_m": _pos(raw.leading_position_m),
        "wheel_position_m": [
            _pos(row)
            for row in raw.leading_position_m[None, :] - res.vehicle.wheel_offset_m[:, None]
        ],
        MAX_WHEEL_FORCE.channel: _rows(raw.wheel_force_N.T / 1e3),
        "vehicle": vehicle,
        "monitored": {
            "x_m": _pos(raw.monitored_x_m),
            **{
                f"{part}_{quantity}": _rows(mon[:, :, 3 * i + q].T * (mm if q == 0 else 1.0))
                for i, part in enumerate(("rail", "sleeper", "ballast"))
                for q, quantity in enumerate(
                    ("displacement_mm", "velocity_m_per_s", "acceleration_m_per_s2")
                )
            },
        },
    }


def simulate(
    scenario: Scenario | dict,
    progress: Callable[[float], None] | None = None,
) -> SimulationResult:
    """Run a scenario. ``progress(fraction)`` is called at least every 1 % of the steps.

    Raises ScenarioError for an invalid scenario and SolverError for a failed run.
    """
    sc = parse_scenario(scenario)
    res = resolve(sc)
    excitation = build_excitation(res)
    raw = run(res, excitation, progress)
    summary, sections, envelopes = _summaries(res, raw)
    inputs = {
        "track_start_m": _chainage(res.track_start_m),
        "track_length_m": _sig(res.track_length_m),
        "sleeper_x_m": _pos(raw.track.sleeper_x_m),
        "sections": [
            {"id": s.id, "label": s.label, "start_m": s.start_m, "end_m": s.end_m}
            for s in res.sections
        ],
        "wheel_offsets_m": _r(res.vehicle.wheel_offset_m),
        "start_position_m": _chainage(res.start_position_m),
        "irregularity": None,
        "defects": [],
    }
    if excitation.inputs:
        inputs |= excitation.inputs
    coverage_warnings = _coverage(res, sections, inputs["defects"])
    run_info = {
        "steps": raw.steps,
        "dofs": raw.track.n_dofs + res.vehicle.n_dofs,
        "solve_wall_s": _sig(raw.solve_wall_s),
        "setup_wall_s": _sig(raw.setup_wall_s),
        "steps_per_second": round(raw.steps / max(raw.solve_wall_s, 1e-9), 1),
        "newton_iterations_max": int(raw.newton_iterations_max),
        "newton_iterations_mean": _sig(raw.newton_iterations_mean),
        "time_step_s": res.time_step_s,
        "duration_s": _sig(res.duration_s),
        "output_interval_s": res.time_step_s * res.output_every,
        "moving_window": raw.moving_window,
        "warnings": [*res.warnings, *coverage_warnings],
    }
    return SimulationResult(summary, sections, envelopes, _histories(res, raw), inputs, run_info)


def flatten_histories(histories: dict) -> dict[str, list]:
    """Histories as flat channels ``<quantity>.<object>`` (e.g. ``wheel_rail_force_kN.wheel_1``)."""
    out = {
        "time_s": histories["time_s"],
        "leading_wheel_position_m": histories["leading_wheel_position_m"],
    }
    for i, row in enumerate(histories.get("wheel_position_m", [])):
        out[f"wheel_position_m.wheel_{i + 1}"] = row
    for i, row in enumerate(histories[MAX_WHEEL_FORCE.channel]):
        out[f"{MAX_WHEEL_FORCE.channel}.wheel_{i + 1}"] = row
    objects = {"car_body_": "car", "bogie_": "bogie", "wheel_": "wheel"}
    for key, rows in histories.get("vehicle", {}).items():
        obj = next(o for prefix, o in objects.items() if key.startswith(prefix))
        for i, row in enumerate(rows):
            out[f"{key}.{obj}_{i + 1}"] = row
    mon = histories.get("monitored", {})
    for key, rows in mon.items():
        if key == "x_m":
            continue
        for x, row in zip(mon["x_m"], rows, strict=True):
            out[f"{key}.x_{x:.3f}m"] = row
    return out
