"""Robustness settings: what differs between a plant and the controller's nominal model, and
what counts as success (MODEL.md § Control). Plain frozen dataclasses in SI units (no MuJoCo
needed to build or validate them); the rollouts are ``engine.verify.closed_loop``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .control import ControlSettings, LegGains, Stage1Gains, Stage2Weights
from .errors import ParameterError
from .params import _in_range


def _frac(name: str, value: float, hi: float = 0.9) -> None:
    _in_range(name, value, 0.0, hi)


@dataclass(frozen=True)
class Perturbation:
    """What differs between the plant and the controller's nominal model (SI).

    ``mass_error``, ``length_error``, ``com_error``: each link mass (M0–M6 and the 9 motors),
    each length (L0–L6) and each centre-of-mass fraction is multiplied by 1 + U(−e, e) (the
    fractions clipped to [0, 1]). ``friction_error``: every joint gets Coulomb friction
    U(0, e)·(its peak |M q̈ + B + G| along the stage-1 plan), the same in both stages.
    ``noise``: σ of the measured q [rad, m]; ``rate_noise`` = σ of q̇ per unit of ``noise``
    [1/s]. ``delay`` [s] of the measurement (rounded to control periods). ``initial_error``:
    σ of every coordinate at each stage's start [rad, m]; ``trunk_offset``: a fixed initial
    θ4 error [rad] (stage 1: θ5, d6 re-solved so the tip stays on the ground). ``push``: an
    impulse [N·s] along +x on the trunk's centre of mass at ``push_time`` (absolute gait
    clock [s], None = the middle of stage 1), spread over ``push_duration`` [s]."""

    mass_error: float = 0.0
    length_error: float = 0.0
    com_error: float = 0.0
    friction_error: float = 0.0
    noise: float = 0.0
    rate_noise: float = 10.0
    delay: float = 0.005
    initial_error: float = 0.0
    trunk_offset: float = 0.0
    push: float = 0.0
    push_time: float | None = None
    push_duration: float = 0.01

    def __post_init__(self) -> None:
        for name in ("mass_error", "length_error", "com_error"):
            _frac(f"perturbation.{name}", getattr(self, name))
        _frac("perturbation.friction_error", self.friction_error, 1.0)
        _frac("perturbation.noise", self.noise, 0.1)
        _frac("perturbation.rate_noise", self.rate_noise, 1000.0)
        _frac("perturbation.delay", self.delay, 0.1)
        _frac("perturbation.initial_error", self.initial_error, 0.5)
        if not isinstance(self.trunk_offset, (int, float)) or abs(self.trunk_offset) > 0.5:
            raise ParameterError("perturbation.trunk_offset", "must be a number in [-0.5, 0.5]")
        if not isinstance(self.push, (int, float)) or not abs(self.push) <= 1000:
            raise ParameterError("perturbation.push", "must be a number in [-1000, 1000] N·s")
        if self.push_time is not None:
            _frac("perturbation.push_time", self.push_time, 1e4)
        _frac("perturbation.push_duration", self.push_duration, 1.0)
        if self.push_duration == 0:
            raise ParameterError("perturbation.push_duration", "must be positive")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Criteria:
    """Success thresholds. Stage 1: the tip slides at most ``slip_tol`` [m] and rises at most
    ``lift_tol`` [m] (no slip, no lift). Stage 2: the tip lands within ``landing_tol`` [m] of
    the planned point and never dips below the ground by more than ``clearance_tol`` [m]. Both:
    the trunk angle stays within ``trunk_tol`` [rad] of its plan. With the feet on the ground
    (whole-body stage 2) no sole point rises more than ``foot_lift_tol`` [m] or slides more than
    ``foot_slide_tol`` [m] (``engine.verify.feet``'s LIFT_TOL, SLIDE_TOL). A rollout whose
    joint error exceeds ``abort_error`` [rad, m] is stopped (it has diverged). Saturated
    inputs are not a failure: their share of time is reported."""

    slip_tol: float = 0.005
    lift_tol: float = 0.002
    landing_tol: float = 0.02
    clearance_tol: float = 0.002
    trunk_tol: float = 0.1
    abort_error: float = 1.0
    foot_lift_tol: float = 1e-3
    foot_slide_tol: float = 1e-4

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _frac(f"criteria.{f.name}", getattr(self, f.name), 10.0)


MAX_SAMPLES = 100000


@dataclass(frozen=True)
class RobustnessSettings:
    """``samples`` plants drawn with ``seed``; ``perturbation``, ``control``, ``criteria``;
    ``push_search``: bisect the largest push recovered (at ``perturbation.push_time``) up to
    ``push_max`` [N·s] to a relative ``push_tol``."""

    samples: int = 20
    seed: int = 0
    perturbation: Perturbation = field(default_factory=Perturbation)
    control: ControlSettings = field(default_factory=ControlSettings)
    criteria: Criteria = field(default_factory=Criteria)
    push_search: bool = True
    push_max: float = 200.0
    push_tol: float = 0.05

    def __post_init__(self) -> None:
        if (
            not isinstance(self.samples, int)
            or isinstance(self.samples, bool)
            or not 1 <= self.samples <= MAX_SAMPLES
        ):
            raise ParameterError("samples", f"must be an integer in [1, {MAX_SAMPLES}]")
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ParameterError("seed", "must be a non-negative integer")
        if not isinstance(self.push_max, (int, float)) or not 0 < self.push_max <= 1000:
            raise ParameterError("push_max", "must lie in (0, 1000] N·s")
        if not isinstance(self.push_tol, (int, float)) or not 0.001 <= self.push_tol <= 0.5:
            raise ParameterError("push_tol", "must lie in [0.001, 0.5]")


def settings_from_dict(data: dict[str, Any]) -> RobustnessSettings:
    """Settings from plain JSON (partial; unknown keys raise ``ParameterError`` naming them)."""

    def build(cls: type, values: Any, where: str) -> Any:
        if not isinstance(values, dict):
            raise ParameterError(where, "must be an object")
        known = {f.name: f for f in dataclasses.fields(cls)}
        kw = {}
        for k, v in values.items():
            if k not in known:
                raise ParameterError(
                    f"{where}.{k}" if where else k,
                    f"unknown field; known: {', '.join(sorted(known))}",
                )
            sub = _NESTED.get((cls, k))
            kw[k] = build(sub, v, f"{where}.{k}" if where else k) if sub else v
        try:
            return cls(**kw)
        except TypeError as exc:
            raise ParameterError(where or "settings", str(exc)) from exc

    return build(RobustnessSettings, data, "")


_NESTED = {
    (RobustnessSettings, "perturbation"): Perturbation,
    (RobustnessSettings, "control"): ControlSettings,
    (RobustnessSettings, "criteria"): Criteria,
    (ControlSettings, "stage1"): Stage1Gains,
    (ControlSettings, "stage2"): Stage2Weights,
    (ControlSettings, "legs"): LegGains,
}
