"""Request and response models of ``/api/v1/studies`` (names per issue 11's contract)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    create_model,
    field_validator,
    model_validator,
)

from trackvib.service.core import solver_adapter
from trackvib.service.core.schemas import DbId
from trackvib.service.jobs.schemas import CalibrationOut, JobStatus, _output_values
from trackvib.service.limits.schemas import AlertLevel

SPECTRA = solver_adapter.spectrum_names()
RUN_IN_PROFILES, DEFAULT_RUN_IN_PROFILE = solver_adapter.run_in_profiles()
RunInProfile = Literal[RUN_IN_PROFILES]  # type: ignore[valid-type]
MAX_RUNS = 10
SUPPORT_PARAMETERS, DISTRIBUTIONS = solver_adapter.support_variability()
SupportParameter = Literal[SUPPORT_PARAMETERS]  # type: ignore[valid-type]
Distribution = Literal[DISTRIBUTIONS]  # type: ignore[valid-type]
MAX_SAMPLES = 1000  # Monte Carlo samples of one study (assumed; TRACKVIB_MAX_STUDY_JOBS bounds it)
IRREGULARITY_VARIABILITY = ("resample", "none")

STUDY_EXAMPLE: dict[str, Any] = {
    "line_id": "L1",
    "from_m": 0,
    "to_m": 1000,
    "irregularity": {"spectrum": "fra-5", "seed": 1},
    "runs": [
        {"vehicle": "manchester-coach", "speed_kmh": 120},
        {"vehicle": "cc2600", "speed_kmh": 80},
    ],
    "limit_set": "default",
}


class _In(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RunIn(_In):
    """One train of a study: a vehicle (preset name or vehicle spec) at a constant speed."""

    vehicle: str | dict[str, Any] = Field(description="vehicle preset name or vehicle object")
    speed_kmh: Annotated[float, Field(gt=0, le=500, allow_inf_nan=False)]
    label: str | None = Field(None, max_length=100)


class StudyIrregularity(_In):
    """A random profile along the line's chainage (used when no recording is given)."""

    spectrum: str = Field(description=f"one of {', '.join(SPECTRA)}")
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0

    @model_validator(mode="after")
    def _known(self):
        if self.spectrum not in SPECTRA:
            raise ValueError(f"unknown spectrum {self.spectrum!r}; known: {', '.join(SPECTRA)}")
        return self


class StudyTrafficIn(_In):
    """How often one of the study's runs passes (issue 13's forecast reads it)."""

    run: Annotated[int, Field(ge=0, lt=MAX_RUNS)]
    trains_per_day: Annotated[float, Field(gt=0, le=2000, allow_inf_nan=False)]
    axles_per_train: Annotated[int, Field(ge=1, le=400)]


class SupportVariabilityIn(_In):
    """A random field along the chainage on one seat spring (docs/study.md)."""

    parameter: SupportParameter = Field(description="the seat spring varied")
    distribution: Distribution = "lognormal"
    cov: Annotated[float, Field(ge=0, le=2, allow_inf_nan=False)] = Field(
        description="coefficient of variation of the factor on the parameter, -"
    )
    correlation_length_m: Annotated[float, Field(gt=0, le=1e5, allow_inf_nan=False)] = Field(
        description="length of the exponential correlation of the log of the factor, m"
    )


class VariabilityIn(_In):
    """What varies from one Monte Carlo sample to the next (docs/study.md)."""

    irregularity: Literal[IRREGULARITY_VARIABILITY] | None = Field(  # type: ignore[valid-type]
        None,
        description="resample: a new realisation of the study's spectrum per sample (the "
        "default with a spectrum); none: the same rail in every sample (the only choice "
        "with a recording)",
    )
    support: list[SupportVariabilityIn] = Field(default_factory=list, max_length=3)
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = Field(
        0, description="the study's seed; each sample's seed derives from it (recorded)"
    )

    @field_validator("support")
    @classmethod
    def _once_each(cls, v: list[SupportVariabilityIn]) -> list[SupportVariabilityIn]:
        names = [s.parameter for s in v]
        if len(set(names)) != len(names):
            raise ValueError("each parameter may be varied once")
        return v


class StudyCreate(_In):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [STUDY_EXAMPLE]})

    line_id: str = Field(min_length=1, max_length=64)
    line_version: DbId | None = Field(None, description="default: latest")
    from_m: Annotated[float, Field(ge=-1e7, le=1e7, allow_inf_nan=False)]
    to_m: Annotated[float, Field(ge=-1e7, le=1e7, allow_inf_nan=False)]
    recording_id: DbId | None = None
    run_in_profile: RunInProfile | None = Field(
        None,
        description=(
            "with a recording: the rail profile where a window's run-in or run-out reaches "
            f"beyond it ({' or '.join(RUN_IN_PROFILES)}; default {DEFAULT_RUN_IN_PROFILE}); "
            "docs/study.md"
        ),
    )
    irregularity: StudyIrregularity | None = Field(
        None, description="a random profile when there is no recording; none: smooth rail"
    )
    runs: list[RunIn] = Field(min_length=1, max_length=MAX_RUNS)
    limit_set: str | None = Field(None, max_length=100, description="default: the default set")
    label: str | None = Field(None, max_length=200)
    window_m: Annotated[float, Field(ge=20, le=2000, allow_inf_nan=False)] | None = Field(
        None, description="length of each window's own stretch, m; default chosen by the planner"
    )
    traffic: list[StudyTrafficIn] | None = None
    variability: VariabilityIn | None = Field(
        None, description="what varies between samples; needed with samples above 1"
    )
    samples: Annotated[int, Field(ge=1, le=MAX_SAMPLES)] = Field(
        1,
        description="Monte Carlo samples besides the deterministic run (1: the deterministic "
        "study alone); each is one set of window jobs",
    )
    sample: Annotated[int, Field(ge=1, le=MAX_SAMPLES)] | None = Field(
        None,
        description="re-run this one sample (1..samples) of the same variability alone: the "
        "study's values are then that sample's",
    )

    @field_validator("samples")
    @classmethod
    def _samples_vary(cls, value: int, info: ValidationInfo) -> int:
        if value > 1 and info.data.get("variability") is None:
            raise ValueError("samples above 1 need a variability: nothing would vary")
        return value

    @field_validator("sample")
    @classmethod
    def _one_of_the_samples(cls, value: int | None, info: ValidationInfo) -> int | None:
        if value is None:
            return value
        if info.data.get("variability") is None:
            raise ValueError("a sample re-run needs the variability it was drawn with")
        samples = info.data.get("samples")
        if isinstance(samples, int) and value > samples:
            raise ValueError(f"sample {value} is not one of the study's {samples} samples")
        return value

    @field_validator("run_in_profile")
    @classmethod
    def _with_a_recording(cls, value: str | None, info: ValidationInfo) -> str | None:
        if value is not None and info.data.get("recording_id") is None:
            raise ValueError("run_in_profile applies to a recording: give a recording_id too")
        return value

    @model_validator(mode="after")
    def _checks(self):
        if not self.to_m > self.from_m:
            raise ValueError("to_m must be greater than from_m")
        if self.recording_id is not None and self.irregularity is not None:
            raise ValueError("give a recording_id or an irregularity, not both")
        v = self.variability
        if v is not None and v.irregularity == "resample" and self.irregularity is None:
            raise ValueError(
                "variability.irregularity resample needs a spectrum (irregularity); with a "
                "recording only none is offered (a short-wave component is not built yet)"
            )
        resample = self.irregularity is not None and (v is None or v.irregularity != "none")
        if v is not None and not v.support and not resample:
            raise ValueError(
                "the variability varies nothing: give support fields, or a spectrum "
                "(irregularity) with variability.irregularity resample"
            )
        for t in self.traffic or []:
            if t.run >= len(self.runs):
                raise ValueError(f"traffic names run {t.run}; the study has {len(self.runs)} runs")
        return self


class ProgressOut(BaseModel):
    done: int
    total: int
    failed: int
    fraction: float


class MarginsOut(BaseModel):
    run_in_m: float
    run_out_m: float
    basis: str


class StretchOut(BaseModel):
    start_m: float
    end_m: float


UNMEASURED = (
    "stretches of the windows' run-ins and run-outs beyond the recording, m, where the "
    "run_in_profile stood in for measured geometry (never inside a studied section)"
)


class WindowOut(BaseModel):
    window: int
    run: int
    sample: int = Field(0, description="its Monte Carlo sample (0: the deterministic one)")
    from_m: float
    to_m: float
    model_from_m: float
    model_to_m: float
    job_id: int | None
    status: JobStatus
    progress: float
    error: str | None = None
    unmeasured_stretches: list[StretchOut] = Field(default_factory=list, description=UNMEASURED)


class FailedWindowOut(BaseModel):
    window: int
    run: int
    job_id: int | None
    error: str | None


class TimingOut(BaseModel):
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None
    elapsed_s: float | None = Field(
        description="since the first window started: to the end, or to now while it runs"
    )
    remaining_s: float | None = Field(
        description="time left at the measured rate: elapsed_s per window done times the "
        "windows not done (null before the first has finished; 0 once over)"
    )
    solver_s: float = Field(description="sum of the windows' solve wall times, s")


class RunOut(BaseModel):
    run: int
    vehicle: str | dict[str, Any]
    speed_kmh: float
    label: str


class StudyOut(BaseModel):
    id: int
    line_id: str
    line_version: int
    calibration_id: int | None = Field(
        None,
        description="The calibration its line version was written from (issue 22; null: "
        "the version was not calibrated)",
    )
    from_m: float
    to_m: float
    requested_from_m: float
    requested_to_m: float
    recording_id: int | None
    recorded_on: str | None
    run_in_profile: str | None = Field(description="beyond the recording (None: no recording)")
    unmeasured_stretches: list[StretchOut] = Field(description=UNMEASURED)
    irregularity: dict[str, Any] | None
    runs: list[RunOut]
    traffic: list[dict[str, Any]] | None
    label: str | None
    limit_set: str
    limit_set_version: int | None
    window_m: float
    margins: MarginsOut
    samples: int = Field(1, description="Monte Carlo samples besides the deterministic run")
    variability: dict[str, Any] | None = Field(
        None,
        description="the variability asked for, each sample's seed (sample_seeds), the "
        "re-run sample (sample) and the exceedance probability used",
    )
    status: JobStatus
    error: str | None
    progress: ProgressOut
    failed_windows: list[FailedWindowOut]
    worst_level: AlertLevel | None
    not_assessed: list[str] = Field(description="ids of the line sections not assessed")
    timing: TimingOut
    model_version: str | None
    submitted_by: str | None


class StudyDetail(StudyOut):
    windows: list[WindowOut]


class EstimateOut(BaseModel):
    windows: int
    jobs: int
    expected_seconds: float = Field(
        description="estimated wall time on this service's workers: the cost model's times "
        "the calibration factor, spread over the workers"
    )
    solver_seconds: float = Field(description="sum of the windows' modelled solve times, s")
    calibration: CalibrationOut
    wave_jobs: int = Field(
        description="most window jobs of studies in the queue at a time; the rest wait held "
        "and enter as earlier ones start (half of TRACKVIB_MAX_QUEUED_JOBS)"
    )
    workers: int
    samples: int = Field(description="sets of window jobs: the deterministic one and samples")
    margins: MarginsOut
    from_m: float
    to_m: float
    run_in_profile: str | None = Field(description="beyond the recording (None: no recording)")
    unmeasured_stretches: list[StretchOut] = Field(description=UNMEASURED)


class ExceedanceOut(BaseModel):
    p: float = Field(description="share of the samples reaching the level's limit, -")
    std_error: float = Field(description="Monte Carlo standard error sqrt(p (1 - p) / n), -")
    limit: float = Field(description="the level's limit, in the quantity's unit")


class QuantityStatisticsOut(BaseModel):
    n: int = Field(description="samples with a value")
    mean: float | None
    std: float | None = Field(description="sample standard deviation (n - 1)")
    p5: float | None = Field(
        None, description="5th percentile (null in a study settled before it was served)"
    )
    p50: float | None
    p95: float | None
    p99: float | None = Field(description="percentiles: linear between order statistics")
    p_exceed: dict[str, ExceedanceOut] = Field(description="per level of the limit set")
    values: list[float | None] = Field(description="per sample 1..N (null: no value)")


class _SectionRun(BaseModel):
    model_config = ConfigDict(extra="allow")

    run: int
    vehicle: str | dict[str, Any]
    speed_kmh: float
    assessed: bool
    level: AlertLevel | None
    checks: list[dict[str, Any]]
    sample: int | None = Field(
        None, description="the sample the values are of (0: deterministic); null: one sample"
    )
    statistics: dict[str, QuantityStatisticsOut] = Field(
        default_factory=dict, description="per quantity, over samples 1..N (samples > 1)"
    )
    probabilistic_level: AlertLevel | None = Field(
        None, description="the worst level whose p_exceed reaches the exceedance probability"
    )


# one run's part of a line section: the stitched value of every solver output (solver/outputs.py,
# as a result section's) and its chainage, beside the run, its checks and its level
SectionRunOut: type[BaseModel] = create_model(
    "SectionRunOut",
    __base__=_SectionRun,
    **_output_values("in the line section on this run"),
)


class StudySectionOut(BaseModel):
    section_id: str
    label: str
    start_m: float
    end_m: float
    assessed: bool
    worst_level: AlertLevel | None
    probabilistic_level: AlertLevel | None = Field(
        None, description="the worst of the runs' probabilistic levels"
    )
    runs: list[SectionRunOut]  # type: ignore[valid-type]
    values: dict[str, float | None] = Field(
        default_factory=dict,
        description="Worst of the runs per result quantity of GET /quantities (by its name, in "
        "its unit): the largest for a limit from above, the smallest for one from below",
    )
    coverage_note: str = Field(
        "",
        description='"assessed", or "not assessed: " and per run "not reached" or "partly covered"',
    )


class StudySectionsOut(BaseModel):
    study_id: int
    line_id: str
    status: JobStatus
    items: list[StudySectionOut]


class EnvelopeRunOut(BaseModel):
    run: int
    vehicle: str | dict[str, Any]
    speed_kmh: float
    chainage_m: list[float]
    values: list[float | None]


class EnvelopeOut(BaseModel):
    study_id: int
    quantity: str
    unit: str
    runs: list[EnvelopeRunOut]


class ReportLinkOut(BaseModel):
    url: str = Field(
        ..., description="The report's path with its read-only key: opens with no header"
    )
    expires_at: datetime | None = Field(None, description="When the key expires (null: no key)")


class HistoryItemOut(BaseModel):
    study_id: int
    label: str | None
    status: JobStatus
    recording_id: int | None
    recorded_on: str | None
    line_version: int
    created_at: datetime
    assessed: bool
    worst_level: AlertLevel | None
    runs: list[SectionRunOut]  # type: ignore[valid-type]


class SectionHistoryOut(BaseModel):
    line_id: str
    section_id: str
    items: list[HistoryItemOut]
