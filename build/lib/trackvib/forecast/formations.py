"""Formations: the soil under the ballast, one source for the solver's support stiffness and
the forecast's soil parameters (issue 21 item 1).

A formation is ``{"preset"?, "soil", "static_strength_kPa", "layer_thickness_m",
"stiffness_N_per_m"}``. A preset (``FORMATIONS``) fills every field from a typical range of
undrained strength and of Young's modulus of that soil; the fields given beside it win. A line
has one formation, each section may override it (:func:`resolve_formation`). The solver reads
``stiffness_N_per_m`` as the subgrade spring of one rail seat, the forecast reads ``soil``,
``static_strength_kPa`` and ``layer_thickness_m`` as Li & Selig's parameters.

**Static strength** (Li & Selig's sigma_s): the unconfined compressive strength of a clay,
``q_u = 2 c_u`` (undrained, phi = 0; the textbook relation, e.g. Terzaghi, Peck & Mesri 1996;
section and page not verified).

**Stiffness of one rail seat from the modulus**: Winkler's modulus of subgrade reaction of a
loaded area of width ``B_f``, ``k_s = E_s / (B_f (1 - nu**2))`` (Vesic 1961 as simplified in
Bowles, *Foundation Analysis and Design*, 5th ed. 1996; section, equation and page not
verified), times the area the rail seat loads at the formation ``A_f = B_f L_f``:

    stiffness_N_per_m = k_s A_f = E_s L_f / (1 - nu**2)

``B_f x L_f`` is the sleeper's rail-seat area spread through the ballast (the solver's own
``subgrade_area_m2``, eq. 21 of the seed): for the zhai-2004 track (0.275 m x 0.95 m, 0.45 m of
ballast at 35 deg) ``L_f = 0.95 + 2 x 0.45 x tan 35 deg = 1.580 m`` (assumed for every preset;
a formation under another track can give its own ``stiffness_N_per_m``); ``nu = 0.4``
(assumed). The zhai-2004 preset's own subgrade, 7.75e7 N/m, is then E_s = 41 MPa: a firm clay.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from trackvib.forecast.errors import ForecastError
from trackvib.forecast.models.li_selig import SOILS

FIELDS = ("soil", "static_strength_kPa", "layer_thickness_m", "stiffness_N_per_m")
POISSON_RATIO = 0.4  # assumed, every preset
FORMATION_LENGTH_M = 0.95 + 2 * 0.45 * math.tan(math.radians(35.0))  # zhai-2004, assumed
LAYER_THICKNESS_M = 2.0  # assumed, every preset (the li-selig default)

EN_ISO_14688_2 = (
    "EN ISO 14688-2:2004 Geotechnical investigation and testing - Identification and "
    "classification of soil - Part 2: Principles for a classification, clause 5.3, Table 5 "
    "(undrained shear strength c_u of fine soils: low 20-40, medium 40-75, high 75-150 kPa; "
    "extremely low < 10 and very low 10-20 kPa recalled), clause and table as BS 5930 (2015) "
    "cites them, its soft 20-40, firm 40-75, stiff 75-150 kPa the same ranges; page not "
    "verified. The 2004 edition is withdrawn, replaced by EN ISO 14688-2:2018 (ISO "
    "14688-2:2017), whose table number and page were not verified"
)
USACE_1990 = (
    "US Army Corps of Engineers (1990) EM 1110-1-1904 Engineering and Design: Settlement "
    "Analysis, 30 September 1990, Appendix D (Elastic Parameters), Table D-3, p. D-5 (page read "
    "from a text copy of the manual): typical elastic moduli E_s in tsf, very soft clay 5-50, "
    "soft clay 50-200, medium clay 200-500, stiff clay, silty clay 500-1000, loose sand 100-250, "
    "dense sand 250-1000 (1 tsf = 95.76 kPa)"
)
OBRZUD_TRUTY_2012 = (
    "Obrzud, R. and Truty, A. (2012) The hardening soil model - a practical guidebook, Z Soil.PC "
    "100701 report, revised 31.01.2012, typical Young's moduli of cohesive soils by USCS "
    "(compiled from Kezdi 1974 and Prat et al. 1995: ML silts with slight plasticity, medium "
    "10-15, stiff to very stiff 15-40 MPa; OH organic clays 0.5-4 MPa), as quoted by "
    "geotechdata.info 'Soil Young's modulus'; table number and page not verified"
)
BOWLES_1996 = (
    "Bowles, J.E. (1996) Foundation Analysis and Design, 5th ed., McGraw-Hill, its section on the "
    "modulus of subgrade reaction: k_s = E_s / (B (1 - nu^2)), Vesic's (1961) formula in its "
    "simplified form; section, equation and page not verified"
)
ROSE_SAND = "ROSE (Deltares), its Li & Selig model gives sands the ML parameters (read, not copied)"
TSF_KPA = 95.76  # 1 short ton-force per square foot in kPa


@dataclass(frozen=True)
class FormationPreset:
    """A typical formation: ranges from its sources, the values their geometric means."""

    name: str
    label: str
    soil: str  # Li & Selig soil type (li_selig.SOILS)
    soil_source: str
    undrained_strength_range_kPa: tuple[float, float]
    strength_source: str
    modulus_range_MPa: tuple[float, float]
    modulus_source: str

    @property
    def static_strength_range_kPa(self) -> tuple[float, float]:
        lo, hi = self.undrained_strength_range_kPa
        return (2.0 * lo, 2.0 * hi)

    @property
    def static_strength_kPa(self) -> float:
        return round(math.sqrt(math.prod(self.static_strength_range_kPa)), 1)

    @property
    def modulus_MPa(self) -> float:
        return round(math.sqrt(math.prod(self.modulus_range_MPa)), 2)

    @property
    def stiffness_range_N_per_m(self) -> tuple[float, float]:
        lo, hi = self.modulus_range_MPa
        return (stiffness_from_modulus(lo * 1e6), stiffness_from_modulus(hi * 1e6))

    def values(self) -> dict[str, float | str]:
        """The formation this preset gives (every field)."""
        return {
            "soil": self.soil,
            "static_strength_kPa": self.static_strength_kPa,
            "layer_thickness_m": LAYER_THICKNESS_M,
            "stiffness_N_per_m": round(stiffness_from_modulus(self.modulus_MPa * 1e6), -3),
        }

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "label": self.label,
            **self.values(),
            "undrained_strength_range_kPa": list(self.undrained_strength_range_kPa),
            "static_strength_range_kPa": list(self.static_strength_range_kPa),
            "modulus_MPa": self.modulus_MPa,
            "modulus_range_MPa": [round(v, 3) for v in self.modulus_range_MPa],
            "stiffness_range_N_per_m": [round(v, -3) for v in self.stiffness_range_N_per_m],
            "sources": {
                "soil": self.soil_source,
                "static_strength_kPa": f"2 x the undrained strength (q_u = 2 c_u) at the geometric "
                f"mean of the range (the mean: assumed) of {self.strength_source}",
                "layer_thickness_m": "assumed (2 m, the li-selig default)",
                "stiffness_N_per_m": f"E_s L_f / (1 - nu^2) ({BOWLES_1996}; L_f = "
                f"{FORMATION_LENGTH_M:.3f} m and nu = {POISSON_RATIO} assumed) with E_s the "
                f"geometric mean (assumed) of the range of {self.modulus_source}",
            },
        }


def stiffness_from_modulus(modulus_Pa: float) -> float:
    """Subgrade spring of one rail seat, N/m: ``E_s L_f / (1 - nu**2)`` (module docstring)."""
    return modulus_Pa * FORMATION_LENGTH_M / (1.0 - POISSON_RATIO**2)


def _tsf(lo: float, hi: float) -> tuple[float, float]:
    return (lo * TSF_KPA / 1e3, hi * TSF_KPA / 1e3)


_PRESETS = (
    FormationPreset(
        "peat",
        "Peat",
        "CH",
        "assumed (Li & Selig 1996 have no organic soil; the most plastic type, CH)",
        (5.0, 20.0),
        f"assumed (peat is not a fine soil of {EN_ISO_14688_2}; the range spans its 'extremely "
        "low' and 'very low' classes)",
        (0.5, 4.0),
        f"the OH organic clays of {OBRZUD_TRUTY_2012} (peat taken as an organic clay: assumed)",
    ),
    FormationPreset(
        "soft-clay",
        "Soft clay",
        "CH",
        "assumed (a soft clay taken as high plasticity, CH)",
        (20.0, 40.0),
        f"'low' (BS 5930 soft) in {EN_ISO_14688_2}",
        _tsf(50.0, 200.0),
        f"'soft clay' in {USACE_1990}",
    ),
    FormationPreset(
        "firm-clay",
        "Firm clay",
        "CL",
        "assumed (low plasticity clay, CL, the li-selig default)",
        (40.0, 75.0),
        f"'medium' (BS 5930 firm) in {EN_ISO_14688_2}",
        _tsf(200.0, 500.0),
        f"'medium clay' in {USACE_1990}",
    ),
    FormationPreset(
        "stiff-clay",
        "Stiff clay",
        "CL",
        "assumed (low plasticity clay, CL)",
        (75.0, 150.0),
        f"'high' (BS 5930 stiff) in {EN_ISO_14688_2}",
        _tsf(500.0, 1000.0),
        f"'stiff clay, silty clay' in {USACE_1990}",
    ),
    FormationPreset(
        "silt",
        "Silt",
        "ML",
        "Li & Selig (1996) ML, low plasticity silt",
        (20.0, 75.0),
        f"assumed ('low' to 'medium' of {EN_ISO_14688_2})",
        (10.0, 40.0),
        f"the ML silts with slight plasticity, medium (10-15) and stiff to very stiff (15-40), of "
        f"{OBRZUD_TRUTY_2012}",
    ),
    FormationPreset(
        "sand",
        "Sand",
        "ML",
        f"{ROSE_SAND}; Li & Selig (1996) fit fine-grained soils only",
        (75.0, 300.0),
        "assumed (a sand has no undrained strength; a medium-dense sand carries the formation "
        "stress far from failure: an equivalent 150-600 kPa compressive strength, assumed)",
        _tsf(100.0, 1000.0),
        f"'loose sand' to 'dense sand' in {USACE_1990}",
    ),
)
FORMATIONS: dict[str, FormationPreset] = {p.name: p for p in _PRESETS}


def formations_to_dict() -> dict:
    """``{"items": [preset...], "fields", "stiffness_formula", "sources"}`` for
    GET /api/v1/formations."""
    return {
        "items": [p.to_dict() for p in FORMATIONS.values()],
        "fields": list(FIELDS),
        "soils": list(SOILS),
        "stiffness_formula": (
            f"stiffness_N_per_m = E_s L_f / (1 - nu^2), L_f = {FORMATION_LENGTH_M:.3f} m "
            f"(zhai-2004 rail seat spread through the ballast, assumed), nu = {POISSON_RATIO} "
            "(assumed); from k_s = E_s / (B_f (1 - nu^2)) times A_f = B_f L_f"
        ),
        "sources": [EN_ISO_14688_2, USACE_1990, OBRZUD_TRUTY_2012, BOWLES_1996, ROSE_SAND],
    }


def resolve_formation(
    line: Mapping | None, section: Mapping | None = None
) -> dict[str, float | str | None] | None:
    """The formation in effect on a section: the line's, then the section's preset (if any),
    then the section's own fields. None when neither gives one. ForecastError (loc
    ``["formation", field]``) when a field is missing, i.e. no preset and the field not given."""
    if not line and not section:
        return None
    out: dict[str, float | str | None] = {"preset": None}
    for part in (line or {}, section or {}):
        preset = part.get("preset")
        if preset is not None:
            if preset not in FORMATIONS:
                raise ForecastError(
                    [
                        {
                            "loc": ["formation", "preset"],
                            "msg": f"unknown formation {preset!r}; one of {', '.join(FORMATIONS)}",
                        }
                    ]
                )
            out.update(FORMATIONS[preset].values(), preset=preset)
        out.update({k: part[k] for k in FIELDS if part.get(k) is not None})
    missing = [k for k in FIELDS if out.get(k) is None]
    if missing:
        raise ForecastError(
            [
                {"loc": ["formation", k], "msg": f"{k} is needed (or a preset that gives it)"}
                for k in missing
            ]
        )
    return out


def formation_warnings(formation: Mapping) -> list[str]:
    """Why a formation's stiffness contradicts its strength, or []: the stiffness is checked
    against the modulus range of its preset, or (without a preset) of every preset whose
    static strength range holds its strength; a strength outside its preset's range too."""
    k = float(formation["stiffness_N_per_m"])
    s = float(formation["static_strength_kPa"])
    name = formation.get("preset")
    if name:
        presets = [FORMATIONS[name]]
        lo, hi = presets[0].static_strength_range_kPa
        out = (
            []
            if lo <= s <= hi
            else [f"static_strength_kPa {s:g} is outside the {name} range {lo:g}-{hi:g} kPa"]
        )
    else:
        presets = [
            p
            for p in FORMATIONS.values()
            if p.static_strength_range_kPa[0] <= s <= p.static_strength_range_kPa[1]
        ]
        out = []
    if not presets:
        return out
    if any(p.stiffness_range_N_per_m[0] <= k <= p.stiffness_range_N_per_m[1] for p in presets):
        return out
    ranges = ", ".join(
        f"{p.name} {p.stiffness_range_N_per_m[0]:.3g}-{p.stiffness_range_N_per_m[1]:.3g} N/m"
        for p in presets
    )
    return [
        *out,
        f"stiffness_N_per_m {k:.3g} contradicts the strength (static_strength_kPa {s:g}): "
        f"a formation of that strength has {ranges} (modulus range of its source); the solver "
        "would use a support that soil cannot give",
    ]
