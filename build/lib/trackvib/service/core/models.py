"""SQLAlchemy 2 typed ORM models. The Alembic revision in migrations/ creates the same tables."""

from __future__ import annotations

from datetime import UTC, date, datetime
from typing import Any, ClassVar

from sqlalchemy import (
    JSON,
    Boolean,
    Date,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
    true,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship
from sqlalchemy.types import TypeDecorator

# What a job runs (JobRow.kind): a simulation of its scenario, or a calibration to a measurement.
JOB_KINDS: tuple[str, ...] = ("simulation", "calibration")

# Job and alert statuses are defined once, in trackvib.service.jobs.lifecycle and
# trackvib.service.alerts.lifecycle; levels in trackvib.service.limits.checks.


def utcnow() -> datetime:
    return datetime.now(UTC)


class UtcDateTime(TypeDecorator):
    """A timezone-aware UTC datetime. SQLite hands datetimes back naive: they are UTC."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_result_value(self, value: datetime | None, dialect) -> datetime | None:
        if value is not None and value.tzinfo is None:
            return value.replace(tzinfo=UTC)
        return value


class Base(DeclarativeBase):
    type_annotation_map: ClassVar[dict] = {dict[str, Any]: JSON, list[Any]: JSON}


class ScenarioRow(Base):
    __tablename__ = "scenarios"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    data: Mapped[dict[str, Any]] = mapped_column(JSON)
    dofs: Mapped[int | None] = mapped_column(Integer)
    steps: Mapped[int | None] = mapped_column(Integer)
    expected_seconds: Mapped[float | None] = mapped_column(Float)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class LimitSetRow(Base):
    __tablename__ = "limit_sets"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    description: Mapped[str] = mapped_column(Text, default="")
    quantities: Mapped[dict[str, Any]] = mapped_column(JSON)
    sources: Mapped[list[Any]] = mapped_column(JSON, default=list)
    # a probabilistic study's alert rule: p_exceed at or above it raises the level (None:
    # the assumed default, service/studies/statistics.py DEFAULT_EXCEEDANCE_PROBABILITY)
    exceedance_probability: Mapped[float | None] = mapped_column(Float)
    is_default: Mapped[bool] = mapped_column(Boolean, default=False)
    # 1 for a new set, +1 per replace; each version is kept in limit_set_versions
    version: Mapped[int] = mapped_column(Integer, default=1, server_default="1")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow, onupdate=utcnow)


class JobRow(Base):
    __tablename__ = "jobs"
    __table_args__ = (Index("ix_jobs_status_created", "status", "created_at"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    # what the job runs (JOB_KINDS): a simulation of its scenario, or a calibration (its row in
    # calibrations, service/calibrations/run.py; no scenario)
    kind: Mapped[str] = mapped_column(String(16), default="simulation", server_default="simulation")
    scenario_id: Mapped[int | None] = mapped_column(ForeignKey("scenarios.id", ondelete="RESTRICT"))
    limit_set_name: Mapped[str] = mapped_column(String(100))
    limits: Mapped[dict[str, Any]] = mapped_column(JSON)  # snapshot of the limit set at submit
    # the version of that limit set the snapshot (and so the job's checks) came from
    limit_set_version: Mapped[int | None] = mapped_column(Integer)
    label: Mapped[str | None] = mapped_column(String(200), index=True)
    status: Mapped[str] = mapped_column(String(16), default="queued")
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    max_attempts: Mapped[int] = mapped_column(Integer, default=3)
    cancel_requested: Mapped[bool] = mapped_column(Boolean, default=False)
    cancel_requested_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    error: Mapped[str | None] = mapped_column(Text)
    # who holds a running job: "host:pid" for an embedded worker (later a Celery task id)
    worker_id: Mapped[str | None] = mapped_column(String(200))
    # a running job belongs to its worker only until then; the worker's heartbeat renews it
    lease_expires_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    # the user name of the principal that submitted the job (None: before auth, or auth off)
    submitted_by: Mapped[str | None] = mapped_column(String(100), index=True)
    expected_seconds: Mapped[float | None] = mapped_column(Float)
    # a window of a line study (None: an ad-hoc job): which study, window and run
    study_id: Mapped[int | None] = mapped_column(
        ForeignKey("studies.id", ondelete="CASCADE"), index=True
    )
    window_index: Mapped[int | None] = mapped_column(Integer)
    run_index: Mapped[int | None] = mapped_column(Integer)
    # the Monte Carlo sample of a probabilistic study (0: the deterministic one; None before)
    sample_index: Mapped[int | None] = mapped_column(Integer)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    started_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    finished_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow, onupdate=utcnow)

    # loaded on access, not with the job: a window's scenario carries its stretch of the
    # recording (about 85 kB of JSON at 0.25 m), and a study's views and settling read all of
    # its jobs (a 100 km study: 8.5 MB of JSON decoded per poll when this was a join)
    scenario: Mapped[ScenarioRow | None] = relationship()
    sections: Mapped[list[JobSectionRow]] = relationship(
        cascade="all, delete-orphan", passive_deletes=True, lazy="selectin"
    )

    @property
    def worker_pid(self) -> int | None:
        """The process id of a "host:pid" worker identity (None for other identities)."""
        _, sep, pid = (self.worker_id or "").rpartition(":")
        return int(pid) if sep and pid.isdigit() else None

    @property
    def elapsed_s(self) -> float | None:
        """Seconds from start to finish (to now while running); None before the start."""
        if self.started_at is None:
            return None
        return ((self.finished_at or utcnow()) - self.started_at).total_seconds()


class JobSectionRow(Base):
    """Section ids a job covers (from the scenario, then from the result)."""

    __tablename__ = "job_sections"
    __table_args__ = (UniqueConstraint("job_id", "section_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), index=True)
    section_id: Mapped[str] = mapped_column(String(100), index=True)
    label: Mapped[str] = mapped_column(String(200), default="")


class ResultRow(Base):
    """A job's result. Histories and envelopes are float32 arrays, zlib-compressed, with a
    JSON index of channel -> [offset, length] into the decompressed array."""

    __tablename__ = "results"

    job_id: Mapped[int] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"), primary_key=True)
    summary: Mapped[dict[str, Any]] = mapped_column(JSON)
    sections: Mapped[list[Any]] = mapped_column(JSON)
    run: Mapped[dict[str, Any]] = mapped_column(JSON)
    inputs: Mapped[bytes] = mapped_column(LargeBinary)
    envelopes: Mapped[bytes] = mapped_column(LargeBinary)
    envelopes_index: Mapped[dict[str, Any]] = mapped_column(JSON)
    histories: Mapped[bytes] = mapped_column(LargeBinary)
    histories_index: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class CheckRow(Base):
    __tablename__ = "checks"
    __table_args__ = (Index("ix_checks_section_created", "section_id", "created_at"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    # the job checked; None for a recording's geometry check (recording_id)
    job_id: Mapped[int | None] = mapped_column(
        ForeignKey("jobs.id", ondelete="CASCADE"), index=True
    )
    section_id: Mapped[str] = mapped_column(String(100))
    quantity: Mapped[str] = mapped_column(String(64))
    unit: Mapped[str] = mapped_column(String(16))
    direction: Mapped[str] = mapped_column(String(8))
    value: Mapped[float | None] = mapped_column(Float)
    limits: Mapped[dict[str, Any]] = mapped_column(JSON)
    level: Mapped[str | None] = mapped_column(String(20))
    note: Mapped[str] = mapped_column(Text, default="")
    # False: the run did not load the whole section; level is then null and no alert is raised
    assessed: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())
    covered_from_m: Mapped[float | None] = mapped_column(Float)
    covered_to_m: Mapped[float | None] = mapped_column(Float)
    # a line study's check/alert: its study, line, run (index into the study's runs) and the
    # chainage of the worst value; all None for an ad-hoc job's
    study_id: Mapped[int | None] = mapped_column(
        ForeignKey("studies.id", ondelete="CASCADE"), index=True
    )
    line_id: Mapped[str | None] = mapped_column(String(64), index=True)
    run_index: Mapped[int | None] = mapped_column(Integer)
    chainage_m: Mapped[float | None] = mapped_column(Float)
    # a recording's geometry check (EN 13848, on upload): its recording and line
    recording_id: Mapped[int | None] = mapped_column(
        ForeignKey("recordings.id", ondelete="CASCADE"), index=True
    )
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class AlertRow(Base):
    __tablename__ = "alerts"
    __table_args__ = (Index("ix_alerts_section_status", "section_id", "status"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    # the job that raised it; None for a recording's geometry alert (recording_id)
    job_id: Mapped[int | None] = mapped_column(
        ForeignKey("jobs.id", ondelete="CASCADE"), index=True
    )
    check_id: Mapped[int] = mapped_column(ForeignKey("checks.id", ondelete="CASCADE"))
    section_id: Mapped[str] = mapped_column(String(100))
    quantity: Mapped[str] = mapped_column(String(64))
    level: Mapped[str] = mapped_column(String(20))
    value: Mapped[float | None] = mapped_column(Float)
    limit: Mapped[float | None] = mapped_column(Float)
    unit: Mapped[str] = mapped_column(String(16))
    message: Mapped[str] = mapped_column(Text)
    status: Mapped[str] = mapped_column(String(16), default="open")
    # a line study's check/alert: its study, line, run (index into the study's runs) and the
    # chainage of the worst value; all None for an ad-hoc job's
    study_id: Mapped[int | None] = mapped_column(
        ForeignKey("studies.id", ondelete="CASCADE"), index=True
    )
    line_id: Mapped[str | None] = mapped_column(String(64), index=True)
    run_index: Mapped[int | None] = mapped_column(Integer)
    chainage_m: Mapped[float | None] = mapped_column(Float)
    # a recording's geometry alert: its recording (its date is ``recorded_on``)
    recording_id: Mapped[int | None] = mapped_column(
        ForeignKey("recordings.id", ondelete="CASCADE"), index=True
    )
    recording: Mapped[RecordingRow | None] = relationship(lazy="joined")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    acknowledged_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    acknowledged_by: Mapped[str | None] = mapped_column(String(200))
    comment: Mapped[str | None] = mapped_column(Text)  # both comments, one per line
    acknowledge_comment: Mapped[str | None] = mapped_column(Text)
    resolve_comment: Mapped[str | None] = mapped_column(Text)
    resolved_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    resolved_by: Mapped[str | None] = mapped_column(String(200))

    @property
    def recorded_on(self) -> date | None:
        """The date of the recording that raised it (None: not a recording's alert)."""
        return None if self.recording is None else self.recording.recorded_on


class ServiceHeartbeatRow(Base):
    """One row per service instance name, upserted by /health to prove the database can be
    written (a real commit, not a read)."""

    __tablename__ = "service_heartbeats"

    name: Mapped[str] = mapped_column(String(50), primary_key=True)
    pid: Mapped[int] = mapped_column(Integer)
    host: Mapped[str] = mapped_column(String(200))
    beat_at: Mapped[datetime] = mapped_column(UtcDateTime())


class UserRow(Base):
    """A person or a tool. ``password_hash`` is argon2 (None: token-only user, cannot log in)."""

    __tablename__ = "users"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    role: Mapped[str] = mapped_column(String(16))
    password_hash: Mapped[str | None] = mapped_column(String(200))
    disabled: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class TokenRow(Base):
    """An API or login token, stored as the SHA-256 of its value (see auth/hashing.py)."""

    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id", ondelete="CASCADE"), index=True)
    name: Mapped[str] = mapped_column(String(100))
    role: Mapped[str] = mapped_column(String(16))  # never above the user's role
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    last_used_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    expires_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    revoked_at: Mapped[datetime | None] = mapped_column(UtcDateTime())

    user: Mapped[UserRow] = relationship(lazy="joined")


class LimitSetVersionRow(Base):
    """One version of a limit set as it was saved (kept after the set is replaced or deleted)."""

    __tablename__ = "limit_set_versions"
    __table_args__ = (UniqueConstraint("limit_set_name", "version"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    limit_set_name: Mapped[str] = mapped_column(String(100), index=True)
    version: Mapped[int] = mapped_column(Integer)
    at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    user: Mapped[str | None] = mapped_column(String(100))
    description: Mapped[str] = mapped_column(Text, default="")
    sources: Mapped[list[Any]] = mapped_column(JSON, default=list)
    quantities: Mapped[dict[str, Any]] = mapped_column(JSON)
    exceedance_probability: Mapped[float | None] = mapped_column(Float)


class AuditEventRow(Base):
    """Who changed what, when: written in the same transaction as the change
    (service/audit/trail.py)."""

    __tablename__ = "audit_events"
    __table_args__ = (Index("ix_audit_target", "target_type", "target_id"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow, index=True)
    user: Mapped[str | None] = mapped_column(String(100))
    action: Mapped[str] = mapped_column(String(50), index=True)
    target_type: Mapped[str] = mapped_column(String(50))
    target_id: Mapped[str] = mapped_column(String(200))
    before: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    after: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    comment: Mapped[str | None] = mapped_column(Text)


class StudyRow(Base):
    """A line study: a chainage range of one line version, run by several trains, split into
    windows that run as jobs (JobRow.study_id). ``sections`` and the stitched ``envelopes``
    are written once, when the last window has finished (service/studies/finish.py)."""

    __tablename__ = "studies"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    line_id: Mapped[str] = mapped_column(String(64), index=True)
    line_version: Mapped[int] = mapped_column(Integer)
    from_m: Mapped[float] = mapped_column(Float)
    to_m: Mapped[float] = mapped_column(Float)
    recording_id: Mapped[int | None] = mapped_column(Integer, index=True)
    recorded_on: Mapped[str | None] = mapped_column(String(10))  # YYYY-MM-DD, copied
    irregularity: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    runs: Mapped[list[Any]] = mapped_column(JSON)  # [{"vehicle", "speed_kmh", "label"}]
    traffic: Mapped[list[Any] | None] = mapped_column(JSON)
    label: Mapped[str | None] = mapped_column(String(200))
    limit_set_name: Mapped[str] = mapped_column(String(100))
    limit_set_version: Mapped[int | None] = mapped_column(Integer)
    limits: Mapped[dict[str, Any]] = mapped_column(JSON)
    window_m: Mapped[float] = mapped_column(Float)
    margins: Mapped[dict[str, Any]] = mapped_column(JSON)
    windows: Mapped[list[Any]] = mapped_column(JSON)  # planned windows (chainages)
    # Monte Carlo samples besides the deterministic one (None or 1: a deterministic study)
    samples: Mapped[int | None] = mapped_column(Integer)
    # the variability, its seeds per sample and the exceedance probability (snapshot)
    variability: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    status: Mapped[str] = mapped_column(String(16), default="queued")
    error: Mapped[str | None] = mapped_column(Text)
    sections: Mapped[list[Any] | None] = mapped_column(JSON)
    envelopes: Mapped[bytes | None] = mapped_column(LargeBinary)
    envelopes_index: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    model_version: Mapped[str | None] = mapped_column(String(50))
    submitted_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    finished_at: Mapped[datetime | None] = mapped_column(UtcDateTime())

    jobs: Mapped[list[JobRow]] = relationship(
        cascade="all, delete-orphan",
        passive_deletes=True,
        lazy="select",
        order_by="JobRow.id",
    )


class LineRow(Base):
    """A railway line: its current version; every version's track and sections are kept in
    line_versions (results keep the version they ran on)."""

    __tablename__ = "lines"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    description: Mapped[str] = mapped_column(Text, default="")
    version: Mapped[int] = mapped_column(Integer, default=1)
    created_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow, onupdate=utcnow)
    # archived (by an admin): left out of the default list, no study nor change; null: in use
    archived_at: Mapped[datetime | None] = mapped_column(UtcDateTime())
    archived_by: Mapped[str | None] = mapped_column(String(100))


class LineVersionRow(Base):
    """One version of a line: name, track (preset name or TrackSpec dict) and sections."""

    __tablename__ = "line_versions"
    __table_args__ = (UniqueConstraint("line_id", "version"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    line_id: Mapped[str] = mapped_column(ForeignKey("lines.id", ondelete="CASCADE"), index=True)
    version: Mapped[int] = mapped_column(Integer)
    name: Mapped[str] = mapped_column(String(200))
    description: Mapped[str] = mapped_column(Text, default="")
    track: Mapped[Any] = mapped_column(JSON)
    sections: Mapped[list[Any]] = mapped_column(JSON)
    # the line on the map (issue 25): a GeoJSON LineString (WGS84) with start_m or chainage_m
    geometry: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    # the line's formation (forecast.formations; null: none); sections carry their own
    formation: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    # the calibration it was written from (POST /calibrations/{id}/apply, issue 22; null: not
    # calibrated); studies and forecasts on the version name it. No ON DELETE: a calibration a
    # version was written from is not deleted (DELETE /calibrations/{id} answers 409)
    calibration_id: Mapped[int | None] = mapped_column(ForeignKey("calibrations.id"))
    created_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class RecordingRow(Base):
    """A geometry recording of a line: metadata and the quality computed on upload. The
    profile arrays are in recording_profiles (read only by the profile route and studies)."""

    __tablename__ = "recordings"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    line_id: Mapped[str] = mapped_column(ForeignKey("lines.id", ondelete="CASCADE"), index=True)
    line_version: Mapped[int] = mapped_column(Integer)
    name: Mapped[str] = mapped_column(String(200))
    recorded_on: Mapped[date | None] = mapped_column(Date)
    from_m: Mapped[float] = mapped_column(Float)
    to_m: Mapped[float] = mapped_column(Float)
    samples: Mapped[int] = mapped_column(Integer)
    sample_interval_m: Mapped[float] = mapped_column(Float)
    columns: Mapped[list[Any]] = mapped_column(JSON)
    # the sign convention the upload declared (geometry.recording.SIGNS); the stored profile is
    # always in geometry.recording.STORED_SIGN (migration 0011)
    sign: Mapped[str] = mapped_column(
        String(16), default="down_negative", server_default="down_negative"
    )
    quality: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class RecordingProfileRow(Base):
    """A recording's arrays, stored once: float64 little-endian columns, zlib-compressed, in
    the order of ``columns`` (service/recordings/store.py packs and unpacks them)."""

    __tablename__ = "recording_profiles"

    recording_id: Mapped[int] = mapped_column(
        ForeignKey("recordings.id", ondelete="CASCADE"), primary_key=True
    )
    columns: Mapped[list[Any]] = mapped_column(JSON)
    samples: Mapped[int] = mapped_column(Integer)
    data: Mapped[bytes] = mapped_column(LargeBinary)


class ForecastRow(Base):
    """A settlement forecast of a finished study (issue 13, trackvib.forecast): the inputs
    (model, params, years, traffic), the per-section items, the measured trend beside the
    model and the settlement profiles per year, stored once when computed."""

    __tablename__ = "forecasts"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"), index=True)
    line_id: Mapped[str] = mapped_column(String(64), index=True)
    model: Mapped[str] = mapped_column(String(64))
    params: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    years: Mapped[float] = mapped_column(Float)
    traffic: Mapped[list[Any] | None] = mapped_column(JSON)
    # the recording whose SD the forecast starts from (the study's, else the line's newest)
    recording_id: Mapped[int | None] = mapped_column(Integer)
    recorded_on: Mapped[str | None] = mapped_column(String(10))  # YYYY-MM-DD
    status: Mapped[str] = mapped_column(String(16))
    error: Mapped[str | None] = mapped_column(Text)
    items: Mapped[list[Any] | None] = mapped_column(JSON)
    measured: Mapped[list[Any] | None] = mapped_column(JSON)
    profiles: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    warnings: Mapped[list[Any] | None] = mapped_column(JSON)
    # why there is no measured trend (e.g. the recordings share one date), else None
    measured_note: Mapped[str | None] = mapped_column(Text)
    mgt_per_year: Mapped[float | None] = mapped_column(Float)
    # issue 21: the calibration mode used and the hold-out check (None: fewer than 3 dates)
    calibrate: Mapped[str | None] = mapped_column(String(16))
    holdout: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)
    created_by: Mapped[str | None] = mapped_column(String(100))


class MeasurementRow(Base):
    """A measurement of a line for calibration (issue 22, trackvib.calibration): its kind,
    fields (axle load, speed, vehicle ...), extent, and its columns as float64 little-endian
    arrays, zlib-compressed in the order of ``columns`` (read only by the profile route and
    calibrations: deferred)."""

    __tablename__ = "measurements"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    line_id: Mapped[str] = mapped_column(ForeignKey("lines.id", ondelete="CASCADE"), index=True)
    line_version: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(32))
    name: Mapped[str] = mapped_column(String(200))
    measured_on: Mapped[date | None] = mapped_column(Date)
    fields: Mapped[dict[str, Any]] = mapped_column(JSON)
    from_m: Mapped[float] = mapped_column(Float)
    to_m: Mapped[float] = mapped_column(Float)
    samples: Mapped[int] = mapped_column(Integer)
    columns: Mapped[list[Any]] = mapped_column(JSON)
    data: Mapped[bytes] = mapped_column(LargeBinary, deferred=True)
    created_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)


class CalibrationRow(Base):
    """A calibration of a line version to one of its measurements (issue 22,
    trackvib.calibration): the request, the job that runs it (status and progress are the
    job's) and, once it succeeded, the fit (segments, curves, what was not identified). A
    measurement a calibration uses cannot be deleted; deleting the job deletes the calibration.
    ``applied_versions``: the line versions written from it (POST /calibrations/{id}/apply)."""

    __tablename__ = "calibrations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    line_id: Mapped[str] = mapped_column(ForeignKey("lines.id", ondelete="CASCADE"), index=True)
    line_version: Mapped[int] = mapped_column(Integer)
    measurement_id: Mapped[int] = mapped_column(
        ForeignKey("measurements.id", ondelete="RESTRICT"), index=True
    )
    job_id: Mapped[int] = mapped_column(
        ForeignKey("jobs.id", ondelete="CASCADE"), index=True, unique=True
    )
    request: Mapped[dict[str, Any]] = mapped_column(JSON)
    # what the worker fits on, fixed at submit: the track and sections as the solver runs them
    # (formations written as subgrade springs), the measurement's fields and the segment edges
    inputs: Mapped[dict[str, Any]] = mapped_column(JSON)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    applied_versions: Mapped[list[Any]] = mapped_column(JSON, default=list)
    created_by: Mapped[str | None] = mapped_column(String(100))
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), default=utcnow)

    job: Mapped[JobRow] = relationship(lazy="joined")
