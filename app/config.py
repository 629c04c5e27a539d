"""Service settings in one place (pydantic-settings).

Every field can be set from the environment with the prefix ``EXOCRUTCH_``, e.g.
``EXOCRUTCH_PORT=9000`` or ``EXOCRUTCH_COMPUTE_TIMEOUT_S=5``; ``create_app(settings)`` and the
CLI take an explicit ``Settings`` instead where they need to.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import metadata

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

try:
    VERSION = metadata.version("exocrutch")
except metadata.PackageNotFoundError:  # a checkout that was never pip-installed
    VERSION = "0.0.0+unknown"

#: Samples per trace of the page payload (``app.web.sessions``; a ~500 px wide panel draws
#: the same curves), and the bounds a page request may ask for.
MAX_POINTS, MIN_POINTS, MAX_POINTS_LIMIT = 250, 20, 20000


class Settings(BaseSettings):
    """Host, ports and the limits every request is held to."""

    model_config = SettingsConfigDict(env_prefix="EXOCRUTCH_", extra="ignore")

    host: str = Field("127.0.0.1", description="Interface the REST server binds to.")
    port: int = Field(8000, ge=1, le=65535, description="Port of the REST server and the page.")
    viser_port: int = Field(8080, ge=1, le=65535, description="Port of the viser 3-D scene.")
    compute_timeout_s: float = Field(
        30.0,
        gt=0,
        description="Longest time [s] one analysis, dynamics or model request may "
        "take, queueing included; past it the request gets 503 (the work still finishes and "
        "is cached).",
    )
    verify_timeout_s: float = Field(
        300.0, gt=0, description="Longest time [s] of one MuJoCo verification request."
    )
    compute_workers: int = Field(
        2,
        ge=1,
        le=64,
        description="Worker processes that run uncached analyses and sweeps "
        "(and as many threads that wait for them); the machine has 2 cores.",
    )
    compute_processes: bool = Field(
        True,
        description="Run uncached analyses in the worker processes (false: in the "
        "server's threads, which share one core through the GIL).",
    )
    dask_scheduler: str | None = Field(
        None,
        description="Address of a dask.distributed scheduler (tcp://host:port) that "
        "runs the jobs (sweeps) instead of the local worker processes.",
    )
    max_queued_jobs: int = Field(
        8,
        ge=1,
        le=1000,
        description="Most jobs waiting to run, whoever submitted them; past that a submission "
        "gets 503 with Retry-After.",
    )
    max_job_cost: float = Field(
        20000.0,
        gt=0,
        description="Most one job may compute, in analysis-equivalents (one analysis of the "
        "paper's step, ~18 ms of CPU; a sweep point or design evaluation is one, a robustness "
        "sample ~30, a searched fix ~36: app.jobs.kinds); a costlier request gets 422. The "
        "default takes the largest sweep (20,000 points), ~6 CPU-minutes.",
    )
    client_job_budget: float = Field(
        40000.0,
        gt=0,
        description="Most one client's queued and running jobs may cost together "
        "(analysis-equivalents; a client is its bearer token, or its address without one); a "
        "submission past it gets 429 with Retry-After.",
    )
    allowed_hosts: list[str] | None = Field(
        None,
        description="Host names the server answers to (the Host header, and a websocket's "
        "Origin); others get 400 (a websocket is refused): no DNS rebinding. Default: the "
        'loopback names and the bound host. ["*"] allows any.',
    )
    resume_jobs: bool = Field(
        True,
        description="At start, run the jobs a stopped server left queued in the store.",
    )
    max_body_bytes: int = Field(
        256 * 1024, ge=1024, description="Largest request body [bytes]; larger ones get 413."
    )
    max_dynamics_samples: int = Field(
        10000, ge=1, description="Most samples one /dynamics request may ask for."
    )
    body_timeout_s: float = Field(
        10.0,
        gt=0,
        description="Longest time [s] a client may take to send a request body; "
        "slower ones get 408.",
    )
    max_connections: int = Field(
        256,
        ge=1,
        description="Most requests and websockets in flight at once; past that a request gets "
        "503 with Retry-After (app.api.limits.InFlightLimit). Connections without a complete "
        "request head do not count: they are closed after head_timeout_s.",
    )
    head_timeout_s: float = Field(
        5.0,
        gt=0,
        le=300,
        description="Longest time [s] a connection may go without a complete request head: "
        "from its start, and between requests on a keep-alive connection; then the server "
        "closes it (app.server).",
    )
    max_head_bytes: int = Field(
        16 * 1024, ge=1024, description="Largest request head (request line and headers) [bytes]."
    )
    shutdown_grace_s: float = Field(
        3.0, ge=0, description="On SIGTERM, how long [s] open requests may finish."
    )
    database_url: str | None = Field(
        None,
        description="SQLAlchemy URL of the store (jobs, saved scenarios). Default: the "
        "SQLite file exocrutch.sqlite3 under the user's data directory, created on first use.",
    )
    gzip_level: int = Field(
        1,
        ge=0,
        le=9,
        description="gzip level of HTTP answers of at least gzip_min_bytes to a "
        "client that accepts gzip (1 fastest … 9 smallest; 0 off). Level 1 makes the 1.45 MB "
        "analysis 0.62 MB (level 6: 0.58 MB) for a tenth of level 6's CPU (bench/bench_gzip.py)."
        " The page's websocket has its own level (ws_deflate_level).",
    )
    ws_deflate_level: int = Field(
        1,
        ge=0,
        le=9,
        description="zlib level of the websockets' permessage-deflate (RFC 7692), which every "
        "browser offers (1 fastest … 9 smallest; 0: declined, messages go uncompressed). Level "
        "1 makes a 64 kB page answer 20 kB in 0.6 ms of the event loop, against 17 kB in 2.1 "
        "ms at wsproto's own level 6 (bench/bench_ws_deflate.py). One level per process "
        "(app.server).",
    )
    gzip_min_bytes: int = Field(
        1000, ge=0, description="Smallest HTTP answer [bytes] that is gzip-compressed."
    )
    gc_freeze: bool = Field(
        True,
        description="Freeze the objects alive after start-up (gc.freeze, app.gc_policy), "
        "so Python's garbage collection no longer traverses them.",
    )
    api_token: str | None = Field(
        None,
        description="Bearer token every write to the saved scenarios needs "
        "(`Authorization: Bearer <token>`). Unset: the store is writable only when the server "
        "binds a loopback address, read-only (403) anywhere else (app.api.access).",
    )
    chromium: str = Field(
        "/usr/bin/chromium",
        description="Chromium executable that prints PDF reports "
        "(app.views.report; Playwright drives it). Missing: PDF reports answer 503, HTML works.",
    )
    report_timeout_s: float = Field(
        120.0,
        gt=0,
        description="Longest time [s] one report (analysis, optional MuJoCo "
        "verification, PDF printing) may take.",
    )


LOOPBACK = ("127.0.0.1", "localhost", "::1")


def allowed_hosts(settings: Settings, host: str) -> list[str]:
    """The host names a server on ``host`` answers to (``Settings.allowed_hosts``)."""
    if settings.allowed_hosts is not None:
        return settings.allowed_hosts
    bound = [] if host in ("0.0.0.0", "::") else [host]
    return [*LOOPBACK, *bound]


@lru_cache
def get_settings() -> Settings:
    """The settings read from the environment (once per process)."""
    return Settings()
