"""Pydantic models of the jobs and scenarios routes: a job, its result, histories and cost (request
models carry examples for the OpenAPI schema)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import (
    AliasChoices,
    BaseModel,
    ConfigDict,
    Field,
    GetCoreSchemaHandler,
    GetJsonSchemaHandler,
    create_model,
    field_validator,
)

from trackvib.service.core.models import JOB_KINDS
from trackvib.service.jobs.lifecycle import JOB_STATUSES
from trackvib.service.limits.schemas import AlertLevel
from trackvib.solver.outputs import OUTPUTS

JobStatus = Literal[JOB_STATUSES]  # type: ignore[valid-type]  # defined in jobs.lifecycle
JobKind = Literal[JOB_KINDS]  # type: ignore[valid-type]  # defined in core.models

SCENARIO_EXAMPLE: dict[str, Any] = {
    "vehicle": {"type": "moving_load", "loads_kN": [100], "offsets_m": [0]},
    "track": "zhai-2004",
    "track_length_m": 30,
    "sections": [
        {"id": "S1", "label": "approach", "start_m": 0, "end_m": 15},
        {
            "id": "S2",
            "label": "soft spot",
            "start_m": 15,
            "end_m": 30,
            "track": {"ballast": {"stiffness_N_per_m": 2.0e7}},
        },
    ],
    "speed_kmh": 50,
    "duration_s": 0.2,
    "time_step_s": 2e-4,
}


class _SolverScenario:
    """Marks a scenario field: validated as a plain JSON object (the solver parses it and
    reports its own field-level reasons, so the 422s stay the solver's), and published in the
    JSON schema as the solver's pydantic ``Scenario`` model, a component with its defect union
    (whatever shape ``trackvib.solver.Scenario`` has)."""

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any, handler: GetCoreSchemaHandler) -> Any:
        return handler(source)

    @classmethod
    def __get_pydantic_json_schema__(cls, schema: Any, handler: GetJsonSchemaHandler) -> Any:
        try:
            from trackvib.service.core import solver_adapter

            model = solver_adapter.solver().Scenario
        except Exception:  # no solver installed: an open object, as before
            return handler(schema)
        return handler(model.__pydantic_core_schema__)


ScenarioJSON = Annotated[dict[str, Any], _SolverScenario]


# ---- scenarios ---------------------------------------------------------------------------


class CostOut(BaseModel):
    dofs: int
    steps: int
    expected_seconds: float
    expected_peak_memory_MB: float | None = None
    result_size_MB: float | None = None


class CalibrationOut(BaseModel):
    factor: float = Field(
        description="measured wall seconds per second the cost model predicts, on one worker"
    )
    jobs: int = Field(description="recent succeeded jobs it was measured on (0: factor 1)")
    basis: str


class ValidateOut(BaseModel):
    scenario: ScenarioJSON = Field(..., description="The scenario, normalised by the solver")
    cost: CostOut
    expected_wall_seconds: float = Field(
        description="cost.expected_seconds times calibration.factor: the wall time to expect"
    )
    calibration: CalibrationOut
    max_expected_seconds: float
    max_job_memory_MB: float | None = None
    max_result_MB: float | None = None


# ---- jobs --------------------------------------------------------------------------------


class JobCreate(BaseModel):
    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        json_schema_extra={
            "examples": [{"scenario": SCENARIO_EXAMPLE, "limit_set": "default", "label": "demo"}]
        },
    )
    scenario: ScenarioJSON = Field(..., description="A scenario (components: Scenario).")
    limit_set: str | None = Field(None, max_length=100, description="Default: the default set.")
    label: str | None = Field(None, max_length=200)


class NotAssessedOut(BaseModel):
    section_id: str
    covered_from_m: float | None = Field(None, description="Start of the covered stretch, m")
    covered_to_m: float | None = Field(None, description="End of the covered stretch, m")
    text: str = Field(..., description='e.g. "S9 (covered up to 76.7 m)"')


class SectionNotAssessedOut(NotAssessedOut):
    # the job whose check it was; None for a recording's geometry check (recording_id)
    job_id: int | None
    recording_id: int | None = None


class JobOut(BaseModel):
    # built from a JobRow: JobOut.model_validate(row)
    model_config = ConfigDict(from_attributes=True)

    id: int
    status: JobStatus
    progress: float
    label: str | None
    limit_set: str = Field(validation_alias=AliasChoices("limit_set", "limit_set_name"))
    limit_set_version: int | None = Field(
        None, description="Version of the limit set the job's checks were made against"
    )
    sections: list[str]
    study_id: int | None = Field(None, description="The line study this job is a window of")
    window_index: int | None = None
    run_index: int | None = None
    attempts: int
    max_attempts: int
    cancel_requested: bool
    error: str | None
    worker_id: str | None = Field(
        ..., description='Who holds the running job: "host:pid" of an embedded worker'
    )
    worker_pid: int | None = Field(..., description="Process id from a host:pid worker_id")
    lease_expires_at: datetime | None = Field(
        None,
        description="A running job belongs to its worker until then (renewed by the "
        "worker's heartbeat)",
    )
    stalled: bool = Field(
        False,
        description="The job's worker stopped renewing its lease (it died, e.g. while "
        "the storage was down): status is shown as queued, and the job is requeued as soon as "
        "the database can be written",
    )
    expected_seconds: float | None
    submitted_by: str | None = Field(None, description="User who submitted the job")
    kind: JobKind = Field(
        "simulation",
        description="What the job runs: a simulation of its scenario, or a calibration "
        "(GET /calibrations/{id}; no scenario)",
    )
    scenario_id: int | None = Field(..., description="Null for a calibration job")
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    elapsed_s: float | None
    worst_level: AlertLevel | None = Field(
        None, description="Highest level reached by the job's checks (null: none, or no result)"
    )
    not_assessed: list[NotAssessedOut] = Field(
        default_factory=list,
        description="Sections the run did not load over their whole length (never OK): "
        "their checks have assessed = false and no level",
    )

    @field_validator("sections", mode="before")
    @classmethod
    def _section_ids(cls, value: Any) -> Any:
        return [getattr(s, "section_id", s) for s in value]

    @field_validator("progress", mode="before")
    @classmethod
    def _round_progress(cls, value: Any) -> Any:
        return round(float(value or 0.0), 4)


class JobDetail(JobOut):
    scenario: ScenarioJSON | None = Field(..., description="Null for a calibration job")
    expected_wall_seconds: float | None = Field(
        None,
        description="expected_seconds times calibration.factor (measured on the service's "
        "recent succeeded jobs at the time of asking, as POST /scenarios/validate serves it): "
        "the wall time to expect, s; null without a model estimate",
    )
    calibration: CalibrationOut | None = None

    @field_validator("scenario", mode="before")
    @classmethod
    def _scenario_data(cls, value: Any) -> Any:
        return getattr(value, "data", value)  # a ScenarioRow


class CheckOut(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    job_id: int | None = Field(None, description="None: a recording's check")
    section_id: str
    quantity: str
    unit: str
    direction: Literal["above", "below"]
    value: float | None
    limits: dict[str, Any]
    level: AlertLevel | None
    assessed: bool = Field(
        True,
        description="False: no wheel load covered the whole section; level is null, the "
        "value is the unchecked maximum, and the check is never a pass",
    )
    covered_from_m: float | None = None
    covered_to_m: float | None = None
    recording_id: int | None = Field(None, description="The recording checked (no job)")
    study_id: int | None = Field(None, description="The line study (None: an ad-hoc job)")
    line_id: str | None = Field(None, description="The line (None: an ad-hoc job's section)")
    run: int | None = Field(
        None,
        validation_alias=AliasChoices("run_index", "run"),
        description="Index of the study's run (vehicle and speed)",
    )
    chainage_m: float | None = Field(None, description="Chainage of the worst value, m")
    note: str
    created_at: datetime


def _output_values(where: str, summary: bool = False) -> dict[str, Any]:
    """One optional number per solver output (solver/outputs.py) under its result key, with
    the chainage where a section's was reached; ``summary``: only those the summary reports."""
    fields: dict[str, Any] = {}
    for o in OUTPUTS:
        if o.key is None or (summary and not o.summary):
            continue
        doc = f"{o.label}, {o.unit}, {where} ({o.extreme}imum)"
        fields[o.key] = (float | None, Field(None, description=doc))
        if o.at and not summary:
            fields[o.at] = (float | None, Field(None, description=f"Chainage of {o.key}, m"))
    return fields


_RESULT_CONFIG = ConfigDict(extra="allow")  # the solver may report more than is listed here

_SUMMARY_FIELDS: dict[str, Any] = {
    "static_wheel_loads_kN": (list[float], Field(default_factory=list, description="Per wheel")),
    "contact_loss": (bool | None, None),
}
_SECTION_FIELDS: dict[str, Any] = {
    "id": (str, ...),
    "label": (str | None, None),
    "start_m": (float | None, None),
    "end_m": (float | None, None),
    "contact_loss": (bool | None, None),
    "assessed": (bool, Field(True, description="Every wheel passed over the whole section")),
    "covered_from_m": (float | None, Field(None, description="Start of the covered stretch, m")),
    "covered_to_m": (float | None, Field(None, description="End of the covered stretch, m")),
    "coverage_note": (str | None, None),
}

ResultSummary: type[BaseModel] = create_model(
    "ResultSummary",
    __config__=_RESULT_CONFIG,
    __doc__="Extremes of the whole run (the threshold quantities under their result keys).",
    **(_SUMMARY_FIELDS | _output_values("over the run", summary=True)),
)

ResultSection: type[BaseModel] = create_model(
    "ResultSection",
    __config__=_RESULT_CONFIG,
    __doc__="Extremes in one section; forces while a wheel was inside it (null: none entered). "
    "A section not assessed (no wheel passed all of it) is never OK.",
    **(_SECTION_FIELDS | _output_values("in the section")),
)


class MovingWindowInfo(BaseModel):
    """The moving window of a run: how many segments (each factorises its own active stretch),
    the step-weighted share of the track's DOFs integrated, the largest active block."""

    model_config = _RESULT_CONFIG
    segments: int
    active_share: float
    largest_active_dofs: int


class RunInfo(BaseModel):
    """How the run went (figures of the solve, the step it used, warnings)."""

    model_config = _RESULT_CONFIG
    steps: int | None = None
    dofs: int | None = None
    solve_wall_s: float | None = None
    setup_wall_s: float | None = None
    steps_per_second: float | None = None
    newton_iterations_max: int | None = None
    newton_iterations_mean: float | None = None
    time_step_s: float | None = None
    duration_s: float | None = None
    output_interval_s: float | None = None
    moving_window: MovingWindowInfo | None = Field(
        None, description="the window that moved with the train; null: the whole track"
    )
    warnings: list[str] = Field(default_factory=list)


class ResultOut(BaseModel):
    job_id: int
    summary: ResultSummary  # type: ignore[valid-type]
    sections: list[ResultSection]  # type: ignore[valid-type]
    checks: list[CheckOut]
    not_assessed: list[NotAssessedOut] = Field(default_factory=list)
    run: RunInfo
    inputs: dict[str, Any] = Field(
        default_factory=dict,
        description="Resolved inputs: track length, sleeper positions, sections, irregularity, "
        "defects",
    )


class HistoryChannel(BaseModel):
    name: str
    time_s: list[float | None]
    values: list[float | None]
    points_in: int
    decimated: bool


class HistoriesOut(BaseModel):
    job_id: int
    max_points: int
    available_channels: list[str]
    items: list[HistoryChannel]
    total: int


# ---- sections and alerts -----------------------------------------------------------------


class JobRef(BaseModel):
    id: int
    status: JobStatus
    label: str | None
    created_at: datetime
