"""Per-tab state of the browser app: one ``Session`` per page load (a random id the page makes).

A session holds the tab's current scenario (as frames for playback), its playback time and the
viser client paired with it (the page's iframe connects to viser with the session id in its
websocket path, see ``app.scene``). The page keeps a websocket open to the API while it lives;
when it closes (tab closed or reloaded) the session is dropped. Sessions nobody holds open are
reaped after ``IDLE_S``.

``prepare_scenario`` is the service behind ``POST /api/v1/ui/session/{id}/scenario`` and the
scenario requests on the page's socket: it reads the scenario through the REST door
(``app.services.scenario_of``: ``ScenarioIn``, then the engine), runs the cached analysis (the REST
API's cache, with only the optional analysis parts the answer reads: ``analysis_parts``, the others
computed when a part asked for later reads them; the cache entry carries the scenario's canonical
key, computed once, which keys the payloads and frames made from it), builds the page payload
(``app.views.page``: its base and the parts the page named, ``PagePayload``; the session keeps it,
for the parts the page asks for later, ``parts_of``) and returns it with a ``show()`` that builds
the playback frames and puts them in the paired viser client. Per session the requests are
serialised and a request that a newer one has overtaken returns ``None`` without touching the scene
(latest value wins). Both call ``show()`` after the answer is sent: the page starts drawing its
plots while the frames are built and the scene updates, instead of waiting for them first. The
page's socket leaves it out while the scene is out of the page's view and asks for it when the
scene comes near (``show_scene``).
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import orjson

from app.config import MAX_POINTS
from app.scene.frames import Frames, build_frames
from app.services import CACHE, CacheEntry, scenario_of
from app.views.figures import PANEL_PARTS, PANELS
from app.views.page import LAZY_PARTS, PLANE, analysis_parts, page_base, torque_speed

IDLE_S = 120.0


class _LRU:
    """A small thread-safe LRU keyed by the canonical scenario (``CacheEntry.key``)."""

    def __init__(self, maxsize: int = 64) -> None:
        self.maxsize = maxsize
        self._d: OrderedDict[tuple, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: tuple, make: Callable[[], Any]) -> tuple[Any, bool]:
        with self._lock:
            if key in self._d:
                self._d.move_to_end(key)
                return self._d[key], True
        value = make()
        with self._lock:
            self._d[key] = value
            while len(self._d) > self.maxsize:
                self._d.popitem(last=False)
        return value, False


PAYLOADS = _LRU(64)  # up to ~0.25 MB each
FRAMES = _LRU(16)  # ~0.7 MB each


@dataclass
class Session:
    """State of one browser tab."""

    sid: str
    compute_lock: threading.Lock = field(default_factory=threading.Lock)
    scene_lock: threading.Lock = field(default_factory=threading.Lock)
    seq_lock: threading.Lock = field(default_factory=threading.Lock)
    latest_seq: int = -1
    rev: int = 0
    frames: Frames | None = None  # the playback frames of revision ``frames_rev``
    frames_rev: int = 0
    payload: tuple[int, PagePayload] | None = None  # the page payload of revision ``rev``
    t: float = 0.0
    scene: Any = None  # app.scene.scene.ClientScene of the paired viser client
    client_id: int | None = None
    sockets: int = 0
    last_seen: float = field(default_factory=time.monotonic)
    listeners: list[tuple[asyncio.AbstractEventLoop, asyncio.Queue]] = field(default_factory=list)

    def notify(self, message: dict) -> None:
        """Push ``message`` to the page websockets of this session (thread-safe)."""
        for loop, queue in list(self.listeners):
            with contextlib.suppress(RuntimeError):  # the loop has closed
                loop.call_soon_threadsafe(queue.put_nowait, message)

    def set_time(self, t: float) -> None:
        """Playback time [s] from the page; poses the paired scene."""
        self.t = float(t)
        self.last_seen = time.monotonic()
        scene = self.scene
        if scene is not None:
            scene.set_time(self.t)


class SessionRegistry:
    """All live sessions."""

    def __init__(self) -> None:
        self._s: dict[str, Session] = {}
        self._paired: dict[str, tuple[int, Any]] = {}  # sid -> (viser client id, its scene)
        self._lock = threading.Lock()

    def get(self, sid: str, create: bool = True) -> Session | None:
        with self._lock:
            s = self._s.get(sid)
            if s is None and create:
                self._reap_locked()
                s = self._s[sid] = Session(sid)
                if sid in self._paired:  # the page came back (its socket had dropped)
                    s.client_id, s.scene = self._paired[sid]
            if s is not None:
                s.last_seen = time.monotonic()
            return s

    def drop(self, sid: str) -> None:
        with self._lock:
            self._s.pop(sid, None)

    def drop_if_orphan(self, sid: str) -> None:
        """Drop ``sid`` if no page socket holds it (after the page's socket closed)."""
        with self._lock:
            s = self._s.get(sid)
            if s is not None and s.sockets <= 0:
                del self._s[sid]

    def ids(self) -> list[str]:
        with self._lock:
            return list(self._s)

    def __len__(self) -> int:
        with self._lock:
            return len(self._s)

    def _reap_locked(self) -> None:
        now = time.monotonic()
        for sid, s in list(self._s.items()):
            if s.sockets == 0 and s.scene is None and now - s.last_seen > IDLE_S:
                del self._s[sid]

    # -- pairing with viser clients (called by app.scene)

    def attach(self, sid: str, client_id: int, scene: Any) -> Session:
        with self._lock:
            self._paired[sid] = (client_id, scene)
        s = self.get(sid)
        assert s is not None
        s.scene, s.client_id = scene, client_id
        if s.frames is not None:
            scene.show(s.frames, s.frames_rev, s.t)
        s.notify({"type": "viewer", "connected": True, "client_id": client_id, "rev": s.rev})
        return s

    def detach(self, sid: str, client_id: int) -> None:
        with self._lock:
            if self._paired.get(sid, (None,))[0] == client_id:
                del self._paired[sid]
        s = self.get(sid, create=False)
        if s is not None and s.client_id == client_id:
            s.scene, s.client_id = None, None
            s.notify({"type": "viewer", "connected": False})


SESSIONS = SessionRegistry()


class PagePayload:
    """The page payload of one cache entry at one ``max_points`` (``app.views.page``): its
    base (``page_base``: verdicts, tables, summary) and each of ``LAZY_PARTS`` (a panel's
    Plotly spec, a drive's torque–speed plane), each built and serialised once, when first
    asked for. A panel's spec comes with a digest: the page skips redrawing a panel whose digest it
    already shows (a change of μ, say, leaves figs. 7, 8, 11, 12 as they are). The entry may
    lack optional analysis parts a panel reads (``PANEL_PARTS``): that panel is built from the
    scenario's entry with every part (``CACHE.entry``), computed then if need be."""

    def __init__(self, entry: CacheEntry, max_points: int) -> None:
        self._entry, self._max_points = entry, max_points
        self._base: dict | None = None
        self._parts: dict[str, bytes] = {}
        self._lock = threading.Lock()

    @property
    def entry(self) -> CacheEntry:
        """The cache entry it is made from (with every part once a part needed them)."""
        return self._entry

    def _arrays(self, name: str = "") -> dict:
        """The result's arrays form that part ``name`` can be built from (``""``: the base)."""
        entry = self._entry
        if not PANEL_PARTS.get(name, frozenset()) <= entry.parts:
            entry = CACHE.entry(entry.analysis.scenario, key=entry.key)[0]
            self._entry = entry  # the same numbers, with every part (engine.pipeline.analyze)
        return entry.arrays

    def _part(self, name: str) -> bytes:
        with self._lock:
            body = self._parts.get(name)
        if body is None:
            arrays = self._arrays(name)
            if name.startswith(PLANE):
                actuator = name[len(PLANE) :]
                spec = torque_speed(arrays, self._max_points, [actuator])[actuator]
            else:
                spec = PANELS[name](arrays, self._max_points)
            body = orjson.dumps(spec, option=orjson.OPT_SERIALIZE_NUMPY)
            with self._lock:
                self._parts[name] = body
        return body

    def parts(self, names: Iterable[str]) -> dict:
        """``{"panels": {...}, "digests": {...}}`` of the panels in ``names`` and, under
        ``torque_speed``, the planes named (``PLANE`` + actuator) that the result has, as
        ``orjson.Fragment``s."""
        out: dict[str, Any] = {"panels": {}, "digests": {}}
        sized = (self._arrays().get("sizing") or {}).get("actuators", {})
        for name in names:
            if name.startswith(PLANE):
                if name[len(PLANE) :] in sized:
                    planes = out.setdefault("torque_speed", {})
                    planes[name[len(PLANE) :]] = orjson.Fragment(self._part(name))
                continue
            body = self._part(name)
            out["panels"][name] = orjson.Fragment(body)
            out["digests"][name] = hashlib.blake2b(body, digest_size=8).hexdigest()
        return out

    def body(self, names: Iterable[str] | None = None) -> bytes:
        """The answer to a scenario request: the base and the parts in ``names`` (``None``:
        all of them, the whole ``page_payload``)."""
        if self._base is None:
            self._base = page_base(self._arrays())
        parts = self.parts(self._every() if names is None else names)
        return orjson.dumps({**self._base, **parts}, option=orjson.OPT_SERIALIZE_NUMPY)

    def _every(self) -> list[str]:
        """Every part of this result: the panels and the planes of its sized actuators."""
        sized = (self._arrays().get("sizing") or {}).get("actuators", {})
        return [*PANELS, *(PLANE + a for a in sized)]


def check_parts(names: Any) -> list[str] | None:
    """``names`` as the list of ``LAZY_PARTS`` a page asks for (``None``: all of them);
    raises ``ValueError`` naming what is wrong."""
    if names is None:
        return None
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ValueError("must be a list of part names")
    unknown = sorted(set(names) - set(LAZY_PARTS))
    if unknown:
        raise ValueError(f"unknown parts {', '.join(unknown)}; known: {', '.join(LAZY_PARTS)}")
    return list(dict.fromkeys(names))


def payload_of(entry: CacheEntry, max_points: int = MAX_POINTS) -> tuple[PagePayload, bool]:
    """The page payload of a cache entry (kept under the entry's key) and whether it was."""
    return PAYLOADS.get((entry.key, max_points), lambda: PagePayload(entry, max_points))


def parts_of(sid: str, rev: int, names: list[str]) -> bytes | None:
    """The parts ``names`` of session ``sid``'s scenario revision ``rev`` as JSON bytes
    (``PagePayload.parts``); ``None`` if the session shows another revision by now."""
    s = SESSIONS.get(sid, create=False)
    shown = None if s is None else s.payload
    if shown is None or shown[0] != rev:
        return None
    return orjson.dumps(shown[1].parts(names))


def prepare_scenario(
    sid: str,
    data: dict,
    seq: int,
    max_points: int = MAX_POINTS,
    parts: list[str] | None = None,
) -> tuple[bytes, dict[str, float], Callable[[], None]] | None:
    """Validate and analyse ``data`` for session ``sid`` and make it the session's scenario:
    the page payload, where the time went and a ``show()`` that puts it in the paired scene;
    ``None`` if overtaken by a newer request. Raises pydantic's ``ValidationError`` for input
    ``ScenarioIn`` rejects, ``ParameterError``/``ReachabilityError`` (and other engine
    ``ValueError``s) for input the engine rejects; the session keeps its last good result
    then."""
    s = SESSIONS.get(sid)
    assert s is not None
    with s.seq_lock:
        s.latest_seq = max(s.latest_seq, seq)
    with s.compute_lock:  # one computation per session at a time; the overtaken ones skip it
        if seq < s.latest_seq:
            return None
        t0 = time.perf_counter()
        # the analysis parts this answer reads; the others when a part asked later reads them
        entry = CACHE.entry(scenario_of(data), parts=analysis_parts(parts))[0]
        t_analysis = time.perf_counter()
        payload, hit = payload_of(entry, max_points)
        body = payload.body(parts)
        timing = {
            "compute_ms": 1e3 * (t_analysis - t0),
            "payload_ms": 1e3 * (time.perf_counter() - t_analysis),
            "payload_cached": float(hit),
        }
        if seq < s.latest_seq:
            return None
        s.rev += 1
        rev = s.rev
        s.payload = (rev, payload)
        timing["server_ms"] = 1e3 * (time.perf_counter() - t0)
        timing["rev"] = rev
        timing["paired"] = float(s.scene is not None)

    return body, timing, lambda: _show(s, rev, entry)


def show_scene(sid: str) -> None:
    """Show session ``sid``'s revision last prepared in its scene, unless it already shows it:
    the page leaves the scene out of its scenario requests while the scene is out of view
    (``{"scene": false}``, ``app.web.ui``) and asks for it when it comes near."""
    s = SESSIONS.get(sid, create=False)
    shown = None if s is None else s.payload
    if shown is not None and s.frames_rev != shown[0]:
        _show(s, shown[0], shown[1].entry)


def _show(s: Session, rev: int, entry: CacheEntry) -> None:
    """Build the playback frames of ``entry`` and show them as revision ``rev`` in ``s``'s
    paired scene, unless a newer one came meanwhile; tell the page (its websocket) with the
    scene's timing."""
    if s.rev != rev:
        return
    t1 = time.perf_counter()
    frames, _ = FRAMES.get((entry.key,), lambda: build_frames(entry.analysis))
    frames_ms = 1e3 * (time.perf_counter() - t1)
    with s.scene_lock:
        if s.rev != rev:
            return
        lo, hi = frames.span
        if not lo <= s.t <= hi:
            s.t = lo
        s.frames, s.frames_rev = frames, rev
        t2, wall = time.perf_counter(), time.time()
        scene = s.scene
        if scene is not None:
            scene.show(frames, rev, s.t)
        s.notify(
            {
                "type": "scene",
                "rev": rev,
                "paired": scene is not None,
                "frames_ms": frames_ms,
                "scene_ms": 1e3 * (time.perf_counter() - t2),
                # epoch ms when the update began to go out (viser's thread may send it and
                # the scene draw it before this thread runs again), for end-to-end timing
                "sent_wall_ms": 1e3 * wall,
            }
        )
