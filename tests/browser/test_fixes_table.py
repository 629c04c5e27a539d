"""The plain reason and the fixes table under the verdict strip (static/fixes.js, issue 21).

``POST /api/v1/fixes`` and ``GET /api/v1/jobs/{id}`` come with the job runner (another branch):
here Playwright answers them by the job contract, with fixes the engine computes for the page's
own scenario, and the live server analyses what the page sends after a row is applied."""

from __future__ import annotations

import json

import pytest
from browser_helpers import Console, open_app

from engine.fixes import fixes_dict, nearest_fixes
from engine.params import Scenario

pytestmark = [pytest.mark.browser, pytest.mark.slow]


def test_reason_toggle_table_and_apply(page, live, artifacts):
    console = Console(page)
    summary = fixes_dict(nearest_fixes(Scenario(), map, ["friction.mu_crutch"], grid=4))
    # the paper's scenario: the crutch slips in stage 1 (and other conditions fail: null rows)
    fix = next(f for f in summary["fixes"] if f["condition"] == "crutch_slip_stage1")
    assert fix["value"] > 1.0 and any(f["value"] is None for f in summary["fixes"])
    posted = []

    def post_fixes(route):
        posted.append(json.loads(route.request.post_data))
        route.fulfill(
            status=202,
            content_type="application/json",
            body=json.dumps({"id": "j1", "kind": "fixes", "total": 1, "status": "queued"}),
        )

    polls = []

    def get_job(route):
        polls.append(route.request.url)
        done = len(polls) > 1  # running at the first poll, then done
        job = {
            "id": "j1",
            "kind": "fixes",
            "status": "done" if done else "running",
            "done": int(done),
            "total": 1,
            "error": None,
            "result": {"offset": 0, "limit": 1, "summary": summary if done else None, "items": []},
        }
        route.fulfill(status=200, content_type="application/json", body=json.dumps(job))

    page.route("**/api/v1/fixes", post_fixes)
    page.route("**/api/v1/jobs/j1*", get_job)
    open_app(page, live)

    # The plain reason, its technical sentence behind the toggle.
    reason = page.evaluate("window.exo.data.summary.gait_reason")
    assert page.get_by_test_id("gait-reason").inner_text() == reason["text"]
    assert "μ of at least" in reason["text"]
    assert not page.get_by_test_id("gait-detail").is_visible()
    page.locator("#fixes details.detail summary").click()
    assert page.get_by_test_id("gait-detail").inner_text() == reason["detail"]

    page.get_by_test_id("find-fixes").click()
    table = "[data-testid='fixes-table']"
    rows = page.locator(f"{table} tr.fix-row[data-condition='crutch_slip_stage1']")
    nulls = page.locator(f"{table} tr.none")
    rows.first.wait_for()
    assert posted[0]["scenario"]["friction"]["mu_crutch"] == pytest.approx(0.2878)
    assert len(polls) >= 2
    text = rows.first.inner_text()
    assert "≥" in text and "no crutch tip grips like that" in text
    assert nulls.count() == 0  # behind the toggle
    page.get_by_test_id("fixes-none-toggle").click()
    assert nulls.count() == sum(f["value"] is None for f in summary["fixes"])
    assert "μ crutch tip: none in" in nulls.first.inner_text()
    shown = float(rows.first.get_attribute("data-value"))
    assert fix["value"] <= shown <= fix["value"] * 1.01  # rounded away from today's value

    page.locator("#fixes").screenshot(path=str(artifacts / "fixes-table.png"))
    seq = page.evaluate("window.exo.seq")
    rows.first.click()
    page.wait_for_function(f"() => window.exo.shownSeq > {seq} && window.exo.idle()")
    assert page.evaluate("window.exo.values.friction.mu_crutch") == pytest.approx(shown)
    assert page.get_by_test_id("friction.mu_crutch").input_value() == f"{shown:g}"
    # the live server's analysis of the applied scenario: the crutch no longer slips
    assert page.evaluate("window.exo.data.summary.no_slip_crutch") is True
    assert "search again" in page.get_by_test_id("fixes-state").inner_text()  # stale table
    assert not console.errors, console.errors
