"""Grübler's equation, eq. (2): m = d(n − p − 1) + Σ f_i, per movement stage.

Planar (d = 3), one-d.o.f. joints (f_i = 1). Link and joint counts are the paper's for figs. 3–5;
actuated joints follow Assumption 1 and Table 2 (an ankle is active only while its foot swings).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class StageMobility:
    """One stage: ``n`` links (ground included), ``p`` joints, mobility ``dof`` (eq. 2),
    ``actuated`` joints, and the class (fully- or under-actuated)."""

    stage: int
    n: int
    p: int
    d: int
    dof: int
    actuated: int
    cls: str

    def to_dict(self) -> dict:
        out = asdict(self)
        out["class"] = out.pop("cls")
        return out


def grubler(n: int, p: int, d: int = 3, f: tuple[int, ...] | None = None) -> int:
    """Eq. (2): m = d(n − p − 1) + Σ f_i (f_i = 1 for every joint unless given)."""
    return d * (n - p - 1) + (sum(f) if f is not None else p)


def stage_mobility(stage: int, n: int, p: int, actuated: int) -> StageMobility:
    dof = grubler(n, p)
    cls = "fully-actuated" if actuated >= dof else "under-actuated"
    return StageMobility(stage, n, p, 3, dof, actuated, cls)


def mobility_table() -> list[dict]:
    """The three movement stages: 7/7 fully, 7/6 under, 6/6 fully actuated (paper, eq. 2)."""
    return [
        stage_mobility(1, 10, 10, 7).to_dict(),  # swing ankle active, stance ankle passive
        stage_mobility(2, 10, 10, 6).to_dict(),  # both ankles passive (both feet on the ground)
        stage_mobility(3, 11, 12, 6).to_dict(),
    ]
