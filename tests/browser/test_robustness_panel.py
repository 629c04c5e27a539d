"""static/robustness.js on the real job API (``POST /api/v1/robustness``, then
``GET /api/v1/jobs/{id}``): a small Monte Carlo on a feasible scenario runs from the panel with
progress; the success rates, the fan charts, the histogram and the worst run's efforts show the
numbers of the job's result as the API returns it; a second job is cancelled."""

from __future__ import annotations

import math

import numpy as np
import pytest
from browser_helpers import Console, load_friction_options, open_app

pytestmark = [pytest.mark.browser, pytest.mark.slow]

#: The defaults are infeasible (the crutch tip needs μ 1.31 in stage 1); this plan is not.
FEASIBLE = {
    "friction": {"mu_crutch": 2.5, "mu_foot": 0.6},
    "options": {"stage2_contacts": "legs_welded"},
}
SAMPLES = 3


def _api_job(page, job: str) -> dict:
    return page.evaluate("async (id) => (await fetch(`/api/v1/jobs/${id}`)).json()", job)


def _trace(page, plot: str, name: str, axis: str = "y") -> dict:
    """The drawn trace ``name`` on ``axis`` of the Plotly figure ``plot`` (its data as given)."""
    data = page.evaluate(
        "(id) => document.getElementById(id).data.map(t => ({name: t.name, yaxis: t.yaxis,"
        " x: t.x, y: t.y}))",
        plot,
    )
    return next(t for t in data if t["name"] == name and (t["yaxis"] or "y") == axis)


def _none_to_nan(xs: list) -> np.ndarray:
    return np.array([math.nan if v is None else v for v in xs], dtype=float)


def test_robustness_runs_shows_the_result_and_cancels(page, live, artifacts):
    console = Console(page)
    open_app(page, live)
    load_friction_options(page, FEASIBLE)
    panel = page.get_by_test_id("robustness")
    panel.scroll_into_view_if_needed()
    page.get_by_test_id("robust-samples").fill(str(SAMPLES))
    page.get_by_test_id("robust-mass_error").fill("5")  # ±5 %
    page.get_by_test_id("robust-seed").fill("3")
    page.get_by_test_id("robust-push-search").uncheck()
    page.get_by_test_id("robust-run").click()
    page.wait_for_function("() => window.exoRobust.status === 'done'", timeout=240_000)
    assert (
        page.get_by_test_id("robust-status").inner_text() == f"{SAMPLES} / {SAMPLES} plants · done"
    )
    seen = page.evaluate("window.exoRobust.seen")
    assert seen == sorted(seen) and seen[-1] == SAMPLES
    assert page.evaluate("document.querySelector('[data-testid=robust-progress]').value") == SAMPLES

    job = _api_job(page, page.evaluate("window.exoRobust.job"))
    r = job["result"]["summary"]
    assert job["request"]["perturbation"]["mass_error"] == pytest.approx(0.05, rel=1e-12)
    assert job["request"]["seed"] == 3 and r["samples"] == SAMPLES and r["nominal"]["feasible"]

    # the success rates as the API reports them; feedback holds the plan where open loop fails
    for loop in ("open_loop", "closed_loop"):
        shown = page.get_by_test_id(f"robust-rate-{loop}").inner_text()
        rate = r[loop]["success_rate"]
        assert f"{float(f'{100 * rate:.4g}'):g} %" in shown
        p95 = r[loop]["tip_error_max_m"]["p95"]
        p95_text = "∞ (diverged)" if p95 is None else f"{float(f'{1000 * p95:.3g}'):g} mm"
        assert f"p95 {p95_text}" in shown
    assert r["closed_loop"]["success_rate"] > r["open_loop"]["success_rate"]

    # fan charts: the envelopes of the result, the plan beside them
    env = r["closed_loop"]["envelopes"]
    names = {"p5": "closed loop p5", "p95": "closed loop p5–p95", "p50": "closed loop p50"}
    for band, name in names.items():  # the p95 line carries the band's fill and legend
        tx = _trace(page, "plot-robust-tip", name)
        assert tx["x"] == env["stage2"]["t"]
        np.testing.assert_allclose(
            _none_to_nan(tx["y"]), _none_to_nan(env["stage2"]["tip_x_m"][band])
        )
    tz = _trace(page, "plot-robust-tip", "closed loop p50", "y2")
    np.testing.assert_allclose(_none_to_nan(tz["y"]), _none_to_nan(env["stage2"]["tip_z_m"]["p50"]))
    th = _trace(page, "plot-robust-theta4", "closed loop p50", "y2")
    np.testing.assert_allclose(
        _none_to_nan(th["y"]),
        np.degrees(_none_to_nan(env["stage2"]["theta4_rad"]["p50"])),
        rtol=1e-12,
    )
    open_env = r["open_loop"]["envelopes"]["stage1"]
    t1 = _trace(page, "plot-robust-theta4", "open loop p50")
    np.testing.assert_allclose(
        _none_to_nan(t1["y"]), np.degrees(_none_to_nan(open_env["trunk_rad"]["p50"])), rtol=1e-12
    )
    # the histogram holds every run's tip error (diverged runs named, not binned)
    hist = page.evaluate(
        "document.getElementById('plot-robust-hist').data.map(t => ({name: t.name, x: t.x}))"
    )
    title = page.evaluate("document.getElementById('plot-robust-hist').layout.title.text")
    for loop, trace in zip(("open_loop", "closed_loop"), hist, strict=True):
        errs = [run[loop]["tip_error_max_m"] for run in r["runs"]]
        finite = [1000 * e for e in errs if e is not None]
        np.testing.assert_allclose(trace["x"], finite, rtol=1e-12)
        diverged = len(errs) - len(finite)
        said = f"{trace['name']}: {diverged} of {SAMPLES} diverged"
        assert (said in title) == bool(diverged)
    # the worst closed-loop run's efforts over their bounds
    w = r["worst_run"]
    tip_errs = [run["closed_loop"]["tip_error_max_m"] or math.inf for run in r["runs"]]
    assert w["index"] == int(np.argmax(tip_errs))
    tau5 = _trace(page, "plot-robust-effort", "tau5")
    i = w["stage1"]["names"].index("tau5")
    np.testing.assert_allclose(
        tau5["y"], np.array(w["stage1"]["effort"])[:, i] / w["stage1"]["bound"][i], rtol=1e-12
    )
    # drawn on screen: every chart has its SVG traces, one group per trace given
    panel.screenshot(path=str(artifacts / "robustness-panel.png"))
    for plot in ("tip", "theta4", "hist", "effort"):
        given, drawn = page.evaluate(
            "(id) => { const gd = document.getElementById(id);"
            " return [gd.data.filter(t => t.x.length).length,"
            " gd.querySelectorAll('.scatterlayer .trace, .barlayer .trace').length]; }",
            f"plot-robust-{plot}",
        )
        assert drawn == given >= 1, plot

    # a second, larger job is cancelled from the panel
    page.get_by_test_id("robust-samples").fill("400")
    page.get_by_test_id("robust-run").click()
    page.wait_for_function(
        "(id) => window.exoRobust.job !== id && window.exoRobust.status === 'running'",
        arg=job["id"],
    )
    page.get_by_test_id("robust-cancel").click()
    page.wait_for_function("() => window.exoRobust.status === 'cancelled'", timeout=60_000)
    second = _api_job(page, page.evaluate("window.exoRobust.job"))
    assert second["status"] == "cancelled" and second["done"] < second["total"] == 400
    assert second["result"]["summary"]["completed"] == second["done"]  # the runs before it
    assert page.get_by_test_id("robust-run").is_enabled()
    assert console.errors == []
