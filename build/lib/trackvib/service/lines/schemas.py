"""Pydantic models of the lines routes (issue 11) and of a line's sections as GeoJSON."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from trackvib.forecast.formations import FORMATIONS
from trackvib.forecast.models.li_selig import SOILS

ID_PATTERN = r"^[A-Za-z0-9_.:\-]+$"  # as the solver's section ids
LINE_EXAMPLE: dict[str, Any] = {
    "id": "L1",
    "name": "Example line",
    "description": "two sections, the second on a soft embankment",
    "track": "zhai-2004",
    "sections": [
        {"id": "A", "label": "cutting", "start_m": 0, "end_m": 600},
        {
            "id": "B",
            "label": "soft embankment",
            "start_m": 600,
            "end_m": 1000,
            "track": {"ballast": {"stiffness_N_per_m": 2.0e7}},
        },
    ],
}


FormationPresetName = Literal[tuple(FORMATIONS)]  # type: ignore[valid-type]  # forecast.formations
SoilType = Literal[tuple(SOILS)]  # type: ignore[valid-type]  # Li & Selig's soil types


class FormationIn(BaseModel):
    """The soil under the ballast: a preset (GET /api/v1/formations) and/or its fields; the
    fields given win over the preset's. Sets the solver's subgrade stiffness and the
    forecast's soil parameters (docs/forecast.md, Formations)."""

    model_config = ConfigDict(extra="forbid", strict=True)
    preset: FormationPresetName | None = Field(None, description="A formation preset name")
    soil: SoilType | None = Field(None, description="Li & Selig soil type (USCS)")
    static_strength_kPa: float | None = Field(
        None, gt=0, le=10000, allow_inf_nan=False, description="Static strength sigma_s, kPa"
    )
    layer_thickness_m: float | None = Field(
        None, gt=0, le=50, allow_inf_nan=False, description="Fine-grained layer thickness, m"
    )
    stiffness_N_per_m: float | None = Field(
        None,
        gt=0,
        le=1e11,
        allow_inf_nan=False,
        description="Subgrade spring of one rail seat, N/m (the solver's subgrade stiffness)",
    )


class LineSectionIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    id: str = Field(..., min_length=1, max_length=64, pattern=ID_PATTERN)
    label: str = Field("", max_length=200)
    start_m: float = Field(..., ge=0, allow_inf_nan=False, description="Chainage, m")
    end_m: float = Field(..., gt=0, allow_inf_nan=False, description="Chainage, m")
    track: dict[str, Any] = Field(
        default_factory=dict, description="Track overrides (the solver's TrackOverrides)"
    )
    formation: FormationIn | None = Field(
        None, description="This section's formation, over the line's (null: the line's)"
    )


class LineGeometry(BaseModel):
    """A GeoJSON LineString in WGS84 (RFC 7946) placed along the chainage: ``start_m`` (the
    first vertex's chainage; default the first section's start) or ``chainage_m`` per vertex
    (linear referencing)."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "type": "LineString",
                    "coordinates": [[4.35, 50.85], [4.3585, 50.85]],
                    "start_m": 0,
                }
            ]
        },
    )
    type: Literal["LineString"]
    coordinates: list[list[Annotated[float, Field(allow_inf_nan=False)]]] = Field(
        ...,
        min_length=2,
        max_length=50_000,
        description="[longitude, latitude] or [longitude, latitude, altitude], degrees WGS84",
    )
    start_m: float | None = Field(
        None, allow_inf_nan=False, description="Chainage of the first vertex, m"
    )
    chainage_m: list[Annotated[float, Field(allow_inf_nan=False)]] | None = Field(
        None, description="Chainage of each vertex, m, increasing (instead of start_m)"
    )
    bbox: list[float] | None = Field(None, description="RFC 7946 bounding box (not kept)")


class LineIn(BaseModel):
    model_config = ConfigDict(
        extra="forbid", strict=True, json_schema_extra={"examples": [LINE_EXAMPLE]}
    )
    id: str | None = Field(
        None,
        min_length=1,
        max_length=64,
        pattern=ID_PATTERN,
        description="Required on POST; on PUT optional but must match the path",
    )
    name: str = Field(..., min_length=1, max_length=200)
    description: str = Field("", max_length=4000)
    track: str | dict[str, Any] = Field(
        "zhai-2004", description="A track preset name or a TrackSpec object"
    )
    sections: list[LineSectionIn] = Field(
        default_factory=list,
        max_length=2000,
        description="Sorted by chainage, not overlapping (gaps allowed), ids unique",
    )
    geometry: LineGeometry | None = Field(
        None,
        description="The line on the map: its length (geodesic, WGS84) within 1 % of the "
        "sections' range unless chainage_m is given per vertex; not crossing itself",
    )
    formation: FormationIn | None = Field(
        None, description="The line's formation (null: the track's own subgrade, no soil)"
    )


class LineSectionOut(BaseModel):
    id: str
    label: str
    start_m: float
    end_m: float
    track: dict[str, Any]
    formation: dict[str, Any] | None = Field(None, description="The section's own, as sent")
    formation_effective: dict[str, Any] | None = Field(
        None, description="The formation in effect: the line's with the section's over it"
    )
    warnings: list[str] = Field(
        default_factory=list,
        description="E.g. a stiffness that contradicts the formation's strength range",
    )


class FormationsOut(BaseModel):
    items: list[dict[str, Any]]
    fields: list[str]
    soils: list[str]
    stiffness_formula: str
    sources: list[str]


class LineOut(BaseModel):
    id: str
    name: str
    description: str
    version: int = Field(..., description="1 for a new line, +1 per PUT")
    track: str | dict[str, Any]
    formation: dict[str, Any] | None = Field(None, description="The line's formation")
    calibration_id: int | None = Field(
        None,
        description="The calibration this version was written from (POST /calibrations/{id}/apply; "
        "null: not calibrated)",
    )
    sections: list[LineSectionOut]
    geometry: dict[str, Any] | None = Field(
        None, description="The LineString with start_m or chainage_m (null: not on the map)"
    )
    start_m: float | None = Field(None, description="First section start, m (null: none)")
    end_m: float | None = Field(None, description="Last section end, m (null: none)")
    created_at: datetime
    updated_at: datetime = Field(..., description="When this version was saved")
    created_by: str | None = Field(None, description="Who created the line")
    recordings: int = Field(0, description="Recordings of the line (all versions)")
    archived: bool = Field(False, description="Archived: hidden from the list, no new study")
    archived_at: datetime | None = Field(None, description="When it was archived (null: not)")
    archived_by: str | None = Field(None, description="Who archived it")


class LineVersionItem(BaseModel):
    version: int
    created_at: datetime
    created_by: str | None
    sections: int = Field(..., description="Number of sections in that version")
    calibration_id: int | None = Field(
        None,
        description="The calibration this version was written from (POST /calibrations/{id}/apply; "
        "null: not calibrated)",
    )


class LineVersionsOut(BaseModel):
    items: list[LineVersionItem]


class LineStringOut(BaseModel):
    type: Literal["LineString"]
    coordinates: list[list[float]] = Field(..., description="[longitude, latitude], degrees")


class SectionFeatureOut(BaseModel):
    type: Literal["Feature"]
    id: str = Field(..., description="The section id")
    geometry: LineStringOut | None = Field(
        ..., description="The section cut from the line (null: outside the line's chainages)"
    )
    properties: dict[str, Any] = Field(
        ...,
        description="section_id, label, start_m, end_m, km_from, km_to (km+m), study_id, "
        "worst_level (the study's), assessed, alerts (the study's, each id, quantity, level, "
        "status, value, limit, unit, run_index, chainage_m), forecast_id and the forecast's "
        "years_to_<level> (with its band fields, e.g. years_to_<level>_p10, when it has them)",
    )


class SectionsGeoJsonOut(BaseModel):
    """A GeoJSON FeatureCollection (RFC 7946), one LineString Feature per line section."""

    type: Literal["FeatureCollection"]
    line_id: str
    line_version: int
    features: list[SectionFeatureOut]
