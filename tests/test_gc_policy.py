"""app.gc_policy: the objects alive after start-up, with those the first request creates, are
frozen once; automatic collection stays."""

from __future__ import annotations

import gc
import subprocess
import sys
import textwrap
import weakref
from pathlib import Path

from fastapi.testclient import TestClient

from app.config import Settings
from app.gc_policy import freeze_startup_objects
from app.main import create_app


class _Node:
    """A reference cycle (``self.me = self``) whose collection a weakref reveals."""

    def __init__(self) -> None:
        self.me = self


def test_startup_objects_are_frozen_and_later_cycles_still_collected() -> None:
    before = gc.get_threshold()
    keep = [[i] for i in range(10_000)]
    try:
        assert freeze_startup_objects() >= len(keep)
        assert gc.get_threshold() == before  # automatic collection unchanged
        new = _Node()
        ref = weakref.ref(new)
        del new
        gc.collect()
        assert ref() is None  # allocated after the freeze: collected as usual
    finally:
        gc.unfreeze()
    assert gc.get_freeze_count() == 0


def test_the_app_freezes_at_start_and_thaws_at_shutdown() -> None:
    gc.unfreeze()
    with TestClient(create_app(Settings())) as client:
        assert gc.get_freeze_count() > 0
        assert client.get("/api/v1/health").status_code == 200
    assert gc.get_freeze_count() == 0
    with TestClient(create_app(Settings(gc_freeze=False))):
        assert gc.get_freeze_count() == 0


def test_a_warm_up_runs_before_the_freeze() -> None:
    made: list[list[int]] = []

    def warm() -> None:
        made.extend([i] for i in range(10_000))

    try:
        assert freeze_startup_objects(warm) >= len(made) == 10_000
        tracked = {id(o) for o in gc.get_objects()}  # frozen objects are in no generation
        assert not any(id(x) in tracked for x in made)
    finally:
        gc.unfreeze()


#: A server's start and its page's first scenario request in a fresh interpreter, printing how
#: many objects the collector then tracks (those it would traverse in a full collection);
#: ``cold`` starts without the first request's warm-up.
_PROBE = """
import gc
import sys

from fastapi.testclient import TestClient

import app.main
from app.config import Settings

if __name__ == "__main__":
    if sys.argv[1] == "cold":
        app.main.first_request = lambda: None
    with TestClient(app.main.create_app(Settings())) as client:
        url = "/api/v1/ui/session/probe/scenario"
        r = client.post(url, json={"scenario": {"body": {"M4": 6.0}}, "seq": 1})
        assert r.status_code == 200, r.text
        gc.collect()
        print(len(gc.get_objects()))
"""


def test_the_first_request_leaves_little_for_the_collector(tmp_path: Path) -> None:
    """The objects the first page request creates for good (its modules, numba's compiled
    functions) are frozen at start: without the warm-up the collector tracks ~70,000 objects
    after it (its first full collection took ~40 ms inside a slider change), with it ~10,000."""
    probe = tmp_path / "probe.py"
    probe.write_text(textwrap.dedent(_PROBE))
    root = Path(__file__).resolve().parents[1]

    def tracked(mode: str) -> int:
        out = subprocess.run(
            [sys.executable, str(probe), mode],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
            env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        )
        return int(out.stdout.split()[-1])

    warm, cold = tracked("warm"), tracked("cold")
    assert warm < cold / 3, (warm, cold)
