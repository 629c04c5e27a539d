"""Services shared by the REST API, the page and the CLI: scenario resolution (one door: the
REST model ``ScenarioIn``, then the engine), a cached analysis whose entry carries its canonical
key, model files and MuJoCo verification. No HTTP or UI code here."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from types import ModuleType
from typing import Any

import orjson

from app.errors import Unavailable
from app.schemas import ScenarioIn, scenario_data
from engine.params import Scenario, scenario_from_dict, scenario_to_dict
from engine.pipeline import analyze
from engine.results import ALL_PARTS, Analysis

_PAPER = Scenario()


def resolve_scenario(data: dict[str, Any] | None, base: Scenario | None = None) -> Scenario:
    """Merge a partial scenario onto ``base`` (default: the paper's; raises ``ParameterError``)."""
    if not data:  # scenarios are immutable: the defaults can be shared
        return base or _PAPER
    return scenario_from_dict(data, base)


def scenario_of(data: Any, base: Scenario | None = None) -> Scenario:
    """The scenario of a request's JSON ``data`` (partial) through the REST door: validated by
    ``ScenarioIn`` (pydantic's ``ValidationError`` on a wrong type or an unknown name), then
    merged onto ``base`` (``ParameterError`` on a value the engine rejects)."""
    return resolve_scenario(scenario_data(ScenarioIn.model_validate(data)), base)


def canonical_key(sc: Scenario) -> str:
    """Canonical form of a scenario: sorted compact JSON of every field (orjson: the same text
    as ``json.dumps(..., sort_keys=True, separators=(",", ":"))``, ~10× faster)."""
    return orjson.dumps(scenario_to_dict(sc), option=orjson.OPT_SORT_KEYS).decode()


class CacheEntry:
    """One cached analysis: the ``Analysis``, its canonical ``key`` (``canonical_key``, computed
    once: what keys the values made from it elsewhere), its result dict (the JSON contract, do
    not mutate) and values derived from them on demand (e.g. serialised payloads), evicted
    together.

    The result dict is built on first use: its lists cost a Python float per sample (~10 ms
    for the paper's scenario), which the page does not need (its payload is built from
    ``arrays``, the same dict with numpy arrays)."""

    __slots__ = ("analysis", "key", "_result", "_arrays", "_derived", "cost")

    def __init__(self, analysis: Analysis, key: str, json: bytes | None = None) -> None:
        """``json``: the result's JSON if the worker made it (``analyze_payload``), kept as the
        derived value ``JSON_TAG`` (what ``POST /analysis`` answers)."""
        self.analysis = analysis
        self.key = key
        self._result: dict[str, Any] | None = None
        self._arrays: dict[str, Any] | None = None
        self._derived: dict[Hashable, Any] = {} if json is None else {JSON_TAG: json}
        self.cost = entry_cost(analysis) + (0 if json is None else len(json))

    @property
    def result(self) -> dict[str, Any]:
        """``Analysis.to_dict()`` (a benign race may build it twice; both are equal)."""
        if self._result is None:
            self._result = self.analysis.to_dict()
        return self._result

    @property
    def arrays(self) -> dict[str, Any]:
        """``Analysis.to_dict(arrays=True)``: the result dict with numpy arrays for its lists
        (``partial`` when the analysis left optional parts out: the page's entries)."""
        if self._arrays is None:
            self._arrays = self.analysis.to_dict(arrays=True, partial=True)
        return self._arrays

    @property
    def parts(self) -> frozenset[str]:
        """The optional parts the analysis computed (``engine.results.PARTS``)."""
        return self.analysis.parts

    #: Derived values kept per entry; past that they are built on every call (a client asking
    #: for many different decimations must not grow the cache without bound).
    MAX_DERIVED = 8

    def derived(self, tag: Hashable, build: Callable[[], Any]) -> Any:
        """``build()`` once per ``tag`` (a benign race may build it twice; both are equal)."""
        try:
            return self._derived[tag]
        except KeyError:
            value = build()
            if len(self._derived) < self.MAX_DERIVED:
                self._derived[tag] = value
            return value


#: The derived value of a cache entry holding its whole result as JSON bytes.
JSON_TAG = ("json", 1)

#: Consecutive steps the page and the 3-D scene play when the analysis has the whole cycle
#: (stage 3 after a stage-2 trajectory): the legs swap roles every step (issue 29).
PLAYBACK_STEPS = 3


def result_json(a: Analysis) -> bytes:
    """The result dict's JSON, byte for byte ``orjson.dumps(a.to_dict())``, serialised from
    its arrays form (``to_dict(arrays=True)``: orjson writes the numpy arrays itself, NaN as
    null as ``to_dict`` writes non-finite numbers), so no Python list of the ~400k numbers is
    built (``bench/bench_json.py``; the bytes compared in ``tests/api/test_api_compression.py``)."""
    return orjson.dumps(a.to_dict(arrays=True), option=orjson.OPT_SERIALIZE_NUMPY)


def analyze_payload(sc: Scenario) -> tuple[Analysis, bytes]:
    """``analyze(sc)`` and its result's JSON (``result_json``), both made where this runs (a
    worker process): the server's own process then neither builds the result nor serialises
    it, and a cache hit answers these bytes as they are."""
    a = analyze(sc)
    return a, result_json(a)


#: Bytes one cached number costs: a Python float in the result dict's lists (32), the numpy
#: array of the ``Analysis`` (8) and up to a few serialised payloads (~18 each).
BYTES_PER_NUMBER = 64


def entry_cost(a: Analysis) -> int:
    """Estimated memory [bytes] of one cache entry, from its sample counts: ~60 numbers per
    stage-1 sample, ~35 per stage-2 sample, 4 per path-grid point, the region raster."""
    n1, n2 = a.stage1.motion.t.size, a.stage2.t.size
    grid = a.stage2.grid_s.size
    raster = 0 if a.region.grid_separates is None else a.region.grid_separates.size
    return BYTES_PER_NUMBER * (60 * n1 + 35 * n2 + 4 * grid + raster)


class AnalysisCache:
    """Thread-safe LRU cache of analyses and their result dicts, keyed by the canonical scenario,
    bounded both in entries and in estimated bytes (a few heavy scenarios — 13 kHz sampling is
    ~80 MB each — must not exhaust a container's memory).

    Identical scenarios requested while one is being computed wait for that computation
    instead of starting another. An entry may hold an analysis without some optional parts
    (``engine.results.PARTS``: the page asks only for those it shows, issue 33); a request for
    parts it lacks computes them with the ones it has and replaces it.
    """

    def __init__(self, maxsize: int = 64, max_bytes: int = 512 * 2**20) -> None:
        self.maxsize = maxsize
        self.max_bytes = max_bytes
        self.bytes = 0
        self._items: OrderedDict[str, CacheEntry] = OrderedDict()
        self._pending: dict[str, tuple[frozenset[str], Future[CacheEntry]]] = {}
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def lookup(
        self, sc: Scenario, key: str | None = None, parts: frozenset[str] = ALL_PARTS
    ) -> CacheEntry | None:
        """The cached entry of ``sc`` (``key``: its ``canonical_key`` if known) with at least
        the optional ``parts`` if there is one (counted as a hit); never computes."""
        key = key or canonical_key(sc)
        with self._lock:
            item = self._items.get(key)
            if item is None or not parts <= item.parts:
                return None
            self._items.move_to_end(key)
            self.hits += 1
            return item

    def pending(
        self, sc: Scenario, key: str | None = None, parts: frozenset[str] = ALL_PARTS
    ) -> Future[CacheEntry] | None:
        """The computation of ``sc`` with at least ``parts`` in progress, if there is one (to
        wait on elsewhere)."""
        key = key or canonical_key(sc)
        with self._lock:
            got = self._pending.get(key)
            return got[1] if got is not None and parts <= got[0] else None

    def entry(
        self,
        sc: Scenario,
        compute: Callable[[Scenario], Analysis | tuple[Analysis, bytes]] | None = None,
        key: str | None = None,
        parts: frozenset[str] = ALL_PARTS,
    ) -> tuple[CacheEntry, bool]:
        """The cache entry of ``sc`` (``key``: its ``canonical_key`` if known) with at least the
        optional ``parts`` and whether it was already there (or being computed); a miss is
        computed by ``compute`` (default ``analyze`` here with those parts and any the cached
        entry has; the API passes one that runs ``analyze_payload`` in a worker process, whose
        JSON the entry keeps, with every part).

        Raises what ``analyze`` raises (``ParameterError``, ``ReachabilityError``).
        """
        key = key or canonical_key(sc)
        while True:
            with self._lock:
                item = self._items.get(key)
                if item is not None and parts <= item.parts:
                    self._items.move_to_end(key)
                    self.hits += 1
                    return item, True
                pending = self._pending.get(key)
                if pending is None:
                    wanted = parts | (item.parts if item is not None else frozenset())
                    future: Future[CacheEntry] = Future()
                    self._pending[key] = (wanted, future)
                    break
            # being computed: wait for it; if it lacks parts asked for here, compute them
            got = pending[1].result()
            if parts <= got.parts:
                with self._lock:
                    self.hits += 1
                return got, True
        try:
            if compute is not None:
                made = compute(sc)
            else:  # every part is analyze's default
                made = analyze(sc) if wanted == ALL_PARTS else analyze(sc, parts=wanted)
            new = (
                CacheEntry(made[0], key, made[1])
                if isinstance(made, tuple)
                else CacheEntry(made, key)
            )
        except BaseException as exc:
            with self._lock:
                del self._pending[key]
            future.set_exception(exc)
            raise
        with self._lock:
            self.misses += 1
            old = self._items.pop(key, None)
            if old is not None:
                self.bytes -= old.cost
            self._items[key] = new
            self.bytes += new.cost
            while len(self._items) > 1 and (
                len(self._items) > self.maxsize or self.bytes > self.max_bytes
            ):
                self.bytes -= self._items.popitem(last=False)[1].cost
            del self._pending[key]
        future.set_result(new)
        return new, False

    def clear(self) -> None:
        with self._lock:
            self._items.clear()
            self.bytes = 0


CACHE = AnalysisCache()


def analysis(sc: Scenario) -> Analysis:
    """The (cached) analysis object of ``sc``."""
    return CACHE.entry(sc)[0].analysis


def analysis_dict(sc: Scenario) -> dict[str, Any]:
    """The (cached) result dict of ``sc`` (the JSON contract). Do not mutate it."""
    return CACHE.entry(sc)[0].result


def _engine_module(name: str, what: str) -> ModuleType:
    """``engine.export`` or ``engine.verify``, imported when first used: with ``-X importtime``
    after ``engine.pipeline`` they add 0.24 s and 1.5 s (MuJoCo) to the start of every process
    that imports this module (the CLI, the API's analysis workers), which analyses never need.
    A module that is not installed is ``Unavailable``."""
    try:
        if name == "engine.export":
            from engine import export as module
        elif name == "engine.verify":
            from engine import verify as module
        else:
            raise ValueError(f"not an optional engine module: {name}")
    except ModuleNotFoundError as exc:
        if exc.name not in (name, name.rpartition(".")[0]):
            raise  # the module exists but one of its own imports is missing: a real error
        raise Unavailable(f"{what} is not available: {name} is not installed") from exc
    return module


MODEL_FORMATS = ("urdf", "mjcf", "osim")


def model_file(sc: Scenario, fmt: str) -> str:
    """The model file of ``sc`` as text: ``fmt`` is ``"urdf"``, ``"mjcf"`` or ``"osim"``
    (OpenSim 4; engine.export)."""
    if fmt not in MODEL_FORMATS:
        raise ValueError(f"format must be one of {', '.join(MODEL_FORMATS)}, got {fmt!r}")
    export = _engine_module("engine.export", "model export")
    return getattr(export, f"to_{fmt}")(sc)


def verification(sc: Scenario) -> Any:
    """The MuJoCo verification report of ``sc`` (``.passed``; a few seconds) of the cached
    analysis (``engine.verify.verify_all``)."""
    return _engine_module("engine.verify", "MuJoCo verification").verify_all(sc, analysis(sc))


def walk(
    sc: Scenario,
    steps: int,
    closed: bool,
    progress: Callable[[int], None] | None = None,
    perturbation: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """``steps`` consecutive steps of ``sc`` closed loop (or with the controllers off) in MuJoCo,
    per step whether it succeeded and why not (``engine.verify.walk.walk``, MODEL.md N-S3.13),
    under ``perturbation`` (``engine.perturbation.Perturbation``'s fields: its delay and noise;
    ``ParameterError`` naming a bad one). Sampled plants: the job kind ``walk``."""
    _engine_module("engine.verify", "MuJoCo verification")  # Unavailable without MuJoCo
    from engine.perturbation import Perturbation
    from engine.verify.walk import walk as run

    pert = Perturbation(**(perturbation or {}))
    return run(sc, steps, closed=closed, perturbation=pert, progress=progress)


def verification_table(report: Any) -> str:
    """The engine's text table of a verification report (``engine.verify.format_table``)."""
    return _engine_module("engine.verify", "MuJoCo verification").format_table(report)


def verification_dict(report: Any, data: bool = False) -> dict[str, Any]:
    """A verification report as plain data: ``passed``, the ``checks`` (name, max_abs, scale,
    error, tol, relative, unit, passed), the ``notes``, the text ``table`` and, if ``data``,
    the compared arrays (``engine.verify.Report.to_dict``)."""
    return report.to_dict(data=data)
