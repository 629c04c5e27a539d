"""Plain-language reasons (issue 21): a reason code and its numbers → one sentence in the
device's and the patient's words (``Reason.text``), beside the technical ``Reason.detail``.

The sentences say what fails, the bound that is broken (with its value) and how far off the
step is — e.g. "The crutch swing cannot be timed: landing at rest needs a start speed of at least
1.30 /s, but the crutch motor's force limit (2,700 N) allows at most 1.26 /s." The start speed
is ṡ0, the rate of the crutch swing's path parameter at its start [1/s]. The API, the CLI, the
report and the page all show these texts; they are built where each ``Reason`` is made
(``engine.stage2``, ``engine.results``), from the numbers there.
"""

from __future__ import annotations

import math
from typing import Protocol

from .reasons import CODES


class Binding(Protocol):
    """What binds one end of the ṡ0 interval (``engine.stage2.Limit``): the reason ``code``,
    the bound's ``limit`` value (SI; None when it has none) and where, a fraction of the path."""

    code: str
    limit: float | None
    where: float


def sig(x: float, n: int = 3) -> str:
    """``x`` with ``n`` significant digits, trailing zeros kept, thousands separated:
    2700 → "2,700", 1.297 → "1.30", 0.2878 → "0.288"."""
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    decimals = max(0, n - 1 - math.floor(math.log10(abs(x))))
    text = f"{x:,.{decimals}f}"
    return "0" if text in ("-0", "-0.0") else text


def _pair(lo: float, hi: float) -> tuple[str, str]:
    """``lo`` and ``hi`` with 3 significant digits, more while they would read the same."""
    for n in range(3, 9):
        a, b = sig(lo, n), sig(hi, n)
        if a != b:
            return a, b
    return a, b


#: Each bound in words, as the lower (needs … at least) or the upper end (allows at most …) of
#: the start speed, and how its value reads (None: it has no value).
PHRASES: dict[str, tuple[str, str | None]] = {
    "sdot0_positive": ("a forward swing", None),
    "crutch_stalls": ("landing at rest", None),
    "tau5_bound": ("the shoulder motor's torque limit", "{} N·m"),
    "f6_bound": ("the crutch motor's force limit", "{} N"),
    "feet_lift_rear": ("keeping the rear foot on the floor", None),
    "feet_lift_front": ("keeping the front foot on the floor", None),
    "feet_slip": ("the floor's grip under the feet", "μ {}"),
    "feet_cop_rear": ("keeping the rear foot flat on the floor", None),
    "feet_cop_front": ("keeping the front foot flat on the floor", None),
    "feet_tip_back": ("keeping the body from tipping back over the rear heel", None),
    "feet_tip_forward": ("keeping the body from tipping forward over the front toe", None),
    "leg_torque_bound": ("the knee and hip motors' torque limit", "{} N·m"),
    "shooting_search_limit": ("the search's largest trial speed", None),
    "no_upper_limit": ("nothing", None),
}


def _value(code: str, limit: float | None) -> str:
    """The bound's value in brackets, " (2,700 N)", or "" when it has none."""
    form = PHRASES.get(code, ("", None))[1]
    return f" ({form.format(sig(limit))})" if form is not None and limit is not None else ""


def phrase(code: str, limit: float | None = None) -> str:
    """The bound of ``code`` in words, with its value ``limit`` where it has one."""
    words = PHRASES[code][0] if code in PHRASES else CODES.get(code, code).rstrip(".")
    return words + _value(code, limit)


def _at(where: float) -> str:
    return f"{100 * where:.0f} % of the way through the swing"


def conflict(lo: Binding, lo_v: float, hi: Binding, hi_v: float) -> str:
    """An empty ṡ0 interval: the lower end's bound needs at least ``lo_v``, the upper end's
    allows at most ``hi_v`` [1/s]."""
    a, b = _pair(lo_v, hi_v)
    return (
        f"The crutch swing cannot be timed: {phrase(lo.code, lo.limit)} needs a start speed of "
        f"at least {a} /s, but {phrase(hi.code, hi.limit)} allows at most {b} /s."
    )


def always_broken(hi: Binding) -> str:
    """A bound broken at every start speed."""
    return (
        f"The crutch swing cannot be timed: at any start speed, {phrase(hi.code, hi.limit)} "
        f"fails {_at(hi.where)}."
    )


def limit(b: Binding) -> str:
    """One end of the ṡ0 interval: what a swing beyond it would break, and where (not for
    the ends no bound sets: ṡ0 > 0, none above)."""
    text = CODES.get(b.code, b.code).rstrip(".")
    if b.code in ("sdot0_positive", "no_upper_limit"):
        return f"{text}."
    return f"{text}{_value(b.code, b.limit)} (binding {_at(b.where)})."


def singular(where: float) -> str:
    """The time scaling is singular (eq. 28 cannot be solved for s̈) at ``where``."""
    return (
        "The crutch swing cannot be timed: at "
        f"{100 * where:.0f} % of the way the trunk's reaction to the crutch motion vanishes, "
        "so no speed can be planned through that point."
    )


def single_speed(v: float) -> str:
    """A saddle: feasible only at one start speed ``v``."""
    return (
        f"Feasible only at one crutch-swing start speed, {sig(v, 4)} /s: any deviation from it "
        "fails."
    )


def saddle_broken(v: float, b: Binding) -> str:
    """The one start speed through a saddle breaks a bound."""
    return (
        f"The crutch swing cannot be timed: the only start speed that passes the path's "
        f"singular point, {sig(v)} /s, fails {phrase(b.code, b.limit)} {_at(b.where)}."
    )


def none_found(sdot_max: float) -> str:
    """The shooting search found no feasible start speed."""
    return (
        f"No crutch-swing start speed up to {sig(sdot_max)} /s keeps within every limit "
        "(the paper's shooting search)."
    )


def from_rest(lo_v: float, lo: Binding | None) -> str:
    """A start from rest is outside the interval, whose lower end is ``lo_v``."""
    what = phrase(lo.code, lo.limit) if lo is not None else "the swing"
    return (
        f"The crutch cannot start its swing from rest: {what} needs a start speed of at least "
        f"{sig(lo_v)} /s."
    )


def outside(v: float, lo: float, hi: float) -> str:
    """A requested start speed outside [lo, hi]."""
    a, b = _pair(lo, hi)
    return (
        f"The requested crutch-swing start speed, {sig(v)} /s, is not feasible: only {a} to "
        f"{b} /s are."
    )


def leg_torque(peak: float, bound: float) -> str:
    """Holding the legs needs ``peak`` above ``bound`` [N·m]."""
    a, b = _pair(peak, bound)
    return (
        f"A knee or hip motor would exceed its torque limit holding the legs during the crutch "
        f"swing: it needs {a} N·m, the limit is {b} N·m."
    )


_PARTS = {"crutch": "crutch tip", "foot": "stance foot"}


def contact_lost(part: str, normal_min: float) -> str:
    """Stage 1: the normal force at the ``part`` ("crutch" or "foot") falls to ``normal_min``."""
    return (
        f"The {_PARTS[part]} would leave the ground during the leg swing (stage 1): the floor's "
        f"push on it falls to {sig(normal_min)} N, and it must stay above 0 N."
    )


def slips(part: str, needed: float, have: float) -> str:
    """Stage 1: the ``part`` needs friction ``needed`` (eq. 22) but has ``have``."""
    a, b = _pair(needed, have)
    return (
        f"The {_PARTS[part]} would slip during the leg swing (stage 1): it needs a friction "
        f"coefficient μ of at least {a} with the floor, and has {b}."
    )


def liftoff(point: tuple[float, float] | None) -> str:
    """Eq. (32): the crutch tip is not guaranteed to leave the ground at the swing's start."""
    if point is None:
        return "The crutch tip is not guaranteed to leave the ground: no swing could be planned."
    return (
        "The crutch tip is not guaranteed to leave the ground at the start of its swing: the "
        f"shoulder torque ({sig(point[0])} N·m) and crutch force ({sig(point[1])} N) then lie "
        "outside the lift-off region."
    )
