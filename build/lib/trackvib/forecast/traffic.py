"""Traffic: how often each run of a study passes, as passages, load cycles and tonnage per year.

A study's ``traffic`` is a list of ``{"run": i, "trains_per_day", "axles_per_train"}``; each
entry refers to run ``i`` of the study (its vehicle and speed). Each axle is one load cycle of
the track below it (assumed: the passage's peak pressure stands for every axle of the train,
conservative for the lighter axles). The train's gross mass is taken from its axle loads:
``static axle load x axles per train / g`` (the axle load of the run's vehicle, kN), so the
tonnage is that of trains made of the simulated vehicle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from trackvib.forecast.errors import ForecastError

DAYS_PER_YEAR = 365.0  # assumed: traffic every day of the year
G_M_PER_S2 = 9.80665  # standard gravity (ISO 80000-3), converts kN to tonnes


@dataclass(frozen=True)
class TrafficEntry:
    """How often one run passes: trains per day, each with ``axles_per_train`` axles."""

    run: int
    trains_per_day: float
    axles_per_train: int


@dataclass(frozen=True)
class RunTraffic:
    """The yearly traffic of one run (``axle_load_kN`` the static load of one axle)."""

    run: int
    trains_per_day: float
    axles_per_train: int
    axle_load_kN: float
    passages_per_year: float  # trains per year
    cycles_per_year: float  # axles per year = load cycles of each sleeper
    train_mass_t: float  # gross tonnes of one train = axle load x axles / g
    mgt_per_year: float  # million gross tonnes per year

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def parse_traffic(entries: Sequence[Mapping | TrafficEntry], runs: int) -> tuple[TrafficEntry, ...]:
    """Check a traffic list against a study of ``runs`` runs; errors name the field."""
    errors: list[dict] = []
    out: list[TrafficEntry] = []
    if not isinstance(entries, Sequence) or isinstance(entries, (str, bytes)) or not entries:
        raise ForecastError(
            [{"loc": ["traffic"], "msg": "traffic must be a non-empty list of entries"}]
        )
    seen: set[int] = set()
    for i, e in enumerate(entries):
        d = e.__dict__ if isinstance(e, TrafficEntry) else e
        if not isinstance(d, Mapping):
            errors.append({"loc": ["traffic", i], "msg": "each traffic entry must be an object"})
            continue
        extra = set(d) - {"run", "trains_per_day", "axles_per_train"}
        for k in sorted(extra):
            errors.append({"loc": ["traffic", i, k], "msg": f"unknown field {k!r}"})
        run, tpd, apt = d.get("run"), d.get("trains_per_day"), d.get("axles_per_train")
        ok = True
        if not _is_int(run) or not 0 <= run < runs:
            errors.append(
                {
                    "loc": ["traffic", i, "run"],
                    "msg": f"run must be an index of the study's runs, 0 to {runs - 1}",
                }
            )
            ok = False
        elif run in seen:
            errors.append(
                {"loc": ["traffic", i, "run"], "msg": f"run {run} appears twice in the traffic"}
            )
            ok = False
        if not _is_number(tpd) or not tpd > 0:
            errors.append(
                {
                    "loc": ["traffic", i, "trains_per_day"],
                    "msg": "trains_per_day must be a number > 0",
                }
            )
            ok = False
        if not _is_int(apt) or not apt >= 1:
            errors.append(
                {
                    "loc": ["traffic", i, "axles_per_train"],
                    "msg": "axles_per_train must be an integer >= 1",
                }
            )
            ok = False
        if ok:
            seen.add(run)
            out.append(TrafficEntry(int(run), float(tpd), int(apt)))
    if errors:
        raise ForecastError(errors)
    return tuple(out)


def annual_traffic(
    entries: Sequence[TrafficEntry], axle_load_kN: Sequence[float]
) -> tuple[RunTraffic, ...]:
    """Yearly passages, load cycles and tonnage of each entry; ``axle_load_kN[run]`` per run."""
    out = []
    for i, e in enumerate(entries):
        if not 0 <= e.run < len(axle_load_kN):
            raise ForecastError(
                [{"loc": ["traffic", i, "run"], "msg": f"no axle load for run {e.run}"}]
            )
        q = float(axle_load_kN[e.run])
        if not q > 0:
            raise ForecastError(
                [{"loc": ["axle_load_kN", e.run], "msg": "the axle load must be > 0 kN"}]
            )
        passages = e.trains_per_day * DAYS_PER_YEAR
        mass_t = q * e.axles_per_train / G_M_PER_S2  # kN / (m/s^2) = tonnes
        out.append(
            RunTraffic(
                run=e.run,
                trains_per_day=e.trains_per_day,
                axles_per_train=e.axles_per_train,
                axle_load_kN=q,
                passages_per_year=passages,
                cycles_per_year=passages * e.axles_per_train,
                train_mass_t=mass_t,
                mgt_per_year=passages * mass_t / 1e6,
            )
        )
    return tuple(out)


def total_mgt_per_year(traffic: Sequence[RunTraffic]) -> float:
    """Annual tonnage of all runs together, million gross tonnes per year."""
    return float(sum(t.mgt_per_year for t in traffic))


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return (
        isinstance(v, (int, float))
        and not isinstance(v, bool)
        and v == v
        and abs(v) != float("inf")
    )
