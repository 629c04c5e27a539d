"""The robustness service (issue 19), shared by the CLI and, once the job runner lands, the job
endpoint ``POST /api/v1/robustness``: ``run_robustness(request, map, progress) -> dict``.

``request`` is plain JSON: ``scenario`` (partial, merged onto ``preset`` or the paper's) plus the
settings of ``engine.verify.robustness.RobustnessSettings`` (``samples``, ``seed``,
``perturbation``, ``control``, ``criteria``, ``push_search``, ``push_max``, ``push_tol``).
``map`` runs the samples (``builtins.map``, ``local_map(workers)``, ``dask_map(address)`` or the
job runner's); ``progress(done, total)`` is called as samples finish.
"""

from __future__ import annotations

import builtins
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from engine.errors import ParameterError
from engine.params import PRESETS
from engine.perturbation import settings_from_dict
from engine.verify.robustness import Map, Progress, robustness

from .services import resolve_scenario

#: Request keys that are not robustness settings.
SCENARIO_KEYS = ("scenario", "preset")


def run_robustness(
    request: dict[str, Any],
    map: Map = builtins.map,  # an executor's map, named as the builtin
    progress: Progress | None = None,
) -> dict[str, Any]:
    """Resolve the scenario and settings of ``request`` (``ParameterError`` naming the field on
    bad input) and run the analysis; returns its JSON result."""
    if not isinstance(request, dict):
        raise ParameterError("request", "must be a JSON object")
    preset = request.get("preset")
    if preset is not None and preset not in PRESETS:
        raise ParameterError("preset", f"unknown preset; known: {', '.join(PRESETS)}")
    sc = resolve_scenario(request.get("scenario"), PRESETS[preset]() if preset else None)
    settings = settings_from_dict({k: v for k, v in request.items() if k not in SCENARIO_KEYS})
    return robustness(sc, settings, map, progress)


def local_map(workers: int) -> Map:
    """``map`` over ``workers`` local processes (``builtins.map`` for one), results in order."""
    if workers <= 1:
        return builtins.map

    def pool_map(fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            yield from pool.map(fn, tasks)

    return pool_map


def dask_map(address: str) -> Map:
    """``map`` on the dask scheduler at ``address`` (the workers need this package installed);
    results in order. To be replaced by the batch runner's map when it lands."""

    def client_map(fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        from distributed import Client

        with Client(address) as client:
            for future in client.map(fn, list(tasks), pure=False):
                yield future.result()

    return client_map
