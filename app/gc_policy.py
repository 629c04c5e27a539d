"""One ``gc.freeze()`` after start-up; CPython's automatic garbage collection stays on.

The objects that exist once the app has started (modules, numpy, viser, the routes) live as long
as the process; frozen, no collection traverses them again, while reference counting still
frees them. Requests allocate result dicts whose lists are built lazily and hold no reference
cycles, so CPython's automatic full collection has little to do: ``bench/bench_gc.py`` saw no
full collection inside a request in 400 new analyses (2 rounds) under any policy, and the
single freeze was within noise of the former idle-time collector (p50 10.2 vs 10.3 ms, p95 17.0
vs 18.6 ms, this 2-core machine shared with other work), which is why that collector (a thread
deferring full collections to idle time) was removed.

That bench analyses before it freezes. A server froze before its first request, which then
created ~60,000 long-lived objects of its own (the modules it imports on first use, numba's
compiled functions loaded from their cache): those were left to the automatic collection,
whose first full pass (~40 ms) fell inside a slider change some 35 changes later
(``docs/performance.md``, tenth session; ``bench/bench_gc.py --startup``). ``warm`` runs that
first request's path before the freeze.
"""

from __future__ import annotations

import gc
from collections.abc import Callable


def freeze_startup_objects(warm: Callable[[], object] | None = None) -> int:
    """Run ``warm()`` (what the first request would create lazily), collect once, then move
    every surviving object to the permanent generation (``gc.freeze``); returns how many
    objects are frozen."""
    if warm is not None:
        warm()
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
