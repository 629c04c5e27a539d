"""The application factory: ``create_app(settings=None)``.

REST under ``/api/v1`` (thin routers in ``app.api``), the browser page at ``/`` (``app.web.ui``),
one error body for every failure (``app.api.errors``), every setting from ``app.config``.
"""

from __future__ import annotations

import gc
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import TYPE_CHECKING

from fastapi import FastAPI
from fastapi.routing import APIRoute
from fastapi_offline import FastAPIOffline
from starlette.middleware.gzip import GZipMiddleware

from app.api import (
    analysis,
    drives,
    dynamics,
    errors,
    export,
    health,
    jobs,
    model,
    scenario,
    studies,
    verify,
)
from app.api.deps import Compute, ORJSONResponse
from app.api.limits import BodyGuard, InFlightLimit
from app.config import MAX_POINTS, VERSION, Settings, get_settings
from app.gc_policy import freeze_startup_objects
from app.web import ui

if TYPE_CHECKING:
    from app.scene import Viewer

API_PREFIX = "/api/v1"

DESCRIPTION = """\
Analysis of a rehabilitative exoskeleton with active robotic crutches: stage 1 (both feet and
the crutch on the ground), stage 2 (the crutch swing, time-scaled under actuator bounds) and
the contact-separation region, from one **scenario**.

* A scenario is seven parameter groups (`body`, `crutch`, `gait`, `bounds`, `friction`,
  `options`, `sampling`) in SI units; every POST body may give any part of it, the rest keeps
  the paper's defaults (`GET /api/v1/scenario/default`). Each field's unit and range is in its
  description below.
* Every error has one body: `{"detail": [{"loc": [...], "msg": "...", "type": "..."}]}`; `loc`
  is where (`["body", "gait", "d"]`), `msg` why. Bad input is 422, a body over the size limit
  413, a request over the compute time limit 503.
* A design the physics cannot satisfy is not an error: 200 with `stage2.feasible = false` and
  `stage2.reason`.
* Identical scenarios are answered from a cache (`X-Cache: hit`); `Server-Timing` gives the
  analysis and serialisation times.
* Answers of 1 kB or more are gzip-compressed for a client that sends `Accept-Encoding: gzip`
  (the full analysis: 1.45 MB → ~0.6 MB).
"""


#: The tags of the operations, in the order the manual shows them; every router's tag is here.
TAGS = (
    {
        "name": "analysis",
        "description": "Stage 1, stage 2 and the lift-off region of a scenario "
        "(`POST /analysis`), and the same result as CSV tables or an OpenSim motion "
        "(`POST /export`).",
    },
    {
        "name": "dynamics",
        "description": "M(q), B(q, q̇), G(q) and τ of the open 9-DOF chain "
        "(eqs. 15–18, 24) at joint states you give.",
    },
    {
        "name": "model",
        "description": "The multibody model of a scenario as a file: URDF, MJCF "
        "or an OpenSim 4 model.",
    },
    {
        "name": "verification",
        "description": "The analysis checked independently in MuJoCo with "
        "real contacts (seconds per request).",
    },
    {
        "name": "scenario",
        "description": "The default scenario and the named presets: starting "
        "points for the POST bodies.",
    },
    {
        "name": "jobs",
        "description": "Long computations as jobs: sweeps (`POST /sweeps`), the "
        "designer (`POST /design`), the nearest fixes (`POST /fixes`) and closed-loop robustness "
        "(`POST /robustness`) answer 202 with an id; `GET /jobs/{id}` polls status, progress and "
        "results, `DELETE /jobs/{id}` cancels, `GET /jobs` lists. Finished jobs are kept across "
        "restarts.",
    },
    {
        "name": "saved scenarios",
        "description": "Scenarios kept in the store by name: save, "
        "list, open, rename, delete. Writes need `Authorization: Bearer <token>` when "
        "EXOCRUTCH_API_TOKEN is set, else a loopback bind.",
    },
    {"name": "meta", "description": "Liveness and version."},
)


def operation_id(route: APIRoute) -> str:
    """A route's OpenAPI ``operationId``: its handler's name in lower camel case
    (``post_analysis`` → ``postAnalysis``), what generated clients name their methods."""
    head, *rest = route.name.split("_")
    return head + "".join(w.capitalize() for w in rest)


def first_request() -> None:
    """What the page's first request runs, outside every cache: the default scenario's
    analysis with every part, its whole page payload and its scene frames (the imports and
    numba's compiled functions they load on first use are then there before the start-up
    freeze, ``app.gc_policy``)."""
    from app.scene.frames import build_frames
    from app.services import CacheEntry, canonical_key
    from app.web.sessions import PagePayload
    from engine.params import Scenario
    from engine.pipeline import analyze

    sc = Scenario()
    a = analyze(sc)
    PagePayload(CacheEntry(a, canonical_key(sc)), MAX_POINTS).body()
    build_frames(a)


def create_app(settings: Settings | None = None) -> FastAPI:
    """The FastAPI application (REST API, the page, the error handlers) for ``settings``
    (default: from the environment, ``EXOCRUTCH_*``)."""
    settings = settings or get_settings()
    compute = Compute(settings.compute_workers)
    slow_compute = Compute(1)

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if settings.gc_freeze:
            freeze_startup_objects(first_request)
        jobs.start(app)
        yield
        if settings.gc_freeze:
            gc.unfreeze()  # what was long-lived no longer is (several apps in one process)
        compute.shutdown()
        slow_compute.shutdown()
        jobs.stop(app)

    # FastAPIOffline: a FastAPI app whose /docs and /redoc load their assets from the
    # fastapi-offline package instead of a CDN, so the manual works without internet.
    app = FastAPIOffline(
        title="ExoCrutch",
        version=VERSION,
        description=DESCRIPTION,
        default_response_class=ORJSONResponse,
        lifespan=lifespan,
        openapi_tags=list(TAGS),
        generate_unique_id_function=operation_id,
    )
    app.state.settings = settings
    app.state.compute = compute
    app.state.slow_compute = slow_compute
    jobs.install(app, settings)
    errors.install(app)
    app.add_middleware(BodyGuard, limit=settings.max_body_bytes, timeout=settings.body_timeout_s)
    if settings.gzip_level > 0:  # error bodies and every router's answers too
        app.add_middleware(
            GZipMiddleware, minimum_size=settings.gzip_min_bytes, compresslevel=settings.gzip_level
        )
    app.add_middleware(InFlightLimit, limit=settings.max_connections)  # outermost
    for router in (
        health,
        scenario,
        analysis,
        dynamics,
        model,
        export,
        verify,
        jobs,
        studies,
        drives,
    ):
        app.include_router(router.router, prefix=API_PREFIX)
    from app.api import compare, patient, report, scenarios  # the clinician's workflow

    for router in (patient, scenarios, compare, report):
        app.include_router(router.router, prefix=API_PREFIX)
    app.include_router(ui.router)
    return app


def start_scene(host: str, port: int) -> Viewer:
    """The viser scene on ``host:port``, its clients paired with the page's sessions
    (``app.web.sessions``); viser is imported only when the scene starts."""
    from app.scene import start_viewer
    from app.web.sessions import SESSIONS

    return start_viewer(host, port, SESSIONS)
