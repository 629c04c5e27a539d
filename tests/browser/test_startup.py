"""The page's start-up is deterministic (issue "A clinician's first hour", item 1): every part
of the page is on screen once the first analysis is drawn, and a shared link restores its
scenario, however late the later scripts arrive.

The later scripts are held back by Playwright's ``route``, one on each of 8 fresh loads (each
script once, every other load a shared link), while the UI config (what the first analysis
waits for) is answered at once: with the old classic scripts the page fired ``exo:init`` before
workflow.js and compare.js had run and came up without half its groups (measured: 4 of 4 fresh
visits on a busy machine)."""

from __future__ import annotations

import math
import time

import pytest
from browser_helpers import Console

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: Scripts evaluated after app.js, each delayed on its way to the page.
LATE = ("verify", "fixes", "design", "sweep", "robustness", "workflow", "compare", "drives")
#: What each late part puts on the page (a selector each), checked on every load.
PARTS = {
    "patient group": "[data-group=patient]",
    "saved scenarios": "[data-group=saved]",
    "share link": "[data-testid=share-url]",
    "per-body-mass toggle": "[data-testid=normalise]",
    "CSV per figure": "[data-csv=fig8]",
    "compare": "[data-testid=compare]",
    "report in Downloads": "#downloads [data-report=pdf]",
    "sweep": "[data-testid=sweep]",
    "robustness": "[data-testid=robustness]",
    "designer": "[data-testid=design-panel]",
    "fixes": "[data-testid=fixes]",
    "verify": "[data-testid=verify]",
    "drives": "[data-testid=drives]",
}
LOADS = len(LATE)  # each late script held back once
LINK = {"gait.d": 0.3, "bounds.tau5_max": 1800.0, "friction.mu_crutch": 0.8}


def _delay_late_scripts(page, delays: dict[str, float]) -> None:
    def hold(route) -> None:
        name = route.request.url.rsplit("/", 1)[-1].removesuffix(".js")
        time.sleep(delays.get(name, 0.0))
        route.continue_()

    page.route("**/assets/*.js", hold)


def _no_scene(page) -> None:
    """The 3-D scene's client is not what this test is about: an empty page in its frame keeps
    LOADS software-WebGL start-ups out of the run."""
    page.route("**/scene/**", lambda r: r.fulfill(content_type="text/html", body="<!doctype html>"))


def test_every_part_and_a_shared_link_survive_late_scripts(page, live):
    console = Console(page)
    page.set_default_timeout(90_000)
    query = "&".join(f"{k}={v}" for k, v in LINK.items())
    missing: list[tuple[int, list[str]]] = []
    _no_scene(page)
    for load in range(LOADS):
        # One late script is held back on each load, a different one each time.
        delays = {LATE[load % len(LATE)]: 0.6}
        page.unroute("**/assets/*.js")
        _delay_late_scripts(page, delays)
        link = load % 2 == 1  # every other load opens the shared link
        page.goto(live.url + "/" + (f"?{query}" if link else ""))
        page.wait_for_selector("body[data-ready='1']")
        absent = [what for what, sel in PARTS.items() if page.locator(sel).count() == 0]
        if absent:
            missing.append((load, absent))
        if link:
            values = page.evaluate("window.exo.data.scenario")
            for path, want in LINK.items():
                group, field = path.split(".")
                assert math.isclose(values[group][field], want, rel_tol=1e-12), (load, path)
            # Nothing rewrote the address back to the paper's default.
            search = page.evaluate("location.search")
            for path in LINK:
                assert path in search, (load, search)
    assert missing == [], missing
    assert console.errors == []
