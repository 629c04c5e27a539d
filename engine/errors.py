"""Error types of the engine.

Two tiers (STYLE.md): input that makes no sense raises a ``ParameterError`` naming the field;
a target the mechanism cannot reach raises ``ReachabilityError`` saying which target, when
and by how much. Physics that cannot be satisfied (an empty feasible interval, lost contact,
a singular time scaling) is *not* an exception: it is a result with ``feasible = False``.
"""

from __future__ import annotations


class ParameterError(ValueError):
    """An invalid parameter value: ``field`` is its dotted path, ``reason`` says why."""

    def __init__(self, field: str, reason: str) -> None:
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")

    def __reduce__(self) -> tuple:  # pickled by its fields: it travels from worker processes
        return type(self), (self.field, self.reason)


class ReachabilityError(ValueError):
    """A planned task-space target that the chain cannot reach.

    ``target`` names the point (e.g. ``"swing ankle"``), ``time`` [s] is when it is farthest
    out of reach and ``excess`` [m] by how much; ``detail`` adds the distances and the first
    time it leaves the workspace.
    """

    def __init__(
        self, target: str, time: float, excess: float, detail: str = "", hint: str = ""
    ) -> None:
        self.target = target
        self.time = float(time)
        self.excess = float(excess)
        self.detail = detail
        self.hint = hint  # which parameters to change, e.g. "shorten the step (gait.d)"
        msg = f"{target} unreachable at t = {self.time:.3f} s by {1000 * self.excess:.1f} mm"
        super().__init__(msg + (f" ({detail})" if detail else ""))

    def __reduce__(self) -> tuple:  # pickled by its fields: it travels from worker processes
        return type(self), (self.target, self.time, self.excess, self.detail, self.hint)
