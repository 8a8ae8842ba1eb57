"""Pydantic models of the recordings routes (issue 11): upload, quality, profile, comparison."""

from __future__ import annotations

from datetime import date, datetime
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

from trackvib.geometry.recording import DEFAULT_SIGN, SIGNS, STORED_SIGN
from trackvib.service.limits.schemas import AlertLevel

RecordingSign = Literal[tuple(SIGNS)]  # type: ignore[valid-type]  # defined in geometry
SIGN_DESCRIPTION = (
    "How the levels are signed: 'down_negative' (default: a dip is negative, as recording-car "
    "plots and EN 13848 show it) or 'down_positive' (a dip is positive). The recording is "
    f"stored in {STORED_SIGN!r}."
)


class RecordingIn(BaseModel):
    """A recording as JSON arrays (the same columns as the CSV upload)."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "name": "spring run",
                    "recorded_on": "2026-04-01",
                    "chainage_m": [0.0, 0.25, 0.5],
                    "longitudinal_level_mm": [0.0, 0.4, 0.7],
                }
            ]
        },
    )
    name: str = Field(..., min_length=1, max_length=200)
    recorded_on: date | None = None
    chainage_m: list[float] = Field(..., description="m, strictly increasing")
    longitudinal_level_mm: list[float] = Field(..., description="mm")
    longitudinal_level_right_mm: list[float] | None = Field(None, description="mm")
    sign: RecordingSign = Field(DEFAULT_SIGN, description=SIGN_DESCRIPTION)
    limit_set: str | None = Field(
        None, max_length=100, description="Limit set for the quality (default: the default)"
    )


class SdWindowOut(BaseModel):
    from_m: float
    to_m: float
    sd_mm: float
    level: AlertLevel | None
    checked: bool = Field(
        True, description="false: the limit set does not check the SD (its level is no OK)"
    )
    rail: str = "left"


class IsolatedDefectOut(BaseModel):
    chainage_m: float
    from_m: float
    to_m: float
    value_mm: float = Field(..., description="Mean-to-peak |D1|, mm")
    signed_mm: float = Field(..., description="D1 at the peak, mm (negative: a dip)")
    level: AlertLevel | None
    rail: str = "left"


class SectionQualityOut(BaseModel):
    section_id: str
    from_m: float = Field(..., description="Start of the stretch the recording covers, m")
    to_m: float = Field(..., description="End of the stretch the recording covers, m")
    max_sd_mm: float | None
    max_isolated_mm: float | None
    max_mco_62ft_mm: float | None = Field(
        None, description="Largest |mid-chord offset| of a 62 ft chord, either rail, mm"
    )
    max_mco_62ft_at_m: float | None = Field(None, description="Where it is, m")
    level: AlertLevel | None
    assessed: bool = Field(..., description="The recording covers the whole section")


class QualityOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    window_m: float
    limit_set: str
    limit_set_version: int | None
    worst_level: AlertLevel | None
    sd: list[SdWindowOut]
    isolated_defects: list[IsolatedDefectOut]
    sections: list[SectionQualityOut]


class RecordingOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)
    id: int
    line_id: str
    line_version: int
    name: str
    recorded_on: date | None
    from_m: float
    to_m: float
    samples: int
    sample_interval_m: float
    columns: list[str]
    sign: RecordingSign = Field(
        DEFAULT_SIGN,
        description=f"The convention the upload declared; the profile is stored in {STORED_SIGN!r}",
    )
    created_at: datetime
    created_by: str | None
    quality: QualityOut


class ProfileOut(BaseModel):
    model_config = ConfigDict(extra="allow")
    sign: RecordingSign = Field(
        STORED_SIGN, description="The convention of the levels: a dip is negative"
    )
    chainage_m: list[float]
    longitudinal_level_mm: list[float]
    d1_mm: list[float] = Field(..., description="D1-filtered longitudinal level, mm")
    longitudinal_level_right_mm: list[float] | None = None
    d1_right_mm: list[float] | None = None


class CompareRecordingOut(BaseModel):
    id: int
    name: str
    recorded_on: date | None
    from_m: float
    to_m: float
    sample_interval_m: float


class CompareWindowOut(BaseModel):
    from_m: float
    to_m: float
    sd_a_mm: float
    sd_b_mm: float
    difference_mm: float = Field(..., description="sd_b_mm - sd_a_mm")


class LargestDifferenceOut(BaseModel):
    chainage_m: float
    difference_mm: float


class CompareOut(BaseModel):
    """Two recordings of a line compared over their overlap (service/recordings/compare.py)."""

    line_id: str
    a: CompareRecordingOut
    b: CompareRecordingOut
    from_m: float = Field(..., description="start of the overlap, m")
    to_m: float = Field(..., description="end of the overlap, m")
    grid_step_m: float = Field(..., description="the common grid: the coarser sample interval")
    display_step_m: float = Field(
        ..., description="bucket of the thinning for display (grid_step_m: nothing thinned)"
    )
    decimation: str | None = Field(..., description="how the traces were thinned, or null")
    chainage_m: list[float]
    d1_a_mm: list[float]
    d1_b_mm: list[float]
    difference_mm: list[float] = Field(..., description="D1 of b minus D1 of a, mm")
    largest_difference: LargestDifferenceOut = Field(
        ..., description="the largest |b - a| on the full grid"
    )
    window_m: float
    sd: list[CompareWindowOut] = Field(..., description="SD per window, the same windows")
    filter: str
