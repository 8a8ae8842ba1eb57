"""Settlement forecast: accumulation models, traffic, measured trends, level-crossing dates.

A pure package beside the solver (no web, no database, no queue). Units SI unless the name
says otherwise (``_mm``, ``_kPa``, ``_kN``, ``mgt`` = million gross tonnes). Bad input raises
``ForecastError`` whose ``errors`` are ``{"loc", "msg"}`` items (``loc`` names the field).

API::

    MODELS: dict[str, ForecastModel]          # the one registry: "shenton", "li-selig"
    models_to_dict() -> {"items": [spec]}      # for GET /api/v1/forecast-models
    get_model(name) -> ForecastModel           # .spec (ModelSpec), .params(overrides),
        # .settlement_mm(pressure (runs, sleepers), cycles (runs, times), params)
        #   -> settlement (sleepers, times), mm
    pressures_from_envelope(runs, quantity) -> (chainage_m, values (runs, sleepers))
        # from GET /studies/{id}/envelope's "runs", all put on run 0's chainage
    parse_traffic(entries, runs) -> tuple[TrafficEntry]
    annual_traffic(entries, axle_load_kN) -> tuple[RunTraffic]
        # RunTraffic: run, trains_per_day, axles_per_train, axle_load_kN, passages_per_year,
        #   cycles_per_year, train_mass_t, mgt_per_year
    forecast_sections(model, *, chainage_m, ballast_pressure_kPa=None, subgrade_pressure_kPa=None,
                      traffic, axle_load_kN, years, sections, limits, recorded_sd_mm=None,
                      params=None, steps_per_year=12, band_filter=None) -> Forecast
        # Forecast: model, params, years, chainage_m, settlement_mm (sleepers, times), traffic,
        #   mgt_per_year, items (SectionForecast), warnings; .to_dict(),
        #   .profiles_to_dict(every_years=1.0) (settlement along the chainage per year)
        # SectionForecast.to_dict(): section_id, start_m, end_m, sleepers, years,
        #   mean_settlement_mm, max_settlement_mm, max_differential_settlement_mm,
        #   sd_settlement_mm, recorded_sd_mm, longitudinal_level_sd_mm,
        #   years_to_<level> for each level of ``limits`` (years_to_alert, ...)
    differential_settlement_mm(chainage_m, settlement_mm, base_m=3.0)
    crossing_time(t, values, limit) -> float | None
    fit_trend(x, sd_mm, kind="linear" | "exponential", x_unit="MGT") -> TrendFit
        # .predict(x), .crossing(limit), .band(limit, ...), .to_dict(); fit_trends both kinds
    compare(section_id, fit, years, modelled_sd_mm, limits, x_now, x_per_year,
            modelled_band=None) -> Comparison
        # years, measured_sd_mm, modelled_sd_mm, difference_mm, years_to per level of each
        # with its band (years_to_<level>_p10/_p50/_p90; measured_band_note when none)

``limits`` is the limit set's ``longitudinal_level_sd_mm`` rule as ``{level: value | None}``
in the limit set's level order; this package never lists the levels itself. See
docs/forecast.md for the models, their sources and the methods.
"""

from trackvib.forecast.crossing import crossing_time, years_to_levels
from trackvib.forecast.errors import ForecastError
from trackvib.forecast.inputs import pressures_from_envelope
from trackvib.forecast.models import (
    MODELS,
    ForecastModel,
    ModelSpec,
    Parameter,
    get_model,
    models_to_dict,
)
from trackvib.forecast.section import (
    Forecast,
    Section,
    SectionForecast,
    differential_settlement_mm,
    forecast_sections,
)
from trackvib.forecast.traffic import (
    RunTraffic,
    TrafficEntry,
    annual_traffic,
    parse_traffic,
    total_mgt_per_year,
)
from trackvib.forecast.trend import (
    Comparison,
    TrendFit,
    compare,
    fit_trend,
    fit_trends,
    years_to_limit,
)

__all__ = [
    "MODELS",
    "Comparison",
    "Forecast",
    "ForecastError",
    "ForecastModel",
    "ModelSpec",
    "Parameter",
    "RunTraffic",
    "Section",
    "SectionForecast",
    "TrafficEntry",
    "TrendFit",
    "annual_traffic",
    "compare",
    "crossing_time",
    "differential_settlement_mm",
    "fit_trend",
    "fit_trends",
    "forecast_sections",
    "get_model",
    "models_to_dict",
    "parse_traffic",
    "pressures_from_envelope",
    "total_mgt_per_year",
    "years_to_levels",
    "years_to_limit",
]
