"""Request and response models of a line's measurements (issue 22; docs/calibration.md).
The kinds and their columns are trackvib.calibration.parameters' (one list)."""

from __future__ import annotations

from datetime import date, datetime
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from trackvib.calibration.parameters import COLUMNS

MEASUREMENT_KINDS = tuple(COLUMNS)


class _MeasurementBase(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    name: str = Field(..., min_length=1, max_length=200)
    measured_on: date | None = None
    chainage_m: list[float] = Field(..., description="m, strictly increasing")


class LoadedDeflectionIn(_MeasurementBase):
    """A loaded deflection along the chainage under a known axle load."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [
                {
                    "kind": "loaded_deflection",
                    "name": "RSMV run",
                    "chainage_m": [0.0, 0.5, 1.0],
                    "deflection_mm": [0.71, 0.72, 0.70],
                    "axle_load_kN": 180.0,
                }
            ]
        },
    )
    kind: Literal["loaded_deflection"]
    deflection_mm: list[float] = Field(
        ..., description="rail deflection under the load, mm, down +"
    )
    axle_load_kN: float = Field(..., gt=0, le=1000, description="the measuring axle's load, kN")
    speed_kmh: float | None = Field(
        None, ge=0, le=500, description="the measuring speed; omitted: quasi-static"
    )


class AxleBoxAccelerationIn(_MeasurementBase):
    """Axle-box accelerations along the chainage of an in-service train."""

    kind: Literal["axle_box_acceleration"]
    acceleration_m_per_s2: list[float] = Field(..., description="vertical, m/s^2, up +")
    vehicle: str | dict[str, Any] = Field(..., description="a vehicle preset name or object")
    speed_kmh: float = Field(..., gt=0, le=500)
    wheel: int = Field(
        ..., ge=0, le=63, description="the wheel that carried the sensor, 0 = leading"
    )
    sample_interval_m: float | None = Field(None, gt=0, le=10)
    sample_rate_Hz: float | None = Field(None, gt=0, le=100_000)

    @model_validator(mode="after")
    def _one_sampling(self):
        if (self.sample_interval_m is None) == (self.sample_rate_Hz is None):
            raise ValueError("give exactly one of sample_interval_m or sample_rate_Hz")
        return self


MeasurementIn = Annotated[LoadedDeflectionIn | AxleBoxAccelerationIn, Field(discriminator="kind")]


class MeasurementOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)
    id: int
    line_id: str
    line_version: int
    kind: str
    name: str
    measured_on: date | None
    fields: dict[str, Any] = Field(..., description="the kind's fields as uploaded")
    from_m: float
    to_m: float
    samples: int
    columns: list[str]
    created_by: str | None
    created_at: datetime


class MeasurementProfileOut(BaseModel):
    kind: str
    chainage_m: list[float]
    values: dict[str, list[float]] = Field(..., description="each column but the chainage")


class KindFieldOut(BaseModel):
    name: str
    type: str = Field(..., description="number, integer or text")
    required: bool
    description: str | None = None


class KindCalibrationOut(BaseModel):
    """What the calibration form and drawing need of a kind (calibration/parameters.py)."""

    needs_recording: bool = Field(
        ..., description="A calibration of it needs recording_id (a recording of the line)"
    )
    measured_curve: str = Field(..., description="The key of the measured curve in `curves`")
    modelled_curve: str = Field(..., description="The key of the modelled curve in `curves`")
    residual: str = Field(..., description="The key of the residual RMS in `fit`")
    quantity: str = Field(..., description="The measured quantity, in words")
    sign: str | None = Field(..., description="Its sign convention (null: none declared)")
    unit: str = Field(..., description="Its unit, as shown (the curves' unit)")


class MeasurementKindOut(BaseModel):
    kind: str
    columns: list[str] = Field(..., description="the CSV's columns, the chainage first")
    fields: list[KindFieldOut] = Field(..., description="the upload's fields besides the columns")
    parameters: list[str] | None = Field(
        ..., description="what a calibration of this kind can fit (null: no fit implemented yet)"
    )
    calibration: KindCalibrationOut | None = Field(
        ..., description="how a calibration of this kind is asked for and drawn (null: no fit)"
    )


class MeasurementKindsOut(BaseModel):
    items: list[MeasurementKindOut]
    parameters: list[str] = Field(..., description="every parameter a calibration may name")
