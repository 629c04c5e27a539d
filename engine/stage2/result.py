"""Stage 2's result objects: the stage 1 → 2 ``Transition`` (N18), the ``GridSolution`` kept for
``engine.conflict`` and the ``Stage2Result``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import dynamics, kinematics
from .. import feet as feet_mod
from ..model import ChainModel
from ..reasons import Reason
from .affine import Affine
from .constraints import Bound
from .exact import Interval, RowExtrema
from .path import Coefficients, Path


@dataclass(frozen=True)
class Transition:
    """The stage 1 → 2 velocity jump at the frozen pose (N18): the full q̇ (9,) at the end of
    stage 1 (``qd_before``) and at the start of stage 2 (``qd_after``: legs stopped, the crutch
    joints at q′(s0)·ṡ0), the ``impulse`` M·Δq̇ (9,) [N·m·s, N·s] the actuators and contacts must
    supply, the kinetic energies before and after and the energy of the jump ½Δq̇ᵀMΔq̇ [J];
    the touchdown velocities (2,) [m/s] of the swing heel (end of stage 1) and of the crutch tip
    (end of stage 2)."""

    qd_before: np.ndarray
    qd_after: np.ndarray
    impulse: np.ndarray
    kinetic_before: float
    kinetic_after: float
    jump_energy: float
    heel_touchdown: np.ndarray
    tip_touchdown: np.ndarray

    def to_dict(self) -> dict:
        return {
            "qd_before": self.qd_before,
            "qd_after": self.qd_after,
            "velocity_jump": self.qd_after - self.qd_before,
            "impulse": self.impulse,
            "kinetic_energy_before_J": self.kinetic_before,
            "kinetic_energy_after_J": self.kinetic_after,
            "jump_energy_J": self.jump_energy,
            "swing_heel_touchdown_velocity": self.heel_touchdown,
            "crutch_tip_touchdown_velocity": self.tip_touchdown,
        }


def transition(
    full: ChainModel,
    q: np.ndarray,
    qd_before: np.ndarray,
    qd_after: np.ndarray,
    tip_velocity: np.ndarray,
) -> Transition:
    """The velocity jump at the frozen pose ``q`` (9,) from ``qd_before`` to ``qd_after``."""
    M = dynamics.mass_matrix(full, q)[0]
    dq = qd_after - qd_before
    heel = kinematics.velocities(full, q, qd_before, np.array([full.index("heel_r")]))[0, 0]
    return Transition(
        qd_before,
        qd_after,
        M @ dq,
        float(0.5 * qd_before @ M @ qd_before),
        float(0.5 * qd_after @ M @ qd_after),
        float(0.5 * dq @ M @ dq),
        heel,
        tip_velocity,
    )


@dataclass(frozen=True)
class GridSolution:
    """Stage 2 on its path grid, kept for what is built on it (``engine.conflict``): the
    ``path``, its ``coefficients`` ``co``, the legs-welded solution ``aff`` of eq. (27) (None on a
    singular path without a saddle), the feet's bounds (``feet_bounds``; empty unless
    ``whole_body`` with ``aff``), their ``row_extrema`` ``feet_rows`` (None on a saddle's
    path, whose interval leaves samples out, or without feet bounds), the feet's ``geo`` and
    the bounds of the w > 0 row along ``aff`` (``stall``; empty without ``aff``) with their
    ``row_extrema`` (``stall_rows``; None where ``feet_rows`` is, or without ``aff``): none
    depends on an actuator bound."""

    path: Path
    co: Coefficients
    aff: Affine | None
    feet: list[Bound]
    feet_rows: RowExtrema | None = None
    geo: feet_mod.FeetGeometry | None = None
    stall: list[Bound] = field(default_factory=list)
    stall_rows: RowExtrema | None = None


@dataclass(frozen=True)
class Stage2Result:
    """Stage-2 outcome. ``feasible``/``reason`` (a ``Reason``) under the contact model
    ``contacts`` (options.stage2_contacts); ``interval`` the ṡ0 interval under that model and
    ``welded`` the legs-welded one (A22; the same object under ``legs_welded``). A trajectory
    exists when ``trajectory_scope`` is set: ``"whole_body"`` (executable) or ``"legs_welded"``
    (the paper's scope; under whole_body with ``feasible`` False it shows what the plan demands,
    N15); ``executable`` says whether the plan can be carried out with the chosen contacts;
    ``robust`` is False for a single ṡ0 through a saddle.

    With a trajectory: the time law ``t``, ``s``, ``sdot``, ``sddot`` (K,), the motion ``q``,
    ``qd``, ``qdd`` (K, 3), efforts ``tau4`` (the lumbar torque applied: the motor's, the
    spring's, 0 when passive; N-J2) with ``tau4_residual`` (eq. 25's θ4 row minus it, ≈ 0),
    ``tau5`` [N·m], ``f6`` [N],
    ``tip_desired`` (K, 2) the tip on the time-scaled path, ``tip_nominal`` (K, 2) the path at
    s = t, ``tip_simulated`` (K, 2) and ``theta4_simulated`` (K,) from the open-loop forward
    simulation (eq. 29), ``feet`` (``engine.feet.FeetReport``) and ``transition``; the phase plane
    on the path grid (``w_lower``/``w_upper`` under ``contacts``, ``feet_lower``/``feet_upper``
    from the feet alone). ``time_law`` (``options.stage2_time_law``, N-J4),
    ``min_duration_s`` the fastest rest-to-rest swing under every constraint (TOPP-RA, only
    with an actuated lumbar joint, else None) and ``law_slack`` the smallest relative slack of
    every constraint along a free law (≥ 0 feasible; None under the passive law)."""

    feasible: bool
    reason: Reason
    interval: Interval
    welded: Interval
    contacts: str = "legs_welded"
    executable: bool = False
    trajectory_scope: str | None = None
    robust: bool | None = None
    sdot0: float | None = None
    duration: float | None = None
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdot: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sddot: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    qdd: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    tau4: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tau4_residual: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tau5: np.ndarray = field(default_factory=lambda: np.zeros(0))
    f6: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tip_desired: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tip_nominal: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tip_simulated: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    theta4_simulated: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tip_error_max: float | None = None
    theta4_error_max: float | None = None
    grid_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    feet_lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    feet_upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    w_chosen: np.ndarray = field(default_factory=lambda: np.zeros(0))
    P0: np.ndarray | None = None
    Q0: np.ndarray | None = None
    feet: feet_mod.FeetReport | None = None
    transition: Transition | None = None
    time_law: str = "passive"
    min_duration_s: float | None = None
    law_slack: float | None = None

    @property
    def has_trajectory(self) -> bool:
        """A time law exists (feasible, or shown at the welded ṡ0, N15)."""
        return self.trajectory_scope is not None


@dataclass(frozen=True)
class DemandMotion:
    """What the sizing reads of its demand run (``engine.pipeline.sizing_of``, MODEL.md N-DR3;
    ``solve.demand_motion``): a stage-2 trajectory's time law ``t`` (K,), efforts ``tau4``,
    ``tau5``, ``f6`` (K,) and motion ``qd``, ``qdd`` (K, 3) as a ``Stage2Result`` holds them,
    and the feet report's leg torques ``leg_tau`` (K, 6), or (0, 6) when not computed (no
    ``bounds.leg_torque_max`` to check). Not executable (the scenario's own bounds, not the
    drives')."""

    t: np.ndarray
    tau4: np.ndarray
    tau5: np.ndarray
    f6: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    leg_tau: np.ndarray
    executable: bool = False

    @property
    def has_trajectory(self) -> bool:
        return True
