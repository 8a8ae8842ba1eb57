"""A soft (or stiff) spot's position, length and support stiffness fitted to axle-box
accelerations measured along the chainage by an in-service train (issue 22).

Forward model: the solver's dynamic run (``trackvib.solver.simulate``: the vehicle multibody
model on the line's track, Hertz contact, the window that moves with the train on a long
model) of the measured vehicle at ``speed_kmh`` over the measured stretch, on the line's
track with the stretch's rail profile (the line's recording: what excites the wheel), the
fitted seat spring multiplied per sleeper by the spot's factor (the scenario's
``support_variation``). Output: the vertical acceleration (up +) of the wheel that carried
the sensor, low-pass filtered as the instrument's anti-alias filter would (assumed: 4th-order
Butterworth at 0.8 x the sample rate's Nyquist frequency, zero phase) and interpolated at the
measured chainages.

Unknowns (a coarse parametrisation, to keep the cost at a few tens of runs): the spot's
centre c (m), its length L (m) and the natural log z of the factor on the fitted spring
inside it; the spring elsewhere is held at the line's values. Each sleeper's log factor is z
times the share of its tributary length (half way to each neighbour) inside the spot, so the
model moves continuously with c and L. Residuals: modelled minus measured acceleration
(m/s^2) at each point, plus the deflection fit's smoothing between neighbouring segments
(outside | spot | outside: the jump is z at both ends), each row
sqrt(weight * m) * a_rms * z, m the mean number of points per segment (of the three), a_rms
the RMS measured acceleration. Solved with ``scipy.optimize.least_squares`` (trust region
reflective, bounds) with a forward-difference Jacobian (one run per unknown). The 95 %
intervals are +- 1.96 sigma from the covariance s^2 (J^T J)^-1 at the solution.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import butter, sosfiltfilt

from trackvib.solver.merge import merge_presets
from trackvib.solver.mesh import sleeper_positions
from trackvib.solver.resolve import validate
from trackvib.solver.scenario import parse_scenario
from trackvib.study.scenario import DEFAULT_RUN_IN_PROFILE, RecordedProfile
from trackvib.study.windows import margins_for

from .deflection import DEFAULT_SMOOTHING, Z95
from .parameters import choose, curve_key, residual_key
from .track import line_regions

KIND = "axle_box_acceleration"  # the measurement kind this module fits

# Run of the sensor wheel on the model before the first measured point, m (assumed: the
# wheel's own motion on the rail, tens of Hz and damped, has settled; the car body's slow
# start-up motion adds little to an axle-box acceleration; the synthetic test checks it
# against a run with a line study's full settling run).
SETTLE_M = 10.0
# Anti-alias filter of the instrument, as a share of the Nyquist frequency (assumed).
ANTI_ALIAS_SHARE = 0.8
ANTI_ALIAS_ORDER = 4
# Longest stretch one calibration models, m (chosen: each run costs about a second of CPU per
# 15 m at 120 km/h, and a fit takes tens of runs).
MAX_STRETCH_M = 200.0
# Forward-difference steps: centre and length (m), ln factor (chosen: about half a sleeper
# bay, and 5 %).
FD_STEPS = np.array([0.25, 0.25, 0.05])
# Units of the unknowns for the trust region (m, m, ln factor; chosen)
UNITS = np.array([2.0, 2.0, 0.2])
START_FACTORS = (0.5, 2.0)  # the spot's factor tried first, below and above the line (assumed)
FACTOR_BOUNDS = (0.02, 50.0)  # the spot's factor on the line's value (assumed, as deflection)
# The scan of each edge before the local fit (chosen): the response to an edge is local (in
# the synthetic test the misfit has its minimum within +- 1.5 m of the true edge and is flat
# beyond), so a local fit from a start a few metres off stalls; each edge is moved over
# +- SCAN_REACH_M in SCAN_STEP_M steps, the other held, and the best kept.
SCAN_STEP_M = 1.0
SCAN_REACH_M = 4.0
SCAN_RUNS = 2 * round(2 * SCAN_REACH_M / SCAN_STEP_M)
MAX_EVALUATIONS = 8  # residual evaluations of least_squares (each Jacobian: 3 more runs)
MAX_RUNS = 3 + SCAN_RUNS + MAX_EVALUATIONS * (1 + FD_STEPS.size)  # for the progress fraction
IDENTIFIABILITY = (
    "An axle-box acceleration is the wheel's response to the rail profile over the track's "
    "dynamic support: it tells where the support changes along the stretch and by how much "
    "(the spot's position, length and factor), for one spring at a time. It cannot tell pad, "
    "ballast and subgrade apart (the wheel feels their series stiffness in the measured band), "
    "and the level of the spring away from the spot is held at the line's value, not fitted."
)


def sample_rate_of(fields: dict, speed_kmh: float) -> float:
    """The measurement's sample rate, Hz: ``sample_rate_Hz``, or the speed over
    ``sample_interval_m``."""
    if fields.get("sample_rate_Hz") is not None:
        return float(fields["sample_rate_Hz"])
    return speed_kmh / 3.6 / float(fields["sample_interval_m"])


def wheel_offsets_m(vehicle) -> np.ndarray:
    """Each wheel's distance behind the leading wheel, m (the solver's own stages)."""
    sc = parse_scenario({"vehicle": copy.deepcopy(vehicle), "speed_kmh": 0, "duration_s": 1})
    return np.asarray(validate(merge_presets(sc)).vehicle.wheel_offset_m, dtype=float)


def _clip_sections(sections: list[dict], lo: float, hi: float) -> list[dict]:
    """The line's sections within the model, property-only (not assessed)."""
    out = []
    for s in sections:
        a, b = max(float(s["start_m"]), lo), min(float(s["end_m"]), hi)
        if b - a > 1e-6:
            piece = {"id": s["id"], "start_m": a, "end_m": b, "assess": False}
            if s.get("track"):
                piece["track"] = copy.deepcopy(s["track"])
            out.append(piece)
    return out


def model_extent_m(
    track,
    sections: list[dict],
    vehicle,
    speed_kmh: float,
    wheel: int,
    stretch_m: tuple[float, float],
    sample_rate_Hz: float,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The rail modelled, (start, end) m, and the leading wheel's (start, end) positions, m:
    the sensor wheel runs SETTLE_M before the stretch and one sample beyond its end; a line
    study's boundary (``margins_for``) behind the last wheel and ahead of the leading one.
    Raises ValueError for a wheel the vehicle has not."""
    offsets = wheel_offsets_m(vehicle)
    if not 0 <= wheel < offsets.size:
        raise ValueError(f"the vehicle has {offsets.size} wheels, not a wheel {wheel}")
    boundary = margins_for(track, sections, vehicle, speed_kmh).boundary_m
    lead0 = float(stretch_m[0]) - SETTLE_M + offsets[wheel]
    lead1 = float(stretch_m[1]) + offsets[wheel] + 2 * speed_kmh / 3.6 / sample_rate_Hz
    return (lead0 - offsets.max() - boundary, lead1 + boundary), (lead0, lead1)


class AccelerationModel:
    """The forward model: one dynamic run per trial spot, the sensor wheel's filtered
    acceleration (m/s^2, up +) at the measured chainages."""

    def __init__(
        self,
        track,
        sections: list[dict],
        vehicle,
        speed_kmh: float,
        wheel: int,
        chainage_m: np.ndarray,
        sample_rate_Hz: float,
        profile: tuple[np.ndarray, np.ndarray] | None,
        parameter: str,
    ) -> None:
        x = np.asarray(chainage_m, dtype=float)
        self.chainage_m, self.wheel, self.parameter = x, wheel, parameter
        self.v = speed_kmh / 3.6
        (x0, x1), (lead0, lead1) = model_extent_m(
            track, sections, vehicle, speed_kmh, wheel, (x[0], x[-1]), sample_rate_Hz
        )
        regions = line_regions(track, sections, x0, x1)
        self.sleeper_x_m = sleeper_positions(x1 - x0, regions)
        mid = 0.5 * (self.sleeper_x_m[1:] + self.sleeper_x_m[:-1])
        self._lo = np.concatenate([[x0], mid])  # each sleeper's tributary stretch
        self._hi = np.concatenate([mid, [x1]])
        attr = parameter.replace(".", "_")
        self.line_value = float(np.median([getattr(r.props, attr) for r in regions]))
        self.cutoff_Hz = ANTI_ALIAS_SHARE * 0.5 * sample_rate_Hz
        self.scenario = {
            "vehicle": copy.deepcopy(vehicle),
            "track": copy.deepcopy(track),
            "track_start_m": x0,
            "track_length_m": round(x1 - x0, 9),
            "sections": _clip_sections(sections, x0, x1),
            "speed_kmh": speed_kmh,
            "start_position_m": lead0,
            "duration_s": (lead1 - lead0) / self.v,
            "output_interval_s": min(5e-4, 0.4 / sample_rate_Hz),
        }
        if profile is not None:
            px, pz = profile
            self.scenario["irregularity"] = {"profile": _cut(px, pz, x, x0, x1)}
        self.runs = 0

    def log_factor(self, theta: np.ndarray) -> np.ndarray:
        """Per sleeper, ln factor = z x the share of its tributary stretch inside the spot."""
        c, length, z = theta
        a, b = c - 0.5 * length, c + 0.5 * length
        share = np.clip(np.minimum(self._hi, b) - np.maximum(self._lo, a), 0.0, None)
        return z * share / (self._hi - self._lo)

    def run(self, theta: np.ndarray, progress: Callable[[float], None] | None = None):
        """The modelled acceleration (m/s^2, up +) at the measured chainages for spot
        ``theta`` = (centre m, length m, ln factor)."""
        from trackvib.solver import simulate

        sc = copy.deepcopy(self.scenario)
        sc["support_variation"] = [
            {
                "parameter": self.parameter,
                "chainage_m": self.sleeper_x_m.tolist(),
                "factor": np.exp(self.log_factor(theta)).tolist(),
            }
        ]
        res = simulate(sc, progress=progress)
        self.runs += 1
        h = res.histories
        acc = -np.asarray(h["vehicle"]["wheel_acceleration_m_per_s2"][self.wheel], dtype=float)
        pos = np.asarray(h["wheel_position_m"][self.wheel], dtype=float)
        dt = float(res.run["output_interval_s"])
        if self.cutoff_Hz < 0.5 / dt:
            sos = butter(ANTI_ALIAS_ORDER, self.cutoff_Hz, fs=1.0 / dt, output="sos")
            acc = sosfiltfilt(sos, acc)
        return np.interp(self.chainage_m, pos, acc)


def _cut(px: np.ndarray, pz: np.ndarray, x: np.ndarray, x0: float, x1: float) -> list:
    """The rail profile (chainage m, level mm down +) over the model [x0, x1] as the solver's
    pairs: it must cover the measured chainages ``x``; beyond it, toward the model's ends, a
    line study's default run-in profile (a flat taper: study.scenario)."""
    rec = RecordedProfile(px, pz, DEFAULT_RUN_IN_PROFILE)
    if not rec.covers(float(x[0]), float(x[-1])):
        raise ValueError(
            f"the rail profile covers {rec.start_m:g} to {rec.end_m:g} m, not the measured "
            f"stretch {x[0]:g} to {x[-1]:g} m"
        )
    return rec.cut(x0, x1)


@dataclass(frozen=True)
class AccelerationFit:
    """A fitted soft (or stiff) spot and the curves; ``to_dict`` is the JSON the service
    stores and serves (the same shape as a deflection fit's, plus ``soft_spot``)."""

    parameter: str
    not_identified: tuple[dict, ...]
    theta: np.ndarray  # centre m, length m, ln factor
    sigma: np.ndarray  # their standard errors
    line_value: float  # the fitted spring's line value there, N/m
    stretch_m: tuple[float, float]
    chainage_m: np.ndarray
    measured: np.ndarray
    modelled: np.ndarray
    initial: np.ndarray
    smoothing: float
    model: dict
    runs: int
    evaluations: int
    message: str
    wall_s: float

    def segments(self) -> list[dict]:
        """Outside | spot | outside along the measured stretch (pieces of zero length left
        out); outside: the line's value, held (its interval is the value itself)."""
        c, length, z = self.theta
        a, b = self.stretch_m
        lo, hi = max(a, c - 0.5 * length), min(b, c + 0.5 * length)
        k = self.line_value
        spot = {
            "value": k * math.exp(z),
            "low_95": k * math.exp(z - Z95 * self.sigma[2]),
            "high_95": k * math.exp(z + Z95 * self.sigma[2]),
        }
        held = {"value": k, "low_95": k, "high_95": k}
        out = []
        for s, e, est in ((a, lo, held), (lo, hi, spot), (hi, b, held)):
            if e - s > 1e-9:
                sel = (self.chainage_m >= s) & (self.chainage_m <= e)
                r = self.modelled[sel] - self.measured[sel]
                rms = float(np.sqrt(np.mean(r * r))) if r.size else None
                out.append(
                    {
                        "start_m": float(s),
                        "end_m": float(e),
                        "parameters": {self.parameter: {k2: float(v) for k2, v in est.items()}},
                        "residual_rms": rms,
                    }
                )
        return out

    def soft_spot(self) -> dict:
        c, length, z = self.theta
        sc, sl, sz = Z95 * self.sigma
        return {
            "centre_m": {"value": float(c), "low_95": float(c - sc), "high_95": float(c + sc)},
            "length_m": {
                "value": float(length),
                "low_95": float(max(0.0, length - sl)),
                "high_95": float(length + sl),
            },
            "factor": {
                "value": math.exp(z),
                "low_95": math.exp(z - sz),
                "high_95": math.exp(z + sz),
            },
            "line_value_N_per_m": self.line_value,
        }

    def to_dict(self) -> dict:
        r = self.modelled - self.measured
        return {
            "kind": KIND,
            "fitted": [self.parameter],
            "not_identified": list(self.not_identified),
            "identifiability": IDENTIFIABILITY,
            "model": self.model,
            "smoothing": {"weight": self.smoothing, "source": "assumed"},
            "segments": self.segments(),
            "soft_spot": self.soft_spot(),
            "curves": {
                "chainage_m": self.chainage_m.tolist(),
                curve_key(KIND, "measured"): self.measured.tolist(),
                curve_key(KIND, "modelled"): self.modelled.tolist(),
                curve_key(KIND, "initial"): self.initial.tolist(),
            },
            "fit": {
                residual_key(KIND): float(np.sqrt(np.mean(r * r))),
                "runs": self.runs,
                "evaluations": self.evaluations,
                "message": self.message,
                "wall_s": self.wall_s,
            },
            "notes": [],
        }


class _Problem:
    """Residuals in the scaled unknowns u (theta = theta0 + UNITS u), one run per new point,
    a forward-difference Jacobian (one run per unknown)."""

    def __init__(self, fwd: AccelerationModel, measured, theta0, smooth_row, hi, progress):
        self.fwd, self.meas, self.theta0 = fwd, measured, np.asarray(theta0, dtype=float)
        self.smooth_row, self.hi, self.progress = smooth_row, hi, progress
        self.cache: dict[bytes, np.ndarray] = {}
        self.evaluations = 0

    def theta(self, u: np.ndarray) -> np.ndarray:
        return self.theta0 + UNITS * u

    def model(self, theta: np.ndarray) -> np.ndarray:
        key = np.asarray(theta, dtype=float).tobytes()
        if key not in self.cache:
            done = self.fwd.runs

            def sub(f: float) -> None:
                if self.progress is not None:
                    self.progress(min(0.95, 0.02 + 0.93 * (done + f) / MAX_RUNS))

            self.cache[key] = self.fwd.run(theta, sub)
        return self.cache[key]

    def cost(self, theta: np.ndarray) -> float:
        """Sum of squared data residuals at ``theta``, (m/s^2)^2."""
        r = self.model(theta) - self.meas
        return float(r @ r)

    def rows(self, theta: np.ndarray) -> np.ndarray:
        smooth = self.smooth_row * theta[2] * np.ones(2)
        return np.concatenate([self.model(theta) - self.meas, smooth])

    def residuals(self, u: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        return self.rows(self.theta(u))

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        th = self.theta(u)
        r0 = self.rows(th)
        J = np.empty((r0.size, th.size))
        for j in range(th.size):
            h = FD_STEPS[j] if th[j] + FD_STEPS[j] <= self.hi[j] else -FD_STEPS[j]
            tp = th.copy()
            tp[j] += h
            J[:, j] = (self.rows(tp) - r0) / h * UNITS[j]
        return J


def _start(prob: _Problem, r_init: np.ndarray, length: float) -> np.ndarray:
    """The spot's start: centred where the line's model misses the measurement most (the
    squared residual averaged over ``length``), of ``length``; the factor below or above the
    line (START_FACTORS) whichever fits better (two runs)."""
    x = prob.fwd.chainage_m
    dx = float(np.median(np.diff(x)))
    n = max(1, round(length / dx))
    energy = np.convolve(r_init * r_init, np.ones(n) / n, mode="same")
    lo, hi = x[0] + 0.5 * length, x[-1] - 0.5 * length
    c = float(np.clip(x[int(np.argmax(energy))], lo, max(lo, hi)))
    best = None
    for f in START_FACTORS:
        th = np.array([c, length, math.log(f)])
        cost = prob.cost(th)
        if best is None or cost < best[0]:
            best = (cost, th)
    return best[1]


def _scan_edges(prob: _Problem, theta: np.ndarray, min_length: float) -> np.ndarray:
    """The start's edges scanned one at a time (SCAN_REACH_M, SCAN_STEP_M; the other edge and
    the factor held), each kept where the misfit is least, within the measured stretch."""
    x = prob.fwd.chainage_m
    c, length, z = theta
    edges = [c - 0.5 * length, c + 0.5 * length]
    steps = np.arange(-SCAN_REACH_M, SCAN_REACH_M + 1e-9, SCAN_STEP_M)
    for k in (0, 1):
        best = None
        for d in steps:
            e = list(edges)
            e[k] += d
            if e[1] - e[0] < min_length or e[0] < x[0] or e[1] > x[-1]:
                continue
            th = np.array([0.5 * (e[0] + e[1]), e[1] - e[0], z])
            cost = prob.cost(th)
            if best is None or cost < best[0]:
                best = (cost, e)
        if best is not None:
            edges = best[1]
    return np.array([0.5 * (edges[0] + edges[1]), edges[1] - edges[0], z])


def _check(x: np.ndarray, a: np.ndarray, speed_kmh: float, smoothing) -> float:
    """Refuse bad points, speed or smoothing (ValueError); the smoothing weight to use."""
    if x.ndim != 1 or x.shape != a.shape or x.size < 8:
        raise ValueError(
            "chainage_m and acceleration_m_per_s2 must be two equal lists of 8 or more"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(a)) and np.all(np.diff(x) > 0)):
        raise ValueError("chainage_m must increase and every value be a finite number")
    if x[-1] - x[0] > MAX_STRETCH_M:
        raise ValueError(
            f"the measured stretch is {x[-1] - x[0]:g} m long: an acceleration calibration "
            f"models at most {MAX_STRETCH_M:g} m (upload a shorter stretch)"
        )
    if not speed_kmh > 0:
        raise ValueError(f"speed_kmh must be above 0, got {speed_kmh!r}")
    w = DEFAULT_SMOOTHING if smoothing is None else float(smoothing)
    if not (w >= 0 and math.isfinite(w)):
        raise ValueError(f"smoothing must be a finite number >= 0, got {smoothing!r}")
    return w


def _bounds(fwd: AccelerationModel, parameter: str, bounds, spacing: float):
    """Bounds of (centre, length, ln factor): the spot inside the stretch, at least two
    sleeper bays long; its factor within FACTOR_BOUNDS of the line's value, or the given
    bounds (N/m) over it."""
    x = fwd.chainage_m
    f_lo, f_hi = FACTOR_BOUNDS
    if bounds and parameter in bounds:
        lo_b, hi_b = bounds[parameter]
        if not (0 < lo_b < hi_b and math.isfinite(hi_b)):
            raise ValueError(f"bounds of {parameter} must be 0 < low < high, got {lo_b}, {hi_b}")
        f_lo, f_hi = lo_b / fwd.line_value, hi_b / fwd.line_value
    lo = np.array([x[0], 2 * spacing, math.log(f_lo)])
    hi = np.array([x[-1], x[-1] - x[0], math.log(f_hi)])
    return lo, hi


def calibrate_acceleration(
    track,
    sections: list[dict],
    chainage_m,
    acceleration_m_per_s2,
    *,
    vehicle,
    speed_kmh: float,
    wheel: int,
    sample_rate_Hz: float,
    profile: tuple[np.ndarray, np.ndarray] | None,
    parameters: list[str],
    start_length_m: float = 10.0,
    bounds: dict[str, tuple[float, float]] | None = None,
    smoothing: float | None = None,
    progress: Callable[[float], None] | None = None,
) -> AccelerationFit:
    """Fit one spot of changed support (centre, length, factor on the first requested spring)
    to axle-box accelerations (m/s^2, up +, at ``chainage_m``) of ``wheel`` of ``vehicle`` at
    ``speed_kmh``, on the line's ``track`` and ``sections`` (dicts as a scenario's) with the
    rail ``profile`` (chainage m, level mm down +; None: a smooth rail). ``start_length_m``:
    the spot's length to start from. ``bounds``: {parameter: (low, high)} N/m.
    ``progress(fraction)`` is called through each run (it may raise to stop). Raises
    ValueError on bad input."""
    t0 = time.perf_counter()
    choice = choose(KIND, parameters)
    x = np.asarray(chainage_m, dtype=float)
    a = np.asarray(acceleration_m_per_s2, dtype=float)
    w = _check(x, a, speed_kmh, smoothing)
    fwd = AccelerationModel(
        track, sections, vehicle, speed_kmh, wheel, x, sample_rate_Hz, profile, choice.fitted
    )
    spacing = float(np.median(np.diff(fwd.sleeper_x_m)))
    lo, hi = _bounds(fwd, choice.fitted, bounds, spacing)
    a_rms = float(np.sqrt(np.mean(a * a))) or 1.0
    smooth_row = math.sqrt(w * x.size / 3.0) * a_rms
    prob = _Problem(fwd, a, np.zeros(3), smooth_row, hi, progress)
    initial = prob.model(np.array([x[0], 2 * spacing, 0.0]))  # the line's values
    length = float(np.clip(start_length_m, lo[1], 0.5 * (x[-1] - x[0])))
    start = _scan_edges(prob, _start(prob, initial - a, length), lo[1])
    prob.theta0 = np.clip(start, lo, hi)
    sol = least_squares(
        prob.residuals,
        np.zeros(3),
        jac=prob.jacobian,
        bounds=((lo - prob.theta0) / UNITS, (hi - prob.theta0) / UNITS),
        method="trf",
        max_nfev=MAX_EVALUATIONS,
    )
    theta = prob.theta(sol.x)
    r = prob.rows(theta)
    rd = r[: x.size]
    J = prob.jacobian(sol.x) / UNITS  # per unit of theta
    s2 = float(rd @ rd) / max(1, x.size - 3)
    cov = s2 * np.linalg.pinv(J.T @ J)
    sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return AccelerationFit(
        parameter=choice.fitted,
        not_identified=choice.not_identified,
        theta=theta,
        sigma=sigma,
        line_value=fwd.line_value,
        stretch_m=(float(x[0]), float(x[-1])),
        chainage_m=x,
        measured=a,
        modelled=rd + a,
        initial=initial,
        smoothing=w,
        model=_model_dict(fwd, speed_kmh, sample_rate_Hz, profile is not None),
        runs=fwd.runs,
        evaluations=prob.evaluations,
        message=str(sol.message),
        wall_s=time.perf_counter() - t0,
    )


def _model_dict(fwd: AccelerationModel, speed_kmh: float, rate: float, profiled: bool) -> dict:
    return {
        "forward": "dynamic run of the measured vehicle over the stretch (trackvib.solver."
        "simulate), the sensor wheel's vertical acceleration, up +",
        "speed_kmh": speed_kmh,
        "wheel": fwd.wheel,
        "sample_rate_Hz": rate,
        "anti_alias_Hz": fwd.cutoff_Hz,
        "settle_m": SETTLE_M,
        "track_start_m": fwd.scenario["track_start_m"],
        "track_length_m": fwd.scenario["track_length_m"],
        "rail_profile": "the line's recording" if profiled else "none (smooth rail)",
        "unknowns": ["centre_m", "length_m", "ln factor"],
        "jacobian": "forward differences, steps " + ", ".join(f"{h:g}" for h in FD_STEPS),
    }
