"""Service settings, read from the environment in one place (prefix ``TRACKVIB_``)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, SettingsConfigDict

REPO_ROOT = Path(__file__).resolve().parents[4]
LOOPBACK_HOSTS = ("localhost", "127.0.0.1", "::1")
WILDCARD_BINDS = frozenset({"", "0.0.0.0", "::", "[::]"})


def _split_list(value: str) -> tuple[str, ...]:
    return tuple(item.strip() for item in value.split(",") if item.strip())


class Settings(BaseSettings):
    """Every service setting. Each field ``x`` is read from ``TRACKVIB_X``."""

    model_config = SettingsConfigDict(env_prefix="TRACKVIB_", extra="ignore")

    database_url: str = Field(
        "sqlite:///./data/trackvib.db",
        description="SQLAlchemy database URL: a SQLite file (relative paths are from the cwd) "
        "or PostgreSQL (`postgresql+psycopg://user:password@host:5432/trackvib`).",
    )
    host: str = Field("127.0.0.1", description="Address `trackvib serve` binds to.")
    port: int = Field(8000, ge=1, le=65535, description="Port `trackvib serve` listens on.")
    workers: int = Field(2, ge=0, le=64, description="Worker processes running simulations.")
    queue: str = Field(
        "embedded",
        description="Queue backend: `embedded` (worker processes of the API process, on the "
        "same database) or `celery` (Celery workers, `trackvib worker`, fed through the broker "
        "at TRACKVIB_BROKER_URL; the API process runs no simulation).",
    )
    broker_url: str = Field(
        "redis://127.0.0.1:6379/0",
        description="Celery broker (TRACKVIB_QUEUE=celery), e.g. `redis://host:6379/0`.",
    )
    worker_concurrency: int = Field(
        1,
        ge=1,
        le=64,
        description="Worker processes of one `trackvib worker` (celery mode; "
        "`--concurrency` overrides it).",
    )
    job_wall_time_s: float = Field(
        900.0, gt=0, description="Wall-time limit per job attempt; the job fails beyond it."
    )
    max_attempts: int = Field(
        3, ge=1, description="Attempts per job (a worker crash or service crash uses one)."
    )
    max_expected_seconds: float = Field(
        600.0, gt=0, description="Scenarios whose estimated solve time exceeds this are refused."
    )
    max_job_memory_mb: float = Field(
        2048.0,
        gt=0,
        description="Scenarios whose estimated peak memory (MB) exceeds this are refused.",
    )
    max_result_mb: float = Field(
        100.0,
        gt=0,
        description="Scenarios whose estimated stored result (MB) exceeds this are refused.",
    )
    max_history_response_mb: float = Field(
        4.0,
        gt=0,
        description="Largest histories response (MB of JSON): more points are "
        "decimated further to fit.",
    )
    max_body_bytes: int = Field(
        2_000_000,
        ge=1024,
        description="Largest accepted request body (413 above), on every route but the "
        "recording upload.",
    )
    max_recording_body_bytes: int = Field(
        16_000_000,
        ge=1024,
        description="Largest recording upload body (POST /lines/{id}/recordings), as sent: "
        "16 MB holds about 250 km of CSV at 0.25 m (assumed); a gzip-compressed CSV, three "
        "times more or better (413 above).",
    )
    cancel_grace_s: float = Field(
        30.0,
        ge=0,
        description="A running job's worker stops it at the solver's next progress call "
        "after a cancel (the solver calls it during the model's assembly, between set-up "
        "stages and moving segments and every 1 % of the steps: well under a second apart on "
        "a normal run) and lives on; a worker that has not stopped this long (s) after the "
        "cancel is killed (30 s: assumed, room for a loaded machine).",
    )
    lease_seconds: float = Field(
        30.0,
        ge=1,
        description="A running job's worker lease (s): the worker renews it every "
        "third of this; a job whose lease ran out is requeued (its worker is presumed dead).",
    )
    max_queued_jobs: int = Field(
        100,
        ge=1,
        description="Most jobs waiting in the queue; a job submit beyond it gets 503. A study's "
        "windows enter the queue in waves of at most half of it (never refused for it).",
    )
    max_study_jobs: int = Field(
        5000,
        ge=1,
        description="Most window jobs one study may make (windows x runs x samples); a "
        "study beyond it gets 422 naming `samples` (5000: assumed, a 2 km study of 50 "
        "samples at 10 windows per run and 2 runs is 1020).",
    )
    min_free_disk_mb: float = Field(
        20.0,
        ge=0,
        description="Below this much free space (MB) on the database's file system "
        "writes are refused (503) and /health is degraded (20 MB: assumed).",
    )
    poll_interval_s: float = Field(
        0.2, gt=0, description="How often idle workers look for queued jobs."
    )
    default_limit_set: str = Field("default", description="Limit set used when a job names none.")
    max_history_points: int = Field(
        20_000, ge=10, description="Upper bound for `max_points` on the histories endpoint."
    )
    frontend_dir: Path | None = Field(
        None, description="Static dashboard directory (default: `frontend/` of the checkout)."
    )
    auto_migrate: bool = Field(
        True, description="Run `alembic upgrade head` when the service starts."
    )
    auth: bool = Field(
        True,
        description="Require a Bearer token on every /api/v1 route but /health and the login. "
        "`off` (only for a loopback bind) lets anyone do anything.",
    )
    login_token_hours: float = Field(
        12.0, gt=0, description="Lifetime of the token that POST /auth/login returns."
    )
    login_max_failures: int = Field(
        5,
        ge=1,
        description="Failed logins in a row for one user name (known or not) before it is "
        "locked out (429 + Retry-After); assumed, well under the 100 of NIST SP 800-63B "
        "§5.2.2.",
    )
    login_max_failures_per_address: int = Field(
        20,
        ge=1,
        description="Failed logins from one client address, whatever the names, before the "
        "address is locked out (assumed: a few users behind one NAT may mistype).",
    )
    login_lockout_s: float = Field(
        30.0,
        gt=0,
        description="First lockout (s); each further failure after it doubles it (assumed).",
    )
    login_lockout_max_s: float = Field(
        900.0, gt=0, description="Longest lockout (s) of the back-off (assumed)."
    )
    login_failure_memory_s: float = Field(
        3600.0,
        gt=0,
        description="A key's failed logins are forgotten after this long (s) without one "
        "(assumed).",
    )
    login_hash_threads: int = Field(
        2,
        ge=1,
        le=64,
        description="Threads of the pool that verifies login passwords (argon2, CPU- and "
        "memory-heavy); more logins at once wait for it (assumed: the 2-core machine).",
    )
    max_queued_jobs_per_user: int = Field(
        20, ge=1, description="Queued jobs one user may have at a time (429 beyond)."
    )
    log_level: str = Field("info", description="Log level of the server and workers.")
    keep_alive_s: int = Field(
        75,
        ge=1,
        le=3600,
        description="Seconds the server keeps an idle HTTP/1.1 connection open for the next "
        "request. It must outlast every client's own idle expiry (httpx: 5 s) and a proxy's "
        "idle timeout, or a request sent as the server closes the connection is lost "
        "(\"server disconnected\"). Default: nginx's keepalive_timeout default (75 s); "
        "uvicorn's own is 5 s.",
    )
    allowed_hosts: str = Field(
        "",
        description="Comma-separated Host names (no port) the service answers; any other Host "
        "gets 400. `*` allows any, `*.example.org` its subdomains. Empty: the bound host plus "
        "localhost, 127.0.0.1 and ::1.",
    )
    cors_origins: str = Field(
        "",
        description="Comma-separated origins (`https://host[:port]`) allowed to call the API "
        "from another origin (CORS, no credentials). Empty: no CORS at all.",
    )

    @field_validator("queue")
    @classmethod
    def _known_queue(cls, value: str) -> str:
        from trackvib.service.core.queue import check_backend

        return check_backend(value)

    def resolved_allowed_hosts(self) -> tuple[str, ...]:
        """The Host allow-list: ``allowed_hosts``, else the bound host and the loopback names
        (a wildcard bind address such as 0.0.0.0 is no host name and is left out)."""
        names = _split_list(self.allowed_hosts)
        if not names:
            bound = () if self.host in WILDCARD_BINDS else (self.host,)
            names = (*bound, *LOOPBACK_HOSTS)
        return tuple(dict.fromkeys(n.lower().strip("[]") for n in names))

    def resolved_cors_origins(self) -> tuple[str, ...]:
        return tuple(o.rstrip("/") for o in _split_list(self.cors_origins))

    def resolved_frontend_dir(self) -> Path | None:
        path = self.frontend_dir if self.frontend_dir is not None else REPO_ROOT / "frontend"
        return path if (path / "index.html").is_file() else None


@lru_cache
def get_settings() -> Settings:
    return Settings()
