"""The one error body every non-2xx answer of the API has."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, Field


class ErrorItem(BaseModel):
    """One thing wrong with a request."""

    loc: list[str | int] = Field(
        description="Where: e.g. ['body', 'gait', 'd'] (request body, group, field), "
        "['query', 'decimate'], or [] for the request as a whole."
    )
    msg: str = Field(description="What is wrong, in words, e.g. 'must be positive, got -0.1'.")
    type: str = Field(
        description="A stable machine-readable kind, e.g. 'parameter_error', "
        "'reachability_error', 'float_type', 'extra_forbidden', 'timeout'."
    )
    ctx: dict[str, Any] | None = Field(
        None,
        description="Details of some kinds; for 'reachability_error': target, time_s "
        "(first time out of reach) and excess_m (by how much).",
    )


class ErrorOut(BaseModel):
    """Error body of every 4xx/5xx response."""

    detail: list[ErrorItem]
