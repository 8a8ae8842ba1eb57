"""Settlement per sleeper with a formation per section (issue 21 item 1).

Each sleeper takes the formation of the section it lies in (``formations[section_id]``), else
the line's (``formations[None]``), else none. Under a formation:

* **li-selig** (the subgrade model) uses the formation's ``soil``, ``static_strength_kPa`` and
  ``layer_thickness_m`` in place of its parameters;
* a **ballast model** (driven by the sleeper-ballast pressure: shenton, varandas) adds the
  formation's own subgrade settlement, li-selig with the formation's parameters on the study's
  subgrade pressure: the track settles in the ballast and in the formation (the sum of the two
  layers' settlements; the split between layers is this package's choice, assumed).

Without any formation the settlement is the model's alone, as before. Both enter the terms
of the calibration (``FormationTerms``): the formation's subgrade settlement under a ballast
model is one more basis with the fixed coefficient 1 (not calibrated, not sampled).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from trackvib.forecast.errors import ForecastError
from trackvib.forecast.models import ForecastModel, get_model

SUBGRADE_MODEL = "li-selig"
SOIL_PARAMS = ("soil", "static_strength_kPa", "layer_thickness_m")


def formation_of_sleepers(
    x: np.ndarray, sections: Sequence, formations: Mapping | None
) -> list[Mapping | None]:
    """The formation in effect at each sleeper (None: none)."""
    formations = formations or {}
    out: list[Mapping | None] = [formations.get(None)] * x.size
    for sec in sections:
        f = formations.get(sec.id)
        if f is None:
            continue
        for i in np.flatnonzero((x >= sec.start_m) & (x < sec.end_m)):
            out[i] = f
    return out


def formation_terms(
    m: ForecastModel,
    values: Mapping,
    x: np.ndarray,
    sections: Sequence,
    pressures: Mapping[str, np.ndarray | None],
    formations: Mapping | None,
) -> FormationTerms | None:
    """The terms of the settlement under the formations (None: no sleeper has one, the model's
    own terms hold)."""
    per_sleeper = formation_of_sleepers(x, sections, formations)
    if not any(f is not None for f in per_sleeper):
        return None
    sub = get_model(SUBGRADE_MODEL)
    p = np.atleast_2d(np.asarray(pressures[m.spec.driver], dtype=float))
    ps = pressures.get(sub.spec.driver)
    if ps is None:
        raise ForecastError(
            [{"loc": [sub.spec.driver], "msg": "a formation needs the subgrade pressure"}]
        )
    groups: dict[int, tuple[Mapping | None, list[int]]] = {}
    for i, f in enumerate(per_sleeper):
        groups.setdefault(id(f), (f, []))[1].append(i)
    out = []
    for f, idx in groups.values():
        soil = None if f is None else {k: sub.params(_soil(f))[k] for k in SOIL_PARAMS}
        out.append((soil, np.asarray(idx)))
    return FormationTerms(m, p, np.atleast_2d(np.asarray(ps, dtype=float)), tuple(out))


@dataclass(frozen=True)
class FormationTerms:
    """The settlement under formations as the terms calibration.py works on:
    ``coefficients(values)`` (k,) times the bases of ``terms`` (k, sleepers, times), mm.

    * li-selig: one block of the model's terms per group of sleepers on one formation, the
      formation's soil parameters in place of the model's, its bases zero outside the group; a
      fitted or sampled ``a_scale`` (and the loaded area) scales every group, the formation's
      own soil parameters are not varied.
    * a ballast model: the model's own terms over every sleeper, and one more basis, the
      formation's li-selig subgrade settlement (li-selig's defaults with the formation's soil
      parameters; 0 where no formation), with the fixed coefficient 1: neither calibrated nor
      sampled, but part of the settlement, of its D1 SD and of the mean the random part grows
      with.
    """

    model: ForecastModel
    p: np.ndarray  # the model's driver pressures (runs, sleepers)
    subgrade_kPa: np.ndarray  # (runs, sleepers)
    groups: tuple[tuple[Mapping | None, np.ndarray], ...]  # (soil params or None, sleepers)

    @property
    def own(self) -> bool:
        """Whether the model is the subgrade model itself (li-selig)."""
        return self.model.name == SUBGRADE_MODEL

    def coefficients(self, values: Mapping) -> np.ndarray:
        """The coefficients of :meth:`terms` for the model's parameter ``values``."""
        m = self.model
        if not self.own:
            return np.r_[np.asarray(m.coefficients(values), dtype=float), 1.0]
        return np.concatenate(
            [
                np.asarray(m.coefficients(values if soil is None else {**values, **soil}))
                for soil, _ in self.groups
            ]
        )

    def terms(self, cycles: np.ndarray, values: Mapping) -> tuple[np.ndarray, np.ndarray]:
        """Coefficients (k,) and bases (k, sleepers, times) for (runs, times) ``cycles``."""
        m, n_sleepers, n_times = self.model, self.p.shape[1], cycles.shape[1]
        if not self.own:
            _, own = m.terms(self.p, cycles, values)
            sub = get_model(SUBGRADE_MODEL)
            extra = np.zeros((1, n_sleepers, n_times))
            for soil, idx in self.groups:
                if soil is not None:
                    extra[0, idx] = sub.settlement_mm(self.subgrade_kPa[:, idx], cycles, soil)
            return self.coefficients(values), np.concatenate([own, extra])
        blocks = []
        for soil, idx in self.groups:
            _, b = m.terms(self.p[:, idx], cycles, values if soil is None else {**values, **soil})
            full = np.zeros((b.shape[0], n_sleepers, n_times))
            full[:, idx] = b
            blocks.append(full)
        return self.coefficients(values), np.concatenate(blocks)

    def check(self, values: Mapping) -> list[str]:
        """The models' warnings, per group (the formation's li-selig on its own pressure)."""
        sub = get_model(SUBGRADE_MODEL)
        out: list[str] = []
        for soil, idx in self.groups:
            own_vals = values if soil is None or not self.own else {**values, **soil}
            out += self.model.check(self.p[:, idx], own_vals)
            if soil is not None and not self.own:
                out += sub.check(self.subgrade_kPa[:, idx], sub.params(soil))
        return list(dict.fromkeys(out))


def _soil(formation: Mapping) -> dict:
    return {k: formation[k] for k in SOIL_PARAMS}
