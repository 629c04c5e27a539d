"""The page's view data of one analysis, as pure functions of the result dict
(``engine.results``): the verdict strip, the paper-comparison and mobility tables, the playback
timeline, and ``page_payload``, everything the page draws for one result (the panels from
``app.views.figures``). Nothing here computes physics: it words and arranges the engine's numbers.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

from app.services import PLAYBACK_STEPS
from app.views.figures import PANEL_PARTS, PANELS
from app.views.figures.style import ACTUATOR_LABELS
from app.views.text import executable, fmt, has_samples, has_trajectory, reason_text
from engine.names import DRIVE_NAMES
from engine.results import ALL_PARTS, SUMMARY_NEEDS


def verdicts(r: dict) -> list[dict]:
    """The summary strip: each verdict with ``ok`` (True/False/None = not evaluated), a short
    ``title`` and its ``reason`` in numbers."""
    sm, sc = r["summary"], r["scenario"]
    fr = sc["friction"]
    iv = sm.get("sdot0_interval")
    gait = sm.get("gait_reason")
    out = [
        {  # issue 16 item 5: one verdict for the step, plain first, the detail behind a toggle
            "id": "whole_step",
            "title": "Whole step",
            "ok": sm.get("gait_feasible"),
            "reason": gait["text"] if gait else "Every condition of stage 1 and stage 2 holds.",
            "detail": gait["detail"] if gait else None,
            "code": gait["code"] if gait else None,
        },
        walking(r),
        {
            "id": "contact",
            "title": "Contact maintained (stage 1)",
            "ok": sm["contact_ok"],
            "reason": f"lowest floor push on the crutch tip {fmt(sm['lambda_n_min'], 4, 'N')}, "
            f"on the stance foot {fmt(sm['foot_normal_min'], 4, 'N')} (each must stay above 0 N)",
        },
        {
            "id": "slip_crutch",
            "title": "No slip at crutch tip",
            "ok": sm["no_slip_crutch"],
            "reason": f"needs μ ≥ {fmt(sm['mu_crutch'])}, you have μ = {fmt(fr['mu_crutch'])}",
        },
        {
            "id": "slip_foot",
            "title": "No slip at stance foot",
            "ok": sm["no_slip_foot"],
            "reason": f"needs μ ≥ {fmt(sm['mu_foot'])}, you have μ = {fmt(fr['mu_foot'])}",
        },
    ]
    stop = sc["joints"]["ankles"].get("stop_angle")
    if sm.get("within_stoppers_stage1") is not None:  # a spring ankle's stopper (N-J10)
        out.append(
            {
                "id": "stoppers",
                "title": "Ankles within their stoppers (stage 1)",
                "ok": sm["within_stoppers_stage1"],
                "reason": f"no ankle may bend forward past {fmt(math.degrees(stop))}°",
            }
        )
    s2 = r["stage2"]
    law, fastest = s2.get("time_law", "passive"), s2.get("min_duration_s")
    detail = None
    if sm["stage2_feasible"]:
        if law != "passive":  # a free time law: no ṡ0 interval, the law sets the swing
            reason = f"{law.replace('_', ' ')} swing {fmt(sm['stage2_duration_s'], 3, 's')}"
        elif iv:
            reason = f"the crutch swings in {fmt(sm['stage2_duration_s'], 3, 's')}"
            detail = (
                f"ṡ0 ∈ [{fmt(iv[0])}, {fmt(iv[1])}] 1/s; chosen {fmt(sm['sdot0'])} 1/s, "
                f"swing {fmt(sm['stage2_duration_s'], 3, 's')}"
            )
        else:
            reason = "feasible"
    else:  # issue 32: the plain sentence on the chip, the technical one behind its toggle
        why = sm.get("stage2_reason")
        reason = (why.get("text") if isinstance(why, dict) else None) or "infeasible"
        detail = reason_text(why) or None
    if fastest is not None:  # a free time law (N-J4, N-J5): the time-optimal swing's duration
        reason += f"; the fastest possible swing: {fmt(fastest, 3, 's')}"
    contacts = sm.get("stage2_contacts", "legs_welded")
    lumbar = sc["joints"]["lumbar"]["kind"]
    model = (
        f"whole body, {s2.get('ankles', 'passive')} ankles, {lumbar} lumbar"
        if contacts == "whole_body"
        else f"legs welded, the paper's scope, {lumbar} lumbar"
    )
    out.append(
        {
            "id": "stage2",
            "title": f"Stage 2 feasible ({model})",
            "ok": sm["stage2_feasible"],
            "reason": reason,
            "detail": detail,
            "contacts": contacts,
        }
    )
    inside = sm.get("region_inside")
    rg = r["region"]
    if inside is None:
        why = "not evaluated (no stage-2 time law)"
    elif rg.get("point"):
        why = (
            f"(τ5, f6) at t0 = ({fmt(rg['point'][0])} N·m, {fmt(rg['point'][1])} N) is "
            f"{'inside' if inside else 'outside'} the region"
        )
    else:
        why = "inside" if inside else "outside"
    out.append({"id": "liftoff", "title": "Lift-off guaranteed", "ok": inside, "reason": why})
    return out


def cycle_energy_text(cy: dict | None) -> str:
    """The cycle's energy per metre for a clinician (MODEL.md N-S3.10): J/m, Wh per km and the
    cost of transport, and whether the drives' efficiencies or the mechanical work (no drives
    chosen) are behind it; "" when the cycle was not evaluated."""
    e = (cy or {}).get("energy")
    if not e:
        return ""
    basis = "drawn by the drives" if e["basis"] == "drives" else "mechanical work, no drives"
    return (
        f"energy {fmt(e['per_m_J'], 3, 'J/m')} = {fmt(e['Wh_per_km'], 3, 'Wh/km')}, cost of "
        f"transport {fmt(e['cost_of_transport'], 2)} ({basis}; stages 1–3)"
    )


def walking(r: dict) -> dict:
    """The "Walking" verdict (issue 29): the whole cycle (stages 1–3, both impacts, the
    closure), its realised speed against the FDA bar and the ReWalk band and its peak crutch
    load against the swing-through anchor, the sources behind the toggle."""
    sm, cy = r["summary"], r.get("cycle")
    why = sm.get("cycle_reason")
    if cy is None:
        return {
            "id": "walking",
            "title": "Walking (whole cycle)",
            "ok": sm.get("cycle_feasible"),
            "reason": why["text"] if why else "not evaluated",
            "detail": why["detail"] if why else None,
            "code": why["code"] if why else None,
        }
    cl = cy["clinical"]
    a = cl["anchors"]
    lo, hi = a["rewalk_speed_band_mps"]["value"]
    fda = a["fda_speed_mps"]["value"]
    verdict = why["text"] if why else "Stages 1–3, both impacts and the closure hold."
    reason = (
        f"{verdict} Speed {fmt(cy['speed_mps'], 3, 'm/s')} "
        f"(planned {fmt(cy['planned_speed_mps'], 3, 'm/s')}): "
        f"{'meets' if cl['meets_fda_speed'] else 'below'} the FDA {fmt(fda, 2, 'm/s')} bar, "
        f"{cl['rewalk_band']} the ReWalk {fmt(lo, 2)}–{fmt(hi, 2, 'm/s')} band; "
        f"{fmt(cy['cadence_per_min'], 3)} steps/min; crutch load "
        f"{fmt(100 * cy['crutch_peak_load_bw'], 3, '%BW')} "
        f"(swing-through gait: {fmt(100 * a['crutch_peak_load_bw']['value'], 3, '%BW')}); "
        f"{cycle_energy_text(cy)}."
    )
    sources = "; ".join(f"{v['meaning']}: {v['source']}" for v in a.values())
    detail = (why["detail"] + " — " if why else "") + "Sources: " + sources
    return {
        "id": "walking",
        "title": "Walking (whole cycle)",
        "ok": sm.get("cycle_feasible"),
        "reason": reason,
        "detail": detail,
        "code": why["code"] if why else None,
    }


def paper_rows(r: dict) -> list[dict]:
    """The paper's reported values beside ours: quantity, paper, ours, agreement."""
    p, sm, s1 = r["paper"], r["summary"], r["stage1"]
    ratio = sm.get("stage1_peak_ratio") or {}
    peak_frac = max(ratio.values()) if ratio else None

    def close(a: Any, b: Any, rel: float = 0.05) -> bool | None:
        if a is None or b is None:
            return None
        return abs(a - b) <= rel * max(abs(a), abs(b), 1e-12)

    within = sm["stage2_within_bounds"]
    rows = [
        {
            "quantity": "critical μ, crutch tip (eq. 22)",
            "paper": p["mu_crutch"],
            "ours": sm["mu_crutch"],
            "match": close(p["mu_crutch"], sm["mu_crutch"]),
        },
        {
            "quantity": "critical μ, stance foot (eq. 22)",
            "paper": p["mu_foot"],
            "ours": sm["mu_foot"],
            "match": close(p["mu_foot"], sm["mu_foot"]),
        },
        {
            "quantity": "λn > 0 throughout stage 1 (fig. 8)",
            "paper": p["lambda_n_positive"],
            "ours": s1["contact_ok"],
            "match": p["lambda_n_positive"] == s1["contact_ok"],
        },
        {
            "quantity": "stage-1 peak / bound (fig. 7)",
            "paper": f"< {p['stage1_peak_fraction_of_smallest_bound']}",
            "ours": peak_frac,
            "match": None
            if peak_frac is None
            else peak_frac < p["stage1_peak_fraction_of_smallest_bound"],
        },
        {
            "quantity": "stage 2 within bounds (fig. 11c)",
            "paper": p["stage2_within_bounds"],
            "ours": within,
            "match": None if within is None else within == p["stage2_within_bounds"],
        },
        {  # the paper welds the legs (A22): it does not ask whether the feet can carry stage 2
            "quantity": "stage 2 feasible with the feet on the ground",
            "paper": "not analysed (legs welded)",
            "ours": sm["stage2_feasible"] if sm.get("stage2_contacts") == "whole_body" else None,
            "match": None,
        },
        {
            "quantity": "lift-off point inside region (fig. 12)",
            "paper": p["region_inside"],
            "ours": sm["region_inside"],
            "match": None
            if sm["region_inside"] is None
            else sm["region_inside"] == p["region_inside"],
        },
    ]
    ours = {m["stage"]: m for m in r["mobility"]}
    for m in p["mobility"]:
        o = ours.get(m["stage"], {})
        rows.append(
            {
                "quantity": f"mobility stage {m['stage']}: dof / actuated (eq. 2)",
                "paper": f"{m['dof']} / {m['actuated']}",
                "ours": f"{o.get('dof')} / {o.get('actuated')}",
                "match": o.get("dof") == m["dof"] and o.get("actuated") == m["actuated"],
            }
        )
    for row in rows:
        row["why"] = _why_differs(row["quantity"], r, ratio) if row["match"] is False else ""
        row["paper"] = fmt(row["paper"])
        row["ours"] = fmt(row["ours"])
    return rows


_MU_WHY = (
    "the paper's critical friction values are not reproduced by any reading of it we know "
    "(MODEL.md, “The paper's values beside ours”); the crutch's touch-down time and the foot "
    "geometry drive them"
)


def _why_differs(quantity: str, r: dict, ratio: dict) -> str:
    """Why a row of :func:`paper_rows` differs from the paper, in words (no field paths)."""
    if quantity.startswith("critical μ"):
        return _MU_WHY
    if quantity.startswith("λn > 0"):
        ln = r["summary"].get("lambda_n_min")
        at = f" (its smallest normal force {ln:.1f} N)" if ln is not None else ""
        return f"the crutch tip's normal force drops below zero in stage 1{at}: it would lift off"
    if quantity.startswith("stage-1 peak"):
        name, peak = max(ratio.items(), key=lambda kv: kv[1])
        return (
            f"the stage-1 effort nearest its bound is {ACTUATOR_LABELS.get(name, name)} at "
            f"{100 * peak:.1f} % of it; the "
            "paper gives no stage-1 numbers to trace the difference to"
        )
    if quantity.startswith("stage 2 within bounds"):
        return "no crutch-swing speed keeps every stage-2 effort within its bound (see Whole step)"
    if quantity.startswith("lift-off point"):
        return "the start of the crutch swing lies outside the fig. 12 region: lift-off is not sure"
    return "this scenario's device counts other joints or motors than the paper's (Device group)"


def mobility_rows(r: dict) -> list[dict]:
    """Eq. (2) per movement stage: links n, joints p, mobility, actuated, class."""
    return [
        {
            "stage": m["stage"],
            "n": m["n"],
            "p": m["p"],
            "dof": m["dof"],
            "actuated": m["actuated"],
            "class": m["class"],
        }
        for m in r["mobility"]
    ]


def timeline(r: dict) -> dict:
    """Playback span: stage 1 from its first sample, stage 2 (if it has a trajectory, N15) to
    its last [s], then stage 3 when the cycle has it: that step played ``steps`` times
    (``app.services.PLAYBACK_STEPS``, the legs swapping), each ``step_time`` long;
    ``stage2_executable`` False marks a trajectory that cannot be carried out."""
    t1 = r["stage1"]["t"]
    s2, s3 = r["stage2"], r.get("stage3")
    t2 = s2["t"] if has_trajectory(s2) else []
    t3 = s3["t"] if has_samples(t2) and s3 and has_samples(s3.get("t")) else []
    start = float(t1[0]) if has_samples(t1) else 0.0
    split = float(t1[-1]) if has_samples(t1) else 0.0
    end = float(t2[-1]) if has_samples(t2) else split
    whole = has_samples(t3)
    step_time = float(t3[-1]) - start if whole else end - start
    steps = PLAYBACK_STEPS if whole else 1
    return {
        "start": start,
        "stage2_start": split,
        "stage3_start": float(t3[0]) if whole else None,
        "step_time": step_time,
        "steps": steps,
        "end": start + steps * step_time if whole else end,
        "stage2_feasible": bool(s2["feasible"]),
        "stage2_executable": executable(s2) if has_trajectory(s2) else None,
    }


def page_payload(r: dict, max_points: int = 400) -> dict:
    """Everything the page draws for one result: panels, verdicts, tables, the timeline."""
    planes = {"torque_speed": torque_speed(r, max_points)} if r.get("sizing") else {}
    return {
        **page_base(r),
        "panels": {k: build(r, max_points) for k, build in PANELS.items()},
        **planes,
    }


def page_base(r: dict) -> dict:
    """What every answer to the page carries: verdicts, tables, the timeline, the summary and
    the sizing table; the panels and the torque–speed planes (``LAZY_PARTS``) are built one
    by one, for the page to ask for those it shows first (issue 33). The summary leaves out
    what the page does not show: the keys of optional analysis parts (``SUMMARY_NEEDS``: the
    page analyses without them, ``PAGE_PARTS``) and ``stage1_peak_ratio``."""
    hidden = {"stage1_peak_ratio", *SUMMARY_NEEDS}
    out = {
        "verdicts": verdicts(r),
        "paper": paper_rows(r),
        "mobility": mobility_rows(r),
        "timeline": timeline(r),
        "scenario": r["scenario"],
        "summary": {k: v for k, v in r["summary"].items() if k not in hidden},
    }
    if r.get("sizing"):
        from app.views.sizing_table import sizing_table

        out["sizing"] = sizing_table(r["sizing"])
    return out


TORQUE_SPEED_POINTS = 120


def torque_speed(r: dict, max_points: int, actuators: Iterable[str] | None = None) -> dict:
    """The drives panel's planes (static/drives.js, issue 28): the torque–speed plane of each
    sized actuator (of those in ``actuators``: default all), at most ``TORQUE_SPEED_POINTS``
    markers a stage; nothing without a sizing."""
    from app.views.figures.sizing import torque_speed_spec

    sz = r.get("sizing")
    if not sz:
        return {}
    n = min(max_points, TORQUE_SPEED_POINTS)
    names = sz["actuators"] if actuators is None else [a for a in actuators if a in sz["actuators"]]
    return {a: torque_speed_spec(r, a, n) for a in names}


#: The part of the page payload that is one actuator's torque–speed plane: ``PLANE`` + its name.
PLANE = "torque_speed."
#: Every part the page may ask for by name: each panel and each drive's plane.
LAZY_PARTS = (*PANELS, *(PLANE + a for a in DRIVE_NAMES))

#: The analysis parts (``engine.results.PARTS``) that every answer to the page reads: its base
#: (``page_base``), the torque–speed planes and every panel read ``details``.
PAGE_PARTS = frozenset({"details"})


def analysis_parts(names: Iterable[str] | None) -> frozenset[str]:
    """The analysis parts an answer with the parts ``names`` (``LAZY_PARTS``; ``None``: all of
    them) reads: ``PAGE_PARTS`` and each panel's ``PANEL_PARTS``."""
    if names is None:
        return ALL_PARTS
    return PAGE_PARTS.union(*(PANEL_PARTS.get(n, ()) for n in names))
