"""plotly.js internals are read in one guarded module only: static/paths.js.

The page's other scripts use Plotly's public API (its documented functions, ``gd.data``,
``gd.layout``, events), so an upgrade of plotly.js is revalidated in one place
(tests/test_plotly_pin.py, tests/browser/test_paths.py). A plain text scan, no browser.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

STATIC = Path(__file__).resolve().parents[1] / "static"
MODULE = "paths.js"

#: Plotly's internals: a member whose name starts with "_" (``gd._fullLayout``, ``ax._offset``,
#: ``fl._size``, by dot or by bracket), the axes' private coordinate maps, the calc data and the
#: datum d3 binds to a drawn trace group.
INTERNALS = re.compile(
    r"\._\w|\[\s*[\"'`]_|\b(?:l2p|p2l|c2p|p2c|d2p|r2p|d2l|l2d)\b|__data__|\bcalcdata\b"
)
#: plotly.js's documented functions (https://plotly.com/javascript/plotlyjs-function-reference/).
PUBLIC = {
    "newPlot",
    "react",
    "restyle",
    "relayout",
    "update",
    "animate",
    "addTraces",
    "deleteTraces",
    "moveTraces",
    "extendTraces",
    "prependTraces",
    "addFrames",
    "deleteFrames",
    "purge",
    "toImage",
    "downloadImage",
    "validate",
    "version",
    "Plots.resize",
}


def _scripts() -> list[Path]:
    files = sorted(p for p in STATIC.glob("*.js") if p.name != MODULE)
    assert len(files) >= 5, files  # the page's scripts are where this test looks
    return files


@pytest.mark.parametrize(
    "line",
    [
        "gd._fullLayout.xaxis",
        "const fd = gd._fullData[i];",
        'gd["_fullLayout"]',
        "xa.l2p(x)",
        "g.__data__[0].trace",
        "gd.calcdata",
    ],
)
def test_the_scan_finds_each_kind_of_internal(line: str) -> None:
    assert INTERNALS.search(line)


def test_only_the_module_reads_plotly_internals() -> None:
    assert INTERNALS.search((STATIC / MODULE).read_text()), "the module reads them"
    found = [
        f"{p.name}:{n}: {line.strip()}"
        for p in _scripts()
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if INTERNALS.search(line)
    ]
    assert not found, "plotly.js internals outside static/paths.js:\n" + "\n".join(found)


def test_other_scripts_call_only_plotlys_documented_functions() -> None:
    used = {
        f"{p.name}: Plotly.{m[1]}"
        for p in _scripts()
        for m in re.finditer(r"\bPlotly\.(Plots\.\w+|\w+)", p.read_text())
        if m[1] not in PUBLIC
    }
    assert not used, sorted(used)
