"""Request and response models of a line's calibrations (issue 22; docs/calibration.md). The
parameters a calibration may fit are trackvib.calibration.parameters' (one list)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from trackvib.calibration.parameters import PARAMETERS
from trackvib.service.core.schemas import DbId
from trackvib.service.jobs.schemas import JobStatus

Parameter = Literal[PARAMETERS]  # type: ignore[valid-type]
MAX_PARAMETERS = len(PARAMETERS)


class BoundsIn(BaseModel):
    """The range a fitted stiffness may take, N/m per rail seat."""

    model_config = ConfigDict(extra="forbid", strict=True)
    low: float = Field(..., gt=0, le=1e12, allow_inf_nan=False, description="N/m")
    high: float = Field(..., gt=0, le=1e12, allow_inf_nan=False, description="N/m")


class CalibrationIn(BaseModel):
    """A calibration of the line to one of its measurements."""

    model_config = ConfigDict(
        extra="forbid",
        json_schema_extra={
            "examples": [
                {
                    "measurement_id": 1,
                    "parameters": ["subgrade.stiffness_N_per_m", "pad.stiffness_N_per_m"],
                    "resolution_m": 10,
                }
            ]
        },
    )
    measurement_id: DbId = Field(..., description="A measurement of this line")
    parameters: list[Parameter] = Field(
        ...,
        min_length=1,
        max_length=MAX_PARAMETERS,
        description="What to fit; a loaded deflection fits the first only (docs/calibration.md)",
    )
    resolution_m: (
        Annotated[float, Field(ge=1, le=1000, allow_inf_nan=False)] | Literal["section"]
    ) = Field(
        10.0,
        description="Segment length, m (1 to 1000), or 'section': one segment per line section",
    )
    bounds: dict[Parameter, BoundsIn] | None = Field(  # type: ignore[valid-type]
        None,
        description="Per parameter, the range of the fit, N/m (default: 1/50 to 50 "
        "times the line's median value, assumed)",
    )
    smoothing: float | None = Field(
        None,
        ge=0,
        le=1e6,
        allow_inf_nan=False,
        description="Weight of the penalty between neighbouring segments (default 1e-3, assumed)",
    )
    recording_id: DbId | None = Field(
        None,
        description="A recording of this line covering the measured stretch: the rail profile "
        "an axle_box_acceleration fit runs over (required for that kind, refused for a "
        "loaded_deflection)",
    )


class ParameterEstimateOut(BaseModel):
    value: float
    low_95: float
    high_95: float


class SegmentOut(BaseModel):
    start_m: float
    end_m: float
    parameters: dict[str, ParameterEstimateOut] = Field(..., description="N/m per rail seat")
    residual_rms: float | None = Field(
        ...,
        description="mm (a deflection) or m/s^2 (an acceleration); null on a segment without "
        "points",
    )


class NotIdentifiedOut(BaseModel):
    parameter: str
    reason: str


class SectionValueOut(BaseModel):
    id: str
    start_m: float
    end_m: float
    value: float = Field(..., description="N/m per rail seat (0: a rigid subgrade)")


class TrackCalibrationOut(BaseModel):
    """A calibration: what was asked, the job's status and progress, and once it succeeded
    the fitted segments, the curves and what the data could not identify."""

    id: int
    line_id: str
    line_version: int = Field(..., description="The line version calibrated")
    measurement_id: int
    job_id: int
    kind: str = Field(..., description="The measurement's kind")
    parameters: list[str]
    resolution_m: float | Literal["section"]
    bounds: dict[str, BoundsIn] | None
    smoothing: float | None
    status: JobStatus
    progress: float
    error: str | None
    fitted: list[str] = Field(..., description="The parameters fitted")
    not_identified: list[NotIdentifiedOut] = Field(
        ..., description="Requested parameters the measurement cannot tell apart, and why"
    )
    segments: list[SegmentOut] | None = Field(None, description="Null until it succeeded")
    curves: dict[str, list[float]] | None = Field(
        None, description="chainage_m and the measured, modelled and initial curves"
    )
    model: dict[str, Any] | None = None
    smoothing_used: dict[str, Any] | None = Field(None, description="weight and its source")
    fit: dict[str, Any] | None = None
    soft_spot: dict[str, Any] | None = Field(
        None,
        description="axle_box_acceleration: the fitted spot's centre_m, length_m and factor "
        "(each value, low_95, high_95) and the line's value of the spring there, N/m",
    )
    identifiability: str | None = Field(
        None, description="What the measurement kind can and cannot tell apart"
    )
    recording_id: int | None = Field(None, description="The recording the fit ran over")
    notes: list[str] = Field(default_factory=list)
    applied_versions: list[int] = Field(
        default_factory=list, description="Line versions written from it"
    )
    section_values: list[SectionValueOut] | None = Field(
        None,
        description="GET /calibrations/{id} only: each section of the calibrated version with "
        "its value of the fitted parameter as the solver ran it (the value the fit started from)",
    )
    created_by: str | None
    created_at: datetime
    finished_at: datetime | None


class ApplyIn(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    split: bool = Field(
        False,
        description="Cut sections at the segment boundaries (each piece its segment's value); "
        "default: each section takes the length-weighted value of its segments",
    )
    comment: str | None = Field(None, max_length=2000)
    dry_run: bool = Field(
        False, description="Answer what would change without writing (nothing stored, not audited)"
    )


class AppliedSectionOut(BaseModel):
    id: str
    start_m: float
    end_m: float
    from_section: str = Field(..., description="The section of the calibrated version it is")
    parameters: dict[str, dict[str, float | None]] = Field(
        ...,
        description="per parameter, N/m per rail seat: before (the section's own override, "
        "null: the line's track), current (as the solver ran it), after (null: a piece beyond "
        "the segments, unchanged)",
    )
    calibrated_m: float = Field(..., description="Length of it the segments covered, m")


class ApplyOut(BaseModel):
    calibration_id: int
    line_id: str
    version: int = Field(
        ..., description="The new line version (with dry_run: the one it would write)"
    )
    split: bool
    dry_run: bool = Field(False, description="True: nothing was written")
    sections: list[AppliedSectionOut] = Field(..., description="The sections changed")
    unchanged: list[str] = Field(..., description="Sections the calibration did not reach")
