"""The jobs API: POST /api/v1/sweeps, and GET/DELETE /api/v1/jobs… for every job kind.

A job is submitted (202 with its id), polled (``GET /jobs/{id}?offset=&limit=``: status,
done/total and the finished items in that range), cancelled (``DELETE /jobs/{id}``) and listed
(``GET /jobs``, newest first). The runner, its store and its executor are created on first use
(``runner``), so an app that runs no job opens no database and starts no process.
"""

from __future__ import annotations

import threading
from functools import partial
from typing import Annotated, Any

from fastapi import APIRouter, Depends, FastAPI, Path, Query, Request
from fastapi.responses import JSONResponse, Response

from app.config import Settings
from app.errors import engine_errors, item
from app.jobs import sweeps
from app.jobs.executors import DaskCluster, Executor, job_processes, local_processes
from app.jobs.runner import CostTooHigh, JobRunner, OverBudget, QueueFull
from app.schemas.jobs import JobAcceptedOut, JobOut, JobsOut, SweepIn
from app.schemas.scenario import scenario_data
from app.services import analyze_payload
from engine.params import scenario_from_dict

from .access import (
    JOB_ERRORS,
    client_key,
    new_job_token,
    require_job,
    require_jobs,
    store_of,
)
from .audit import audit
from .deps import ComputeDep, SettingsDep, cached_analysis
from .errors import ApiError, responses, submit_responses

router = APIRouter(tags=["jobs"])


def install(app: FastAPI, settings: Settings) -> None:
    """Give ``app`` its process pool hook for single analyses and a lazy job runner."""
    if settings.compute_processes:
        pool = local_processes(settings.compute_workers)
        app.state.compute.analyze = partial(pool.call, analyze_payload)
    app.state.jobs = None
    app.state.jobs_lock = threading.Lock()


def _executor(settings: Settings) -> Executor:
    if settings.dask_scheduler:
        return DaskCluster(settings.dask_scheduler)
    return job_processes(settings.compute_workers)


def runner(app: FastAPI) -> JobRunner:
    """The app's job runner on the app's one store (``app.api.access.store_of``)."""
    with app.state.jobs_lock:
        if app.state.jobs is None:
            settings = app.state.settings
            app.state.jobs = JobRunner(
                store_of(app.state, settings),
                partial(_executor, settings),
                settings.max_queued_jobs,
                settings.max_job_cost,
                settings.client_job_budget,
            )
        return app.state.jobs


def start(app: FastAPI) -> None:
    """At the app's lifespan start, in the background: start the worker processes, so the
    first uncached analysis does not wait for them, and run the jobs a stopped server left
    queued (``JobRunner.resume``)."""
    settings = app.state.settings
    if settings.compute_processes:
        app.state.starting_workers = threading.Thread(
            target=local_processes(settings.compute_workers).start,
            name="exocrutch-start-workers",
            daemon=True,
        )
        app.state.starting_workers.start()
    if settings.resume_jobs:
        threading.Thread(
            target=lambda: runner(app).resume(), name="exocrutch-resume-jobs", daemon=True
        ).start()


#: Longest wait [s] at the app's end for its worker processes' start (1–2 s, more under load).
START_JOIN_S = 60.0


def stop(app: FastAPI) -> None:
    """Stop the running job (at the app's lifespan end), once the worker processes' start has
    returned: a pool made after the interpreter's exit began would never be told to stop, and
    the exit would wait for its processes for ever (seen once in ``tests/test_server.py``)."""
    starting = getattr(app.state, "starting_workers", None)
    if starting is not None:
        starting.join(START_JOIN_S)
    jobs = getattr(app.state, "jobs", None)
    if jobs is not None:
        jobs.stop()


def accepted(request: Request, kind: str, body: Any) -> JSONResponse:
    """Submit a job of ``kind`` → 202 ``{"id", "kind", "total", "status"}`` with a Location;
    a request over the cost cap is 422, a client over its budget 429 and a full queue 503,
    both with Retry-After (``errors.submit_responses``). Routers of other kinds call this."""
    try:
        job = runner(request.app).submit(kind, body, client_key(request))
    except CostTooHigh as exc:
        raise ApiError(422, [item(("body",), str(exc), "job_cost_too_high")]) from exc
    except OverBudget as exc:
        raise ApiError(
            429,
            [item((), str(exc), "client_budget_exceeded")],
            {"Retry-After": str(exc.retry_after_s)},
        ) from exc
    except QueueFull as exc:
        raise ApiError(
            503,
            [item((), f"the job queue is full ({exc}); retry later", "queue_full")],
            {"Retry-After": "10"},
        ) from exc
    audit(request, f"job.submit kind={kind}", job["id"])
    token, sha256 = new_job_token()
    runner(request.app).store.set_job_token(job["id"], sha256)
    out = {k: job[k] for k in ("id", "kind", "total", "status")} | {"job_token": token}
    return JSONResponse(out, status_code=202, headers={"Location": f"/api/v1/jobs/{job['id']}"})


def _job_or_404(request: Request, job_id: str) -> dict[str, Any]:
    store = runner(request.app).store
    require_job(request, request.app.state.settings, store, job_id)
    job = store.get_job(job_id)
    if job is None:
        raise ApiError(404, [item(("path", "job_id"), f"no job {job_id!r}", "not_found")])
    return job


def _with_404(*codes: int) -> dict[int | str, dict[str, Any]]:
    from app.schemas import ErrorOut

    return (
        responses(*codes)
        | JOB_ERRORS
        | {404: {"model": ErrorOut, "description": "No such job (or no such point of it)."}}
    )


JobId = Annotated[str, Path(description="The job's id (from the 202 answer).")]
#: Largest item index a request may name (a job has at most 20,000 items; SQLite's integers
#: are 64-bit, so a larger one would be a 500, not a 422).
MAX_INDEX = 2**31 - 1


@router.post(
    "/sweeps",
    status_code=202,
    response_model=JobAcceptedOut,
    summary="Start a parameter sweep",
    responses=submit_responses("getSweepCsv", "getSweepPoint"),
)
def post_sweep(request: Request, body: SweepIn) -> JSONResponse:
    """Queue a sweep: a grid over 1–3 scenario paths (linear, log or explicit values) or an
    explicit list of scenarios (≤ 20,000 points), each analysed like ``POST /analysis``; every
    point keeps the analysis summary, whether the step is feasible and its limiting constraint
    (a failing point keeps its error). Poll ``GET /jobs/{id}``."""
    data = {
        "scenario": scenario_data(body.scenario),
        "params": None
        if body.params is None
        else [p.model_dump(exclude_none=True) for p in body.params],
        "scenarios": None if body.scenarios is None else [scenario_data(s) for s in body.scenarios],
        "fields": body.fields,
    }
    return accepted(request, "sweep", data)


@router.get(
    "/jobs",
    response_model=JobsOut,
    summary="List jobs",
    dependencies=[Depends(require_jobs)],
    responses=JOB_ERRORS,
)
def get_jobs(
    request: Request,
    kind: Annotated[str | None, Query(description="Only jobs of this kind.")] = None,
    limit: Annotated[int, Query(ge=1, le=1000)] = 100,
) -> dict[str, Any]:
    """Jobs, newest first, without their requests and results."""
    return {"jobs": runner(request.app).store.list_jobs(kind, limit)}


@router.get(
    "/jobs/{job_id}",
    response_model=JobOut,
    summary="A job's status and results",
    responses=_with_404(422),
)
def get_job(
    request: Request,
    job_id: JobId,
    offset: Annotated[int, Query(ge=0, le=MAX_INDEX, description="First item index.")] = 0,
    limit: Annotated[int, Query(ge=1, le=20000, description="Most items.")] = 1000,
) -> dict[str, Any]:
    """Status, done/total, the request and the items with index in [offset, offset + limit)
    finished so far; the summary once the job has ended."""
    job = _job_or_404(request, job_id)
    items = runner(request.app).store.job_items(job_id, offset, limit)
    summary = job.pop("summary")
    job["result"] = {
        "offset": offset,
        "limit": limit,
        "summary": summary,
        "items": [i["data"] for i in items],
    }
    return job


@router.delete(
    "/jobs/{job_id}", response_model=JobOut, summary="Cancel a job", responses=_with_404()
)
def delete_job(request: Request, job_id: JobId) -> dict[str, Any]:
    """Stop a queued or running job (within a second: it is then "cancelled", with the items
    finished before); a finished job is left as it is."""
    _job_or_404(request, job_id)
    job = runner(request.app).cancel(job_id)
    audit(request, "job.cancel", job_id)
    job.pop("summary", None)
    return job


@router.get(
    "/sweeps/{job_id}/points/{index}", summary="One point of a sweep", responses=_with_404(422, 503)
)
def get_sweep_point(
    request: Request,
    settings: SettingsDep,
    compute: ComputeDep,
    job_id: JobId,
    index: Annotated[int, Path(ge=0, le=MAX_INDEX)],
    full: Annotated[
        bool,
        Query(description="Add the point's whole analysis result (as POST /analysis answers it)."),
    ] = False,
) -> dict[str, Any]:
    """The scenario of point ``index`` (complete; load it like any scenario), its values and,
    with ``full``, its whole result (a point that cannot be analysed is then a 422)."""
    job = _job_or_404(request, job_id)
    if job["kind"] != "sweep" or index >= job["total"]:
        raise ApiError(
            404, [item(("path", "index"), f"job {job_id} has no sweep point {index}", "not_found")]
        )
    plan = sweeps.plan(job["request"])
    out = {"index": index, "values": plan.values(index), "scenario": plan.scenario(index)}
    if full:
        with engine_errors(("query", "full")):
            sc = scenario_from_dict(out["scenario"])
        out["result"] = cached_analysis(compute, settings, sc, ("query", "full"))[0].result
    return out


@router.get(
    "/sweeps/{job_id}/csv",
    summary="A sweep's points as CSV",
    responses=_with_404(),
    response_class=Response,
)
def get_sweep_csv(request: Request, job_id: JobId) -> Response:
    """One row per finished point in grid order: the swept values, feasible, limit, error
    and the summary flattened with dots (stage1_peak.tau5, sdot0_interval.0)."""
    job = _job_or_404(request, job_id)
    if job["kind"] != "sweep":
        msg = f"job {job_id} is a {job['kind']} job, not a sweep: it has no CSV"
        raise ApiError(404, [item(("path", "job_id"), msg, "not_found")])
    items = runner(request.app).store.job_items(job_id)
    return Response(
        sweeps.points_csv(i["data"] for i in items),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="sweep-{job_id}.csv"'},
    )
