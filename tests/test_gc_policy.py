"""app.gc_policy: the objects alive after start-up are frozen once; automatic collection stays."""

from __future__ import annotations

import gc
import weakref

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
