"""The browser app: the page at ``/``, its offline assets, and the page's own endpoints under
``/api/v1/ui/`` (controls, per-tab sessions paired with the viser scene).

* ``GET /``, ``/assets/app.js``, ``/assets/app.css``: the page (``static/``);
  ``GET /vendor/plotly.min.js``: plotly.js from the installed plotly package (no CDN).
* ``GET /scene/``: the viser client page the iframe loads (``?lite=1``: its variant for
  software WebGL, ``app.scene.client``); its websocket goes to the viser port.
* ``GET /api/v1/ui/config``: controls (unit, range), the paper's scenario, the presets and the
  viser port the page embeds.
* ``POST /api/v1/ui/session/{sid}/scenario``: body ``{"scenario": {group: {field: value}},
  "seq": n, "parts": [...]}``. Analyses the scenario (the same cached service as
  ``POST /api/v1/analysis``), shows it in the tab's viser scene and returns the page payload:
  verdicts, tables, timeline, and the panels as Plotly JSON (decimated to ``max_points``; only
  those named in ``parts`` when it is given, ``app.views.page.LAZY_PARTS``), ~230 kB in all
  instead of ~1.5 MB.
  An input the engine rejects is a 422 ``{"detail": [{"loc": [...], "msg": ...}]}``; a request
  overtaken by a newer one of the same tab answers 409 without touching the scene.
* ``WS /api/v1/ui/session/{sid}/ws``: the page's playback time in (``{"t": ...}``), pairing and
  scene news out; closing it (tab closed) frees the session. The page also sends its scenario
  requests here while the socket is open (``{"type": "scenario", "scenario", "seq",
  "max_points"}``; a few ms less per change than a POST): the answer is
  ``{"type": "answer", "seq", "status", "body"}`` with the POST's status and JSON body.
  ``{"type": "parts", "rev", "parts"}`` asks for more parts of the revision shown (the page
  names the panels near its view in a scenario request and fetches the others when they come
  near it or the page is idle, issue 33); the answer ``{"type": "parts", "rev", "parts",
  "status", "body": {"panels", "digests", "torque_speed"}}`` (``parts``: the names asked) is a
  409 once a newer revision has been prepared. A scenario request with ``"scene": false``
  leaves the scene as it is (it is out of the page's view: in software WebGL a frame of an
  unseen scene costs ~20 ms of its process and ~30 ms of the GPU process, ``app.scene.client``);
  ``{"type": "scene"}`` shows the revision last prepared when it comes near the view.
"""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import re
from collections.abc import Callable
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
from fastapi.responses import FileResponse, Response
from pydantic import ValidationError
from starlette.background import BackgroundTask
from starlette.concurrency import run_in_threadpool

from app.config import MAX_POINTS, MAX_POINTS_LIMIT, MIN_POINTS, get_settings
from engine.anthropometry import DEVICE_MAX_KG, HEIGHT_RANGE, MASS_RANGE, PATIENT_PRESETS
from engine.params import Scenario, scenario_to_dict
from engine.presets import PRESET_ALIASES, PRESET_NOTES, PRESETS
from engine.reasons import CODES


def static_dir() -> Path:
    """The page's folder: ``static/`` of the checkout, shipped as ``exocrutch_static``."""
    spec = importlib.util.find_spec("exocrutch_static")
    if spec and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return Path(__file__).resolve().parents[2] / "static"


STATIC = static_dir()
_ASSETS = {
    "main.js": "application/javascript",
    "app.js": "application/javascript",
    "paths.js": "application/javascript",
    "verify.js": "application/javascript",
    "fixes.js": "application/javascript",
    "design.js": "application/javascript",
    "sweep.js": "application/javascript",
    "robustness.js": "application/javascript",
    "workflow.js": "application/javascript",
    "compare.js": "application/javascript",
    "drives.js": "application/javascript",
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
    from app.scene.client import client_page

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
    """Controls, defaults, presets (with the notes of the red ones and the names kept as
    aliases) and where the viser scene is served."""
    from app.scene import current_viewer
    from app.views.controls import controls

    viewer = current_viewer()
    return {
        "controls": controls(),
        "defaults": scenario_to_dict(Scenario()),
        "presets": {name: scenario_to_dict(make()) for name, make in PRESETS.items()},
        "preset_notes": PRESET_NOTES,
        "preset_aliases": PRESET_ALIASES,
        "viser": {"port": viewer.port if viewer else None},
        "max_points": MAX_POINTS,
        "patient_presets": PATIENT_PRESETS,
        "reason_codes": CODES,  # the plain words of every reason code (the sweep's legend)
        "patient_ranges": {
            "height_m": HEIGHT_RANGE,
            "mass_kg": MASS_RANGE,
            "device_kg": (0.0, DEVICE_MAX_KG),
        },
    }


def _detail(loc: list, msg: str, kind: str) -> bytes:
    """The error body every endpoint answers: ``{"detail": [{"loc", "msg", "type"}]}``."""
    return orjson.dumps({"detail": [{"loc": loc, "msg": msg, "type": kind}]})


def _check_sid(sid: str) -> None:
    if not _SID.match(sid):
        raise HTTPException(404, "unknown session id format")


def _answer(
    sid: str, body: Any, max_points: int
) -> tuple[int, bytes, str, Callable[[], None] | None]:
    """The answer to the page's ``body`` (``{"scenario": ..., "seq": n}``) for session ``sid``:
    status, JSON bytes (the payload, or ``{"detail": [...]}``), Server-Timing and the
    ``show()`` that puts it in the scene (``None`` unless 200)."""
    from app.errors import InputError, engine_errors, validation_items
    from app.schemas import ScenarioIn
    from app.web.sessions import check_parts, prepare_scenario

    def error(loc: list, msg: str, kind: str, status: int = 422) -> tuple:
        return status, _detail(loc, msg, kind), "", None

    if not isinstance(body, dict):
        return error(["body"], "must be an object", "type_error")
    seq = body.get("seq", 0)
    if not isinstance(seq, int):
        return error(["body", "seq"], "must be an integer", "type_error")
    try:
        parts = check_parts(body.get("parts"))
    except ValueError as exc:
        return error(["body", "parts"], str(exc), "value_error")
    try:
        with engine_errors():  # the REST API's messages: loc ["body", group, field]
            out = prepare_scenario(sid, body.get("scenario", {}), seq, max_points, parts)
    except ValidationError as exc:  # as REST answers a body ScenarioIn rejects
        errors = [{**e, "loc": ("body", *e["loc"])} for e in exc.errors()]
        items = validation_items(errors, ScenarioIn, in_body=True)
        return 422, orjson.dumps({"detail": items}), "", None
    except InputError as exc:
        return 422, orjson.dumps({"detail": exc.items}), "", None
    if out is None:
        return error(
            ["body", "seq"], "superseded by a newer request of this tab", "superseded", 409
        )
    payload, timing, show = out
    head = orjson.dumps({"seq": seq, "rev": int(timing["rev"]), "timing": timing})
    server_timing = ", ".join(
        f"{k.removesuffix('_ms')};dur={v:.2f}" for k, v in timing.items() if k.endswith("_ms")
    )
    return 200, head[:-1] + b"," + payload[1:], server_timing, show


@router.post("/api/v1/ui/session/{sid}/scenario")
def ui_scenario(
    sid: str,
    body: dict[str, Any] = Body(...),  # noqa: B008 (FastAPI idiom)
    max_points: int = Query(MAX_POINTS, ge=MIN_POINTS, le=MAX_POINTS_LIMIT),
) -> Response:
    """Analyse the tab's scenario, return the page payload, then show it in its viser scene."""
    _check_sid(sid)
    status, content, server_timing, show = _answer(sid, body, max_points)
    headers = {**_NO_CACHE, **({"Server-Timing": server_timing} if server_timing else {})}
    return Response(
        content,
        status_code=status,
        media_type="application/json",
        headers=headers,
        background=BackgroundTask(show) if show else None,  # the scene follows the answer
    )


@router.get("/api/v1/ui/session/{sid}")
def ui_session(sid: str) -> dict[str, Any]:
    """State of one tab's session (for tests and diagnostics)."""
    from app.web.sessions import SESSIONS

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
    from app.web.sessions import SESSIONS

    return {"count": len(SESSIONS)}


@router.post("/api/v1/ui/session/{sid}/close")
def ui_close(sid: str) -> Response:
    """The page's ``pagehide`` beacon: free the session now."""
    from app.web.sessions import SESSIONS

    _check_sid(sid)
    SESSIONS.drop(sid)
    return Response(status_code=204)


@router.websocket("/api/v1/ui/session/{sid}/ws")
async def ui_socket(ws: WebSocket, sid: str) -> None:
    """Playback time and scenario requests from the page; their answers, pairing and scene
    news to it. Closing frees the session."""
    from app.web.sessions import SESSIONS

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
            m = await queue.get()
            if isinstance(m, asyncio.Event):  # what was queued before it is sent
                m.set()
                continue
            await (ws.send_text(m.decode()) if isinstance(m, bytes) else ws.send_json(m))

    state = ws.scope["app"].state  # the app's settings (create_app)
    limit = (getattr(state, "settings", None) or get_settings()).max_body_bytes

    async def answer(msg: dict) -> None:
        """A scenario request over the socket: the same answer as the POST, then the scene."""
        mp = msg.get("max_points", MAX_POINTS)
        if isinstance(mp, int) and MIN_POINTS <= mp <= MAX_POINTS_LIMIT:
            status, content, _, show = await run_in_threadpool(_answer, sid, msg, mp)
        else:
            bounds = f"must be an integer in [{MIN_POINTS}, {MAX_POINTS_LIMIT}]"
            status, content, show = 422, _detail(["max_points"], bounds, "value_error"), None
        seq = orjson.dumps(msg.get("seq"))
        reply = b'{"type":"answer","seq":%b,"status":%d,"body":%b}' % (seq, status, content)
        queue.put_nowait(reply)
        if show is not None and msg.get("scene", True) is not False:
            # the scene's frames are built once the answer is out: a thread holding the GIL
            # would hold its send up to Python's switch interval (5 ms)
            sent = asyncio.Event()
            queue.put_nowait(sent)
            await sent.wait()
            await run_in_threadpool(show)

    def parts(msg: dict) -> bytes:
        """The parts of a shown revision the page asks for (``{"type": "parts", "rev",
        "parts"}``), answered with the names asked: 409 once the session shows a newer one (its
        answer is on its way)."""
        from app.web.sessions import check_parts, parts_of

        rev = msg.get("rev")
        try:
            names = check_parts(msg.get("parts"))
            if not isinstance(rev, int) or names is None:
                raise ValueError("needs an integer rev and a list of parts")
        except ValueError as exc:
            status, content = 422, _detail(["parts"], str(exc), "value_error")
        else:
            body = parts_of(sid, rev, names)
            status, content = (200, body) if body is not None else (409, b"null")
        head = orjson.dumps(rev if isinstance(rev, int) else None)
        asked = orjson.dumps(names if status != 422 else None)
        reply = b'{"type":"parts","rev":%b,"parts":%b,"status":%d,"body":%b}'
        return reply % (head, asked, status, content)

    async def answer_parts(msg: dict) -> None:
        queue.put_nowait(await run_in_threadpool(parts, msg))

    async def answer_scene(msg: dict) -> None:
        """``{"type": "scene"}``: the scene comes near the page's view; it shows the revision
        last prepared (its news ``{"type": "scene", "rev", …}`` as after every scenario)."""
        from app.web.sessions import show_scene

        await run_in_threadpool(show_scene, sid)

    sender = asyncio.create_task(pump())
    tasks: set[asyncio.Task] = set()
    try:
        while True:
            raw = await ws.receive_text()
            if len(raw) > limit:
                await ws.close(code=1009)  # message too big
                break
            msg = orjson.loads(raw)
            if not isinstance(msg, dict):
                continue
            kind = msg.get("type")
            if kind in ("scenario", "parts", "scene"):
                job = {"scenario": answer, "parts": answer_parts, "scene": answer_scene}[kind]
                task = asyncio.create_task(job(msg))
                tasks.add(task)
                task.add_done_callback(tasks.discard)
            elif isinstance(t := msg.get("t"), (int, float)):
                s.set_time(float(t))
    except (WebSocketDisconnect, RuntimeError, ValueError):
        pass
    finally:
        for task in (*tasks, sender):
            task.cancel()
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await asyncio.gather(*tasks, sender, return_exceptions=True)
        with contextlib.suppress(ValueError):
            s.listeners.remove(listener)
        s.sockets -= 1
        if s.sockets <= 0:  # a reload or a network blip reconnects within the grace period
            loop.call_later(GRACE_S, SESSIONS.drop_if_orphan, sid)
