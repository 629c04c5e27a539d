"""The application factory: ``create_app(settings=None)``.

REST under ``/api/v1`` (thin routers in ``app.api``), the browser page at ``/`` (``app.api.ui``),
one error body for every failure (``app.api.errors``), every setting from ``app.config``.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi_offline import FastAPIOffline

from app.api import analysis, dynamics, errors, export, health, model, scenario, ui, verify
from app.api.deps import Compute, ORJSONResponse
from app.api.limits import BodyGuard
from app.config import VERSION, Settings, get_settings
from app.gc_policy import IdleCollector, TouchMiddleware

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
"""


def create_app(settings: Settings | None = None) -> FastAPI:
    """The FastAPI application (REST API, the page, the error handlers) for ``settings``
    (default: from the environment, ``EXOCRUTCH_*``)."""
    settings = settings or get_settings()
    compute = Compute(settings.compute_workers)
    slow_compute = Compute(1)
    collector = IdleCollector(settings.gc_idle_s) if settings.gc_idle_s > 0 else None

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        if collector is not None:
            collector.start()
        yield
        if collector is not None:
            collector.stop()
        compute.shutdown()
        slow_compute.shutdown()

    # FastAPIOffline: a FastAPI app whose /docs and /redoc load their assets from the
    # fastapi-offline package instead of a CDN, so the manual works without internet.
    app = FastAPIOffline(title="ExoCrutch", version=VERSION, description=DESCRIPTION,
                         default_response_class=ORJSONResponse, lifespan=lifespan)
    app.state.settings = settings
    app.state.compute = compute
    app.state.slow_compute = slow_compute
    errors.install(app)
    app.add_middleware(BodyGuard, limit=settings.max_body_bytes, timeout=settings.body_timeout_s)
    if collector is not None:
        app.add_middleware(TouchMiddleware, collector=collector)
    app.state.gc = collector
    for router in (health, scenario, analysis, dynamics, model, export, verify):
        app.include_router(router.router, prefix=API_PREFIX)
    from app.api import compare, patient, report, scenarios  # the clinician's workflow

    for router in (patient, scenarios, compare, report):
        app.include_router(router.router, prefix=API_PREFIX)
    app.include_router(ui.router)
    return app
