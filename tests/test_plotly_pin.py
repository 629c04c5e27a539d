"""The plotly.js the app serves is the release static/paths.js was validated against.

static/paths.js reads plotly.js internals; on another release it leaves every panel to Plotly
(checked in the page), and this test fails so that the upgrade is revalidated by the browser
tests (tests/browser/test_paths.py) and PLOTLY_VALIDATED moved with it.
"""

from __future__ import annotations

import re
from pathlib import Path

from fastapi.testclient import TestClient

from app.main import create_app

ROOT = Path(__file__).resolve().parents[1]


def test_served_plotly_is_the_validated_release() -> None:
    validated = re.search(r'PLOTLY_VALIDATED = "([\d.]+)"', (ROOT / "static/paths.js").read_text())
    assert validated, "static/paths.js names no PLOTLY_VALIDATED release"
    with TestClient(create_app()) as client:
        served = client.get("/vendor/plotly.min.js")
    assert served.status_code == 200
    version = re.search(r"plotly\.js v([\d.]+)", served.text[:500])
    assert version, "the served plotly.min.js names no version in its header"
    assert version[1] == validated[1], (
        f"plotly.js {version[1]} is served but static/paths.js was validated on {validated[1]}"
    )
