"""Schemas of the jobs API (one shape for every long computation) and of sweep requests."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from engine.sweep import MAX_AXES, MAX_POINTS

from .scenario import ScenarioIn

_STRICT = ConfigDict(extra="forbid")


class SweepParamIn(BaseModel):
    """One axis: ``start``/``stop``/``num`` (``spacing`` linear or log) or explicit ``values``."""

    model_config = _STRICT
    path: str = Field(description="A scenario path: group.field, list elements by index "
                      "(body.motor_masses.3).", examples=["gait.d"])
    start: float | None = Field(None, description="First value (SI units of the field).")
    stop: float | None = Field(None, description="Last value (SI units of the field).")
    num: int | None = Field(None, ge=1, le=MAX_POINTS, description="Number of values.")
    spacing: Literal["linear", "log"] = Field(
        "linear", description="linear (numpy.linspace) or log (numpy.geomspace; positive "
        "bounds).")
    values: list[Any] | None = Field(None, min_length=1, max_length=MAX_POINTS,
                                     description="Explicit values instead of a range.")


class SweepIn(BaseModel):
    """A sweep: a grid over 1–3 ``params`` (first one slowest) or an explicit list of
    ``scenarios``, each merged onto ``scenario``."""

    model_config = _STRICT
    scenario: ScenarioIn | None = Field(None, description="The base scenario (partial).")
    params: list[SweepParamIn] | None = Field(
        None, min_length=1, max_length=MAX_AXES,
        examples=[[{"path": "gait.d", "start": 0.22, "stop": 0.32, "num": 11}]])
    scenarios: list[ScenarioIn] | None = Field(
        None, min_length=1, max_length=MAX_POINTS,
        description="Partial scenarios instead of params.")
    fields: list[str] | None = Field(
        None, description="Summary keys kept per point (default: all of them).")


class JobAcceptedOut(BaseModel):
    """A job was queued."""

    id: str
    kind: str = Field(examples=["sweep"])
    total: int = Field(description="Items the job will produce (the sweep's points).")
    status: str = Field(examples=["queued"])


class JobResultOut(BaseModel):
    """The items with index in [offset, offset + limit) and the summary (when finished)."""

    offset: int
    limit: int
    items: list[Any] = Field(description="Finished items in index order (a sweep's points: "
                             "index, values, feasible, limit, summary, error).")
    summary: Any = Field(None, description="Written when the job ends.")


class JobOut(BaseModel):
    """A job: status, progress, the request it was given and part of its result."""

    id: str
    kind: str
    status: Literal["queued", "running", "done", "cancelled", "failed"]
    done: int
    total: int
    error: str | None
    created_at: str
    updated_at: str
    request: Any = None
    result: JobResultOut | None = None


class JobsOut(BaseModel):
    """Jobs, newest first (without requests or results)."""

    jobs: list[JobOut]
