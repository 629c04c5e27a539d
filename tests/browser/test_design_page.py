"""static/design.js, "Find a feasible step", against a stand-in of the job API.

``POST /api/v1/design`` and ``/api/v1/jobs/{id}`` are not on this branch (the job runner is
issue 17's); this test adds a tiny stand-in of their contract — 202 ``{id, kind, total}``, then
``{id, kind, status, done, total, error, result}`` — that runs ``app.design`` (validate, run) in
a thread with the builtin map. The page: free fields with the defaults filled, run with
progress, the table before → after, margin and binding constraint, the history plot, and
"Use this step" loading the scenario into the main view.
"""

from __future__ import annotations

import threading
import uuid
from collections.abc import Iterator

import pytest
from browser_helpers import Console, open_app
from fastapi import FastAPI, HTTPException

from app import design as design_job
from engine.errors import ParameterError

pytestmark = [pytest.mark.browser, pytest.mark.slow]

WELDED = {"friction": {"mu_crutch": 0.8, "mu_foot": 0.6},
          "options": {"stage2_contacts": "legs_welded"}}


def add_job_stand_in(app: FastAPI) -> None:
    jobs: dict[str, dict] = {}

    def work(job: dict, stored: dict) -> None:
        def progress(items: dict) -> None:
            job["done"] += len(items)

        try:
            job["status"] = "running"
            job["result"] = design_job.run(stored, map, progress, lambda: job["cancel"])
            job["status"] = "cancelled" if job["cancel"] else "done"
        except Exception as exc:  # the stand-in reports what the runner would
            job["status"], job["error"] = "failed", str(exc)

    @app.post("/api/v1/design", status_code=202)
    def submit(body: dict) -> dict:
        try:
            total, stored = design_job.validate(body)
        except ParameterError as exc:
            raise HTTPException(422, [{"loc": ["body", *exc.field.split(".")],
                                       "msg": exc.reason}]) from exc
        job = {"id": uuid.uuid4().hex, "kind": "design", "status": "queued", "done": 0,
               "total": total, "error": None, "result": None, "cancel": False}
        jobs[job["id"]] = job
        threading.Thread(target=work, args=(job, stored), daemon=True).start()
        return {"id": job["id"], "kind": "design", "total": total}

    @app.get("/api/v1/jobs/{job_id}")
    def poll(job_id: str) -> dict:
        if job_id not in jobs:
            raise HTTPException(404, "no such job")
        return {k: v for k, v in jobs[job_id].items() if k != "cancel"}

    @app.delete("/api/v1/jobs/{job_id}")
    def cancel(job_id: str) -> dict:
        jobs[job_id]["cancel"] = True
        return {"id": job_id}


@pytest.fixture(scope="module")
def live() -> Iterator:
    from app.live import start_live
    from app.main import create_app

    app = create_app()
    add_job_stand_in(app)
    server = start_live("127.0.0.1", app=app)
    try:
        yield server
    finally:
        server.stop()


def test_find_a_feasible_step_and_use_it(page, live, artifacts):
    console = Console(page)
    open_app(page, live)
    page.evaluate("""(w) => window.exo.load({...window.exo.values, friction: w.friction,
        options: {...window.exo.values.options, ...w.options}})""", WELDED)
    page.wait_for_function("() => window.exo.idle()")
    page.get_by_test_id("design-open").click()
    panel = page.get_by_test_id("design-panel")
    assert panel.is_visible()
    # The default free fields with their ranges are filled in.
    rows = panel.locator("tbody tr[data-path]")
    assert rows.evaluate_all("rs => rs.map(r => r.dataset.path)") == [
        "gait.lean", "gait.crutch_lift", "gait.H_ao", "gait.td_fraction"]
    assert page.get_by_label("gait.lean high").input_value() == "0.4"
    page.get_by_test_id("design-budget").fill("12")
    page.get_by_test_id("design-run").click()
    page.get_by_test_id("design-use").wait_for(timeout=120_000)
    result = page.evaluate("window.exoDesign.result")
    assert result["evaluations"] == len(result["history"]) <= 12
    assert page.evaluate("document.querySelector('[data-testid=design-progress]').value") \
        == result["evaluations"]
    text = page.get_by_test_id("design-result").inner_text()
    if result["feasible"]:
        assert "Feasible step found" in text
    else:
        assert "No feasible step found in these ranges" in text
    assert result["binding"]["code"] in text
    lean = next(f for f in result["free"] if f["path"] == "gait.lean")
    cells = page.locator("[data-testid=design-result] tr[data-path='gait.lean'] td")
    shown = page.evaluate("(v) => String(Number(v.toPrecision(4)))", lean["value"])
    assert cells.all_inner_texts()[:4] == ["gait.lean", "0.2049", "→", shown]  # before: C
    npts = page.evaluate("document.querySelector('[data-testid=design-history]').data[0].x.length")
    assert npts == result["evaluations"]
    panel.screenshot(path=str(artifacts / "design-panel.png"))
    # "Use this step" loads the scenario into the main view, which analyses it.
    seq = page.evaluate("window.exo.seq")
    page.get_by_test_id("design-use").click()
    page.wait_for_function(f"() => window.exo.seq > {seq} && window.exo.idle()")
    assert page.evaluate("window.exo.values.gait.lean") == lean["value"]
    assert page.evaluate("window.exo.data.summary.gait_feasible") is result["feasible"]
    assert not console.errors
