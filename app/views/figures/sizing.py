"""The torque–speed plane of one actuator (issue 28): the step's operating points (ω, τ) against
its drive's peak and continuous torque, its speed limit and its power hyperbola τ·ω = ±P_max —
the chart drive engineers size from. A pure builder over the result dict (``sizing``), as
``app.views.figures``; units at the joint (N·m and rad/s, N and m/s for f6)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .style import _axis, _layout, _list

STAGE_COLOURS = {1: "#1f77b4", 2: "#d62728"}


def _limit(x: Any, y: Any, name: str, dash: str, colour: str, legend: bool) -> dict:
    """A drive limit as a line; ``legend`` for the first of its pieces only."""
    return {
        "type": "scatter",
        "mode": "lines",
        "x": _list(np.asarray(x, dtype=float)),
        "y": _list(np.asarray(y, dtype=float)),
        "name": name,
        "legendgroup": name,
        "showlegend": legend,
        "line": {"dash": dash, "color": colour, "width": 1.5},
        "hoverinfo": "name",
    }


#: How far past the axis ends the drive's limits are drawn.
REACH = 4.0
#: The mantissas an axis end of the torque–speed plane is rounded up to.
NICE = (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def nice_up(x: float) -> float:
    """The smallest ``m·10^k ≥ x`` with ``m`` in ``NICE`` (``x > 0``): an axis end that stays
    put while the data move a little, so the page redraws only the markers (issue 33)."""
    k = 10.0 ** np.floor(np.log10(x))
    return float(next(m for m in NICE if m * k >= x * (1 - 1e-12)) * k)


def torque_speed_spec(r: dict, actuator: str, max_points: int | None = 600) -> dict[str, Any]:
    """Plotly spec (``data``, ``layout``) of ``actuator``'s torque–speed plane."""
    a = r["sizing"]["actuators"][actuator]
    op = a["operating_points"]
    t, w, tau = (np.asarray(op[k], dtype=float) for k in ("t", "speed", "torque"))
    t1 = float(np.asarray(r["stage1"]["t"], dtype=float)[-1])
    linear = actuator == "f6"
    su, tu = ("m/s", "N") if linear else ("rad/s", "N·m")
    data: list[dict] = []
    for stage, mask in ((1, t <= t1), (2, t > t1)):
        idx = np.flatnonzero(mask)
        if max_points and idx.size > max_points:
            idx = idx[np.linspace(0, idx.size - 1, max_points).astype(int)]
        if idx.size:
            data.append(
                {
                    "type": "scatter",
                    "mode": "markers",
                    "x": _list(w[idx]),
                    "y": _list(tau[idx]),
                    "name": f"stage {stage}",
                    "marker": {"size": 4, "color": STAGE_COLOURS[stage]},
                    "hovertemplate": f"ω %{{x:.3g}} {su}<br>τ %{{y:.4g}} {tu}"
                    f"<extra>stage {stage}</extra>",
                }
            )
    d = a["drive"] or {}
    need_w = max(float(np.abs(w).max()), 1e-9)
    w_max = nice_up(max(need_w, d.get("max_speed") or 0.0) * 1.15)
    t_max = nice_up(max(float(np.abs(tau).max()), d.get("peak") or 0.0, 1e-9) * 1.15)
    # the limits run REACH times past the axis ends: a page that keeps wider axes while the
    # data move (static/drives.js) still shows them across the plane
    w_end, t_end = REACH * w_max, REACH * t_max
    for key, dash, colour in (("peak", "dash", "#111111"), ("continuous", "dot", "#555555")):
        if d.get(key):
            for sign in (1, -1):
                y = [sign * d[key]] * 2
                data.append(_limit([-w_end, w_end], y, key, dash, colour, sign > 0))
    if d.get("max_speed"):
        for sign in (1, -1):
            x = [sign * d["max_speed"]] * 2
            data.append(_limit(x, [-t_end, t_end], "max_speed", "dashdot", "#2ca02c", sign > 0))
    if d.get("max_power"):
        p = d["max_power"]
        ws = np.geomspace(p / t_end, w_end, 120)
        for k, (sw, st) in enumerate(((1, 1), (-1, -1), (-1, 1), (1, -1))):
            # τ·ω = +P in quadrants I, III (motoring), −P in II, IV (braking)
            data.append(_limit(sw * ws, st * p / ws, "max_power", "longdash", "#9467bd", k == 0))
    fits = a["fits"]
    verdict = "no drive" if fits is None else "fits" if fits else "does not fit"
    src = a["bound_source"]  # engine.drives.Limits.source: a field path, or "none"
    bound = (
        "bound: the drive's peak"
        if src.startswith("drives.")
        else "no bound"
        if src == "none"
        else "bound: the scenario's limit"
    )
    layout = _layout(
        f"{actuator}: torque–speed plane ({verdict}; {bound})",
        360,
        xaxis=_axis(f"speed [{su}]", range=[-w_max, w_max]),
        yaxis=_axis(f"torque [{tu}]" if not linear else f"force [{tu}]", range=[-t_max, t_max]),
        hovermode="closest",
        showlegend=True,
    )
    return {"data": data, "layout": layout}
