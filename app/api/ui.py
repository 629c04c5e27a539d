"""The browser app: the page at ``/``, its offline assets, and the page's own endpoints under
``/api/v1/ui/`` (controls, per-tab sessions paired with the viser scene).

* ``GET /``, ``/assets/app.js``, ``/assets/app.css``: the page (``static/``);
  ``GET /vendor/plotly.min.js``: plotly.js from the installed plotly package (no CDN).
* ``GET /scene/``: the viser client page the iframe loads (``?lite=1``: its variant for
  software WebGL, ``app.viewer.client``); its websocket goes to the viser port.
* ``GET /api/v1/ui/config``: controls (unit, range), the paper's scenario, the presets and the
  viser port the page embeds.
* ``POST /api/v1/ui/session/{sid}/scenario``: body ``{"scenario": {group: {field: value}},
  "seq": n}``. Analyses the scenario (the same cached service as ``POST /api/v1/analysis``),
  shows it in the tab's viser scene and returns the page payload: panels as Plotly JSON
  (decimated to ``max_points``), verdicts, tables, timeline (~100 kB instead of ~1.5 MB).
  An input the engine rejects is a 422 ``{"detail": [{"loc": [...], "msg": ...}]}``; a request
  overtaken by a newer one of the same tab answers 409 without touching the scene.
* ``WS /api/v1/ui/session/{sid}/ws``: the page's playback time in (``{"t": ...}``), pairing and
  scene news out; closing it (tab closed) frees the session.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import re
from pathlib import Path
from typing import Any

import orjson
from fastapi import (
    APIRouter,
    Body,
    HTTPException,
    Query,
    Request,
    WebSocket,
    WebSocketDisconnect,
)
from fastapi.responses import FileResponse, JSONResponse, Response
from starlette.background import BackgroundTask

from engine.params import PRESETS, Scenario, scenario_to_dict


def static_dir() -> Path:
    """The page's folder: ``static/`` of the checkout, shipped as ``exocrutch_static``."""
    spec = importlib.util.find_spec("exocrutch_static")
    if spec and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return Path(__file__).resolve().parents[2] / "static"


STATIC = static_dir()
_ASSETS = {
    "app.js": "application/javascript",
    "verify.js": "application/javascript",
    "app.css": "text/css",
}
_SID = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
_NO_CACHE = {"Cache-Control": "no-cache"}
GRACE_S = 3.0  # a session whose page socket closed is freed this long after [s]

router = APIRouter(include_in_schema=False)


@router.get("/")
def index() -> FileResponse:
    return FileResponse(STATIC / "index.html", headers=_NO_CACHE)


@router.get("/assets/{name}")
def asset(name: str) -> FileResponse:
    if name not in _ASSETS:
        raise HTTPException(404, f"no asset {name!r}")
    return FileResponse(STATIC / name, media_type=_ASSETS[name], headers=_NO_CACHE)


_FAVICON = (
    b'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 16 16"><rect width="16" '
    b'height="16" rx="3" fill="#12263f"/><path d="M5 13 8 3l3 10M4 13h3" stroke="#fff" '
    b'stroke-width="1.6" fill="none"/></svg>'
)


@router.get("/scene/")
def scene_client(request: Request, lite: bool = False) -> Response:
    """The viser client page (``lite``: the software-WebGL variant); revalidated by ETag."""
    from app.viewer.client import client_page

    page = client_page(lite)
    headers = {"Cache-Control": "no-cache", "ETag": page.etag, "X-Scene-Client": page.variant}
    if request.headers.get("if-none-match") == page.etag:
        return Response(status_code=304, headers=headers)
    return Response(page.html, media_type="text/html", headers=headers)


@router.get("/favicon.ico")
def favicon() -> Response:
    return Response(
        _FAVICON, media_type="image/svg+xml", headers={"Cache-Control": "public, max-age=86400"}
    )


@router.get("/vendor/plotly.min.js")
def plotly_js() -> FileResponse:
    import plotly

    return FileResponse(
        Path(plotly.__file__).parent / "package_data" / "plotly.min.js",
        media_type="application/javascript",
        headers={"Cache-Control": "public, max-age=86400"},
    )


# ----------------------------------------------------------------------------- page API


@router.get("/api/v1/ui/config")
def ui_config() -> dict[str, Any]:
    """Controls, defaults, presets and where the viser scene is served."""
    from app.viewer import current_viewer
    from app.viewer.controls import controls
    from app.viewer.sessions import MAX_POINTS

    viewer = current_viewer()
    return {
        "controls": controls(),
        "defaults": scenario_to_dict(Scenario()),
        "presets": {name: scenario_to_dict(make()) for name, make in PRESETS.items()},
        "viser": {"port": viewer.port if viewer else None},
        "max_points": MAX_POINTS,
    }


def _error(loc: list, msg: str, kind: str, status: int = 422) -> JSONResponse:
    return JSONResponse({"detail": [{"loc": loc, "msg": msg, "type": kind}]}, status_code=status)


def _check_sid(sid: str) -> None:
    if not _SID.match(sid):
        raise HTTPException(404, "unknown session id format")


@router.post("/api/v1/ui/session/{sid}/scenario")
def ui_scenario(
    sid: str,
    body: dict[str, Any] = Body(...),  # noqa: B008 (FastAPI idiom)
    max_points: int = Query(250, ge=20, le=20000),
) -> Response:
    """Analyse the tab's scenario, return the page payload, then show it in its viser scene."""
    from app.api.errors import ApiError, engine_errors
    from app.viewer.sessions import prepare_scenario

    _check_sid(sid)
    scenario = body.get("scenario", {})
    seq = body.get("seq", 0)
    if not isinstance(seq, int):
        return _error(["body", "seq"], "must be an integer", "type_error")
    try:
        with engine_errors():  # the REST API's messages: loc ["body", group, field]
            out = prepare_scenario(sid, scenario, seq, max_points)
    except ApiError as exc:
        return JSONResponse({"detail": exc.items}, status_code=exc.status)
    if out is None:
        return _error(
            ["body", "seq"], "superseded by a newer request of this tab", "superseded", 409
        )
    payload, timing, show = out
    head = orjson.dumps({"seq": seq, "rev": int(timing["rev"]), "timing": timing})
    server_timing = ", ".join(
        f"{k.removesuffix('_ms')};dur={v:.2f}" for k, v in timing.items() if k.endswith("_ms")
    )
    return Response(
        head[:-1] + b"," + payload[1:],
        media_type="application/json",
        headers={"Server-Timing": server_timing, **_NO_CACHE},
        background=BackgroundTask(show),  # the scene follows once the answer is out
    )


@router.get("/api/v1/ui/session/{sid}")
def ui_session(sid: str) -> dict[str, Any]:
    """State of one tab's session (for tests and diagnostics)."""
    from app.viewer.sessions import SESSIONS

    s = SESSIONS.get(sid, create=False)
    if s is None:
        raise HTTPException(404, "no such session")
    return {
        "sid": sid,
        "rev": s.rev,
        "t": s.t,
        "paired": s.scene is not None,
        "client_id": s.client_id,
        "sockets": s.sockets,
    }


@router.get("/api/v1/ui/sessions")
def ui_sessions() -> dict[str, Any]:
    from app.viewer.sessions import SESSIONS

    return {"count": len(SESSIONS)}


@router.post("/api/v1/ui/session/{sid}/close")
def ui_close(sid: str) -> Response:
    """The page's ``pagehide`` beacon: free the session now."""
    from app.viewer.sessions import SESSIONS

    _check_sid(sid)
    SESSIONS.drop(sid)
    return Response(status_code=204)


@router.websocket("/api/v1/ui/session/{sid}/ws")
async def ui_socket(ws: WebSocket, sid: str) -> None:
    """Playback time from the page; pairing/scene news to it. Closing frees the session."""
    from app.viewer.sessions import SESSIONS

    if not _SID.match(sid):
        await ws.close(code=1008)
        return
    await ws.accept()
    s = SESSIONS.get(sid)
    assert s is not None
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue = asyncio.Queue()
    listener = (loop, queue)
    s.listeners.append(listener)
    s.sockets += 1
    await ws.send_json(
        {"type": "viewer", "connected": s.scene is not None, "client_id": s.client_id, "rev": s.rev}
    )

    async def pump() -> None:
        while True:
            await ws.send_json(await queue.get())

    sender = asyncio.create_task(pump())
    try:
        while True:
            msg = await ws.receive_json()
            t = msg.get("t") if isinstance(msg, dict) else None
            if isinstance(t, (int, float)):
                s.set_time(float(t))
    except (WebSocketDisconnect, RuntimeError, ValueError):
        pass
    finally:
        sender.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await sender
        with contextlib.suppress(ValueError):
            s.listeners.remove(listener)
        s.sockets -= 1
        if s.sockets <= 0:  # a reload or a network blip reconnects within the grace period
            loop.call_later(GRACE_S, SESSIONS.drop_if_orphan, sid)
