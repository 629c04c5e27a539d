"""Plotly figures of one analysis, as pure functions of the result dict (``engine.results``).

Each panel has two forms built from the same code:

* ``*_spec(result, max_points=None) -> dict``: the plain Plotly JSON (``data`` + ``layout``);
  cheap to build (no plotly validation) and what the browser page renders with plotly.js;
* ``figure(name, result, ...) -> go.Figure``: the same spec wrapped in a validated figure, for
  notebooks, exports and tests (``spec(name, result, ...)`` gives the plain form by name).

``max_points`` decimates every time series to at most that many samples (first and last kept);
the full-resolution arrays are ~1.5 MB of JSON, a few hundred points per trace draw the same
curves. ``layout.meta.cursor`` tells the page where to draw its playback cursor: a vertical line
at the playback time (``"t"``), at a value interpolated from a time series (``"line"``), or a
point (``"point"``) on the named axes; ``layout.meta.tight`` names the axes the page ranges
without padding (time and path parameter).

Numbers live in the data (``x``, ``y``, ``text`` of traces), never in trace names or layout
annotations: for a new scenario of the same shape only the data change, which the page draws
without redrawing axes and legends (``static/app.js``, ``drawPanel``).

One module a panel group (``stage1``, ``stage2``, ``feet``, ``region``, ``stage3``, ``cycle``) over
``style`` (the look and shared helpers); ``app.views.text`` holds the words the page shares.

Units on every axis: s, N·m, N, 1/s, 1/s², m, deg. Nothing here computes physics: it only
arranges numbers the engine produced.
"""

from __future__ import annotations

from typing import Any

import plotly.graph_objects as go

from .cycle import cycle_spec
from .feet import feet_spec
from .region import region_spec
from .stage1 import friction_spec, normal_force_spec, torque_spec
from .stage2 import phase_spec, stage2_spec
from .stage3 import stage3_spec
from .style import (
    ACTUATOR_LABELS,
    COLORS,
    FONT,
    MESSAGE_CHARS,
    NOTE_CHARS,
    Spec,
    _plotly_text,
    _two_lines,
)

__all__ = [
    "ACTUATOR_LABELS",
    "COLORS",
    "FONT",
    "MESSAGE_CHARS",
    "NOTE_CHARS",
    "PANELS",
    "PANEL_PARTS",
    "Spec",
    "_plotly_text",
    "_two_lines",
    "cycle_spec",
    "feet_spec",
    "figure",
    "friction_spec",
    "normal_force_spec",
    "phase_spec",
    "region_spec",
    "spec",
    "stage2_spec",
    "stage3_spec",
    "torque_spec",
]


#: Every panel by name: its spec builder ``(result, max_points=None, **options) -> Spec``.
PANELS = {
    "fig7": torque_spec,
    "fig8": normal_force_spec,
    "fig9": friction_spec,
    "fig11": stage2_spec,
    "feet": feet_spec,
    "fig12": region_spec,
    "phase": phase_spec,
    "stage3": stage3_spec,
    "cycle": cycle_spec,
}

#: The optional parts of the analysis (``engine.results.PARTS``) that each panel reads beyond
#: ``details``, which every view of the page reads (``app.views.page.PAGE_PARTS``); a panel not
#: named here reads none (the raster of ``region.consistency`` is drawn by none of them).
PANEL_PARTS: dict[str, frozenset[str]] = {
    "fig11": frozenset({"simulation", "conflict"}),
    "feet": frozenset({"conflict"}),
    "phase": frozenset({"conflict"}),
}


def spec(name: str, r: dict, **options: Any) -> Spec:
    """The plain Plotly JSON of panel ``name`` (a key of ``PANELS``) for result ``r``;
    ``options`` go to its builder (``max_points``; ``show_bounds`` for fig. 7). An unknown
    ``name`` raises ``ValueError`` listing the known ones."""
    try:
        build = PANELS[name]
    except KeyError:
        raise ValueError(f"unknown figure {name!r}; known: {', '.join(PANELS)}") from None
    return build(r, **options)


def figure(name: str, r: dict, **options: Any) -> go.Figure:
    """Panel ``name`` as a validated ``go.Figure``: ``go.Figure(spec(name, r, **options))``."""
    return go.Figure(spec(name, r, **options))
