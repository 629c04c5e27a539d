"""The browser benchmark runs from a clean checkout with both drivers and measures every change
(its times are not asserted on: tests never judge wall time)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from browser_helpers import CHROMIUM

ROOT = Path(__file__).resolve().parents[2]
CHANGES = 3


def _bench(tmp_path: Path, *opts: str) -> tuple[subprocess.CompletedProcess, dict]:
    """``bench/bench_browser.py --changes CHANGES --probe 3 OPTS`` and the JSON it wrote."""
    if not Path(CHROMIUM).exists():
        pytest.skip(f"no chromium at {CHROMIUM}")
    out = tmp_path / "bench.json"
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "bench" / "bench_browser.py"),
            f"--changes={CHANGES}",
            "--probe=3",
            f"--out={out}",
            *opts,
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    return run, json.loads(out.read_text())


def _check_run(got: dict, driver: str) -> None:
    """One run measured every change: new scenarios, then the same ones revisited."""
    assert got["driver"] == driver
    rows = got["rows"]
    assert [r["series"].split()[0] for r in rows] == ["new"] * CHANGES + ["revisited"] * CHANGES
    values = [r["value"] for r in rows]
    assert values[CHANGES:] == values[:CHANGES][::-1] and len(set(values)) == CHANGES
    for r in rows:
        # Each change reached the plots and the scene, after its answer was drawn.
        assert math.isfinite(r["scene"]) and r["scene"] > 0, r
        assert r["total"] == max(r["plots"], r["scene"])
        # the panels in view are painted first, every panel (all_plots) after it is drawn
        assert r["all_plots"] >= r["render"] > 0 and r["all_plots"] >= r["plots"] > 0
        assert r["scene_client"] > 0
        # the modes are those of the panels this answer drew (those near the view), each timed
        panels = {"fig7", "fig8", "fig9", "fig11", "fig12", "phase", "feet", "stage3", "cycle"}
        drawn = {k.removeprefix("panel:") for k in r if k.startswith("panel:")}
        assert set(r["modes"]) == drawn <= panels
    # New scenarios were computed, revisited ones came from the cache.
    assert all(r["compute"] > 1.0 for r in rows[:CHANGES])
    assert got["miss"]["n"] == got["hit"]["n"] == CHANGES
    # The machine probes ran the analysis before and after the browser.
    probes = got["machine"]["probes"]
    assert len(probes) == 2 and all(p["n"] == 3 and 0 < p["p50"] <= p["max"] for p in probes)


def test_bench_browser_measures_every_change_with_devtools(tmp_path: Path) -> None:
    run, got = _bench(tmp_path, "--driver=devtools")
    assert "driver devtools" in run.stdout and "machine: the analysis alone" in run.stdout
    _check_run(got, "devtools")


def test_bench_browser_repeats_and_pools(tmp_path: Path) -> None:
    """``--repeat``: whole runs (the page driver) in their own processes, each measuring every
    change, and every change pooled per series."""
    run, got = _bench(tmp_path, "--driver=page", "--repeat=2")
    assert len(got["runs"]) == 2
    for one in got["runs"]:
        _check_run(one, "page")
    for key in ("miss", "hit"):
        pooled = got["pooled"][key]
        rows = [r for g in got["runs"] for r in g["rows"] if r["series"] == pooled["label"]]
        totals = [r["total"] for r in rows]
        assert pooled["n"] == len(totals) == 2 * CHANGES
        assert min(totals) <= pooled["p50"] <= pooled["p95"] <= max(totals)
        assert pooled["runs_p95"] == [g[key]["total"]["p95"] for g in got["runs"]]
    assert run.stdout.count("run ") >= 2 and f"{2 * CHANGES} changes in 2 runs" in run.stdout
