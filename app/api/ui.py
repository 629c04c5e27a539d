"""The browser page at ``/`` and its offline assets (plotly.min.js from the plotly package)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from fastapi import APIRouter
from fastapi.responses import FileResponse


def static_dir() -> Path:
    """The page folder: `static/` of the checkout, shipped as `exocrutch_static` (setup.py)."""
    spec = importlib.util.find_spec("exocrutch_static")
    if spec and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return Path(__file__).resolve().parents[2] / "static"


STATIC = static_dir()

router = APIRouter(include_in_schema=False)


@router.get("/")
def index() -> FileResponse:
    return FileResponse(STATIC / "index.html")


@router.get("/vendor/plotly.min.js")
def plotly_js() -> FileResponse:
    import plotly

    return FileResponse(
        Path(plotly.__file__).parent / "package_data" / "plotly.min.js",
        media_type="application/javascript",
    )
