"""Playback frames of one analysis: every point of the mechanism at every sample of stage 1,
stage 2 and stage 3, and the pose at any playback time over consecutive steps
(``app.services.PLAYBACK_STEPS``).

This is a *view* of the engine's results: positions come from ``engine.kinematics.positions``
of the full model (stage 2 re-inserts θ4, θ5, d6 into the frozen stage-1 final pose, A22) and
of stage 3's model re-rooted at the rear toe (``engine.stage3.stage3_model``), the forces,
friction ratios and slip verdicts are the engine's. Nothing is computed here that the engine
does not already define; the only additions are the fixed stance-foot outline (heel, sole, toe,
which the chain model does not carry because the foot does not move), linear interpolation in
time and the next steps: the cycle's step with the legs swapped (``engine.stage3.MIRROR``: the
front foot of one step is the stance foot of the next) and moved forward by the step's advance
(the front sole's x at the stage-3 end), as the cycle's closure (MODEL.md N-S3.7) says the next
step begins.

World frame x forward, z up (the model's x–z plane) and y = 0 for every point.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from app.services import PLAYBACK_STEPS
from engine import kinematics
from engine.model import ChainModel
from engine.params import Body, Scenario
from engine.results import Analysis, check_conditions
from engine.stage3 import stage3_model

#: Extra fixed points of the stance foot (it is the chain's base and does not move).
STANCE_FOOT = ("sole_l", "toe_l", "heel_l", "foot_l_com")
#: Path parameters at which the scene's stage-2 tip path is drawn (evenly spaced).
TIP_PATH_POINTS = 201


def _swapped(name: str) -> str:
    """The point of the other leg: ``knee_l`` ↔ ``knee_r``, ``shank_l_com`` ↔ ``shank_r_com``."""
    for a, b in (("_l", "_r"), ("_r", "_l")):
        if name.endswith(a) or a + "_" in name:
            return name.replace(a, b, 1)
    return name


@dataclass(frozen=True)
class Frames:
    """One step: ``t`` (M,) [s] stage 1, 2, then 3; ``stage`` (M,) 1, 2 or 3; ``points``
    (M, P, 2) [m] in the order of ``names`` and ``com`` (M, 2) [m], formed on first use (a pose
    needs only its two samples: ``samples``); ``crutch_force``/``foot_force`` (M, 2)
    ground-on-body (tangential, normal) [N], NaN where not computed (stages 2 and 3); the
    user's friction coefficients and whether each contact slips somewhere in stage 1;
    ``tip_path`` (K, 2) the stage-2 tip path, the planned one at ``TIP_PATH_POINTS`` path
    parameters (the same curve whatever the time law, so a change of a mass leaves it as it
    was); ``swing_ankle_path`` (N, 2);
    ``footprints`` a list of (label, heel x, toe x); ``crutch_marks`` tip ground points [m];
    ``step`` length d [m]. Played ``steps`` times, each ``step_time`` [s] long and ``advance``
    [m] ahead of the one before, every other one with the legs swapped (``mirror``: the point
    index of each name's other-leg twin)."""

    t: np.ndarray
    stage: np.ndarray
    samples: Samples = field(repr=False)
    names: tuple[str, ...]
    crutch_force: np.ndarray
    foot_force: np.ndarray
    mu_crutch: float
    mu_foot: float
    slip_crutch: bool
    slip_foot: bool
    tip_path: np.ndarray
    swing_ankle_path: np.ndarray
    footprints: tuple[tuple[str, float, float], ...]
    crutch_marks: tuple[float, ...]
    step: float
    stage2_feasible: bool
    stage2_executable: bool = True
    steps: int = 1
    step_time: float = 0.0
    advance: float = 0.0
    mirror: np.ndarray | None = None

    def index(self, name: str) -> int:
        return self.names.index(name)

    @cached_property
    def points(self) -> np.ndarray:
        """Every point at every sample, (M, P, 2) [m]."""
        return self.samples.points(slice(None))

    @cached_property
    def com(self) -> np.ndarray:
        """The centre of mass at every sample, (M, 2) [m]."""
        return self.samples.com(self.points)

    @property
    def span(self) -> tuple[float, float]:
        t0 = float(self.t[0])
        return t0, (t0 + self.steps * self.step_time if self.steps > 1 else float(self.t[-1]))

    def step_of(self, t: float) -> tuple[int, float]:
        """The step (0-based) playing at time ``t`` [s] (clamped to the span) and the time
        within it on the first step's clock."""
        lo, hi = self.span
        t = float(min(max(t, lo), hi))
        if self.steps <= 1:
            return 0, t
        k = min(int((t - lo) // self.step_time), self.steps - 1)
        return k, t - k * self.step_time

    def at(self, t: float) -> Pose:
        """The pose at playback time ``t`` [s] (clamped to the span), linearly interpolated;
        in step k the legs swapped when k is odd and everything k·``advance`` ahead."""
        k, local = self.step_of(t)
        pose = self._at(local)
        shift = np.array([k * self.advance, 0.0])
        points = pose.points if k % 2 == 0 or self.mirror is None else pose.points[self.mirror]
        return Pose(
            pose.t + k * self.step_time,
            pose.stage,
            points + shift,
            pose.crutch_force,
            pose.foot_force,
            pose.com + shift,
            k,
            pose.stance_sole + shift,
        )

    def _at(self, t: float) -> Pose:
        tt = self.t
        t = float(min(max(t, tt[0]), tt[-1]))
        j = int(np.searchsorted(tt, t, side="right"))
        j = min(max(j, 1), tt.size - 1)
        i = j - 1
        h = tt[j] - tt[i]
        a = 0.0 if h <= 0 or self.stage[i] != self.stage[j] else (t - tt[i]) / h
        if self.stage[i] != self.stage[j]:  # no blending across the stage change
            k = i if t < tt[j] else j
            i = j = k

        def lerp(x: np.ndarray) -> np.ndarray:
            return x[0] + a * (x[1] - x[0])

        rows = np.array([i, j])
        two = self.points[rows] if "points" in self.__dict__ else self.samples.points(rows)
        points = lerp(two)
        return Pose(
            t,
            int(self.stage[i]),
            points,
            lerp(self.crutch_force[rows]),
            lerp(self.foot_force[rows]),
            lerp(self.samples.com(two)),
            0,
            points[self.index("sole_l")],
        )


@dataclass(frozen=True)
class Pose:
    """One instant: ``points`` (P, 2) [m], forces (2,) [N] (NaN if not computed), ``com`` (2,),
    the ``step`` (0-based) and its stance foot's sole ``stance_sole`` (2,) [m]."""

    t: float
    stage: int
    points: np.ndarray
    crutch_force: np.ndarray
    foot_force: np.ndarray
    com: np.ndarray
    step: int
    stance_sole: np.ndarray


@dataclass(frozen=True)
class Samples:
    """Where the frame points come from: the full model's coordinates ``q12`` (K, n) of stages
    1 and 2 with the stance ``foot``'s fixed points (4, 2) [m], then stage 3's ``q3`` (L, 10) on
    its model re-rooted at the rear toe (``engine.stage3.stage3_model``)."""

    scenario: Scenario
    model: ChainModel
    q12: np.ndarray
    foot: np.ndarray
    q3: np.ndarray

    @cached_property
    def _model3(self) -> ChainModel:
        return stage3_model(self.scenario, self.model)

    def points(self, rows: np.ndarray | slice) -> np.ndarray:
        """The frame points (R, P, 2) [m] at the sample ``rows`` (stage 1, 2 then 3 order)."""
        k = self.q12.shape[0]
        rows = np.arange(k + self.q3.shape[0])[rows]
        early = rows < k
        late = rows[~early] - k
        p12 = kinematics.positions(self.model, self.q12[rows[early]])
        p12 = np.concatenate([p12, np.broadcast_to(self.foot, (p12.shape[0], 4, 2))], axis=1)
        if not late.size:
            return p12
        p3 = _stage3_points(self.scenario, self.model, self._model3, self.q3[late])
        out = np.empty((rows.size, *p12.shape[1:]))
        out[early], out[~early] = p12, p3
        return out

    def com(self, points: np.ndarray) -> np.ndarray:
        """The whole body's centre of mass (R, 2) [m] of frame ``points`` (R, P, 2), as
        ``engine.stage1`` forms it."""
        idx = self.model.massive
        m = self.model.mass[idx]
        return np.einsum("p,npc->nc", m, points[:, idx]) / m.sum()


def build_frames(a: Analysis) -> Frames:
    """Frames of ``a``: stage 1 samples then (if it has a trajectory) stage 2 samples and, with
    the cycle's stage 3 after them, stage 3's, played ``PLAYBACK_STEPS`` times;
    ``stage2_executable`` False for a trajectory shown at the legs-welded ṡ0 (N15); the slip
    flags are the engine's verdicts (``engine.results.check_conditions``). Of the points, only
    those the scene draws at once are formed here (the swing ankle's path, the footprints, the
    crutch marks and the next step's advance): a pose forms its own two samples."""
    sc, model, s1, s2 = a.scenario, a.model, a.stage1, a.stage2
    verdicts = check_conditions(a)
    q1 = s1.motion.q
    t1 = s1.motion.t
    if s2.has_trajectory and s2.q.shape[0]:  # N15: also the not-executable welded ṡ0
        q2 = np.tile(a.setup.q_full_final, (s2.q.shape[0], 1))
        q2[:, 3:6] = s2.q  # θ4, θ5, d6 of the reduced model (A22: legs frozen)
        t2 = s2.t + t1[-1]
    else:
        q2, t2 = np.zeros((0, q1.shape[1])), np.zeros(0)
    b = sc.body
    # the stance foot (sole, toe, heel, its centre of mass) where stages 1 and 2 hold it
    foot = np.array([[0.0, 0.0], [b.l_af, 0.0], [-b.l_ab, 0.0], [0.0, _foot_com(b)]])
    s3, cy = a.stage3, a.cycle
    whole = bool(t2.size) and s3 is not None and cy is not None and s3.motion.t.size > 0
    t3 = s3.motion.t + t1[-1] + cy.stage_times[1] if whole else np.zeros(0)  # the step clock
    q3 = s3.motion.q if whole else np.zeros((0, 10))
    samples = Samples(sc, model, np.vstack([q1, q2]), foot, q3)
    names = tuple(model.point_names) + STANCE_FOOT
    nan2 = np.full((t2.size + t3.size, 2), np.nan)
    crutch = np.vstack([s1.crutch_force, nan2])
    footf = np.vstack([s1.foot_force, nan2])
    stage = np.concatenate(
        [np.full(n, k, dtype=int) for k, n in ((1, t1.size), (2, t2.size), (3, t3.size))]
    )
    t = np.concatenate([t1, t2, t3])
    # the samples drawn at once: stage 1's ends, stage 2's end and the step's last
    ends = [0, t1.size - 1] + ([t1.size + t2.size - 1] if t2.size else []) + [t.size - 1]
    few = samples.points(np.array(ends))
    ia, ih, it = names.index("ankle_r"), names.index("heel_r"), names.index("toe_r")
    prints = [
        ("stance", -b.l_ab, b.l_af),
        ("swing start", float(few[0, ih, 0]), float(few[0, it, 0])),
        ("swing end", float(few[1, ih, 0]), float(few[1, it, 0])),
    ]
    itip = names.index("tip")
    marks = [float(few[0, itip, 0])]
    if t2.size:
        marks.append(float(few[2, itip, 0]))
    steps = PLAYBACK_STEPS if whole else 1
    return Frames(
        t=t,
        stage=stage,
        samples=samples,
        names=names,
        crutch_force=crutch,
        foot_force=footf,
        mu_crutch=sc.friction.mu_crutch,
        mu_foot=sc.friction.mu_foot,
        slip_crutch=verdicts["crutch_slip"] is not None,
        slip_foot=verdicts["foot_slip"] is not None,
        tip_path=_tip_path(a) if t2.size else np.zeros((0, 2)),
        swing_ankle_path=kinematics.positions(model, q1, np.array([ia]))[:, 0],
        footprints=tuple(prints),
        crutch_marks=tuple(marks),
        step=sc.gait.d,
        stage2_feasible=bool(t2.size),
        stage2_executable=bool(s2.executable) if t2.size else True,
        steps=steps,
        step_time=float(t[-1] - t[0]) if whole else 0.0,
        # the next step's stance sole: this step's front sole where stage 3 leaves it flat
        advance=float(few[-1, names.index("sole_r"), 0]) if whole else 0.0,
        mirror=np.array([names.index(_swapped(n)) for n in names]),
    )


def _tip_path(a: Analysis) -> np.ndarray:
    """The crutch tip along stage 2's planned path (eqs. 11–12, ``Stage2Setup.path``) at
    ``TIP_PATH_POINTS`` path parameters from s0 to sf, (K, 2) [m]."""
    setup = a.setup
    s = np.linspace(setup.plan.s0, setup.plan.sf, TIP_PATH_POINTS)
    tip = np.array([setup.model.index("tip")])
    return kinematics.positions(setup.model, setup.path(s, a.scenario).q, tip)[:, 0]


def _foot_com(b: Body) -> float:
    """Height of the stance foot's centre of mass above its sole while flat [m] (as
    ``engine.stage3.stage3_model`` places it: ``com_fractions[0]``·L0 below the ankle)."""
    return (1 - b.com_fractions[0]) * b.L0


def _stage3_points(sc: Scenario, model: ChainModel, m3: ChainModel, q3: np.ndarray) -> np.ndarray:
    """Every frame point at stage 3's samples q3 (N, 10) [m], world frame: the full model's
    points from stage 3's chain ``m3`` rooted at the rear toe, the rear foot's sole on its
    toe–heel line l_af from the toe, and its toe, heel and centre of mass."""
    p3 = kinematics.positions(m3, q3)
    names = m3.point_names
    toe, heel = p3[:, names.index("toe_l")], p3[:, names.index("heel_l")]
    b = sc.body
    sole = toe + (heel - toe) * (b.l_af / (b.l_af + b.l_ab))
    full = p3[:, : len(model.point_names)]
    return np.concatenate(
        [
            full,
            sole[:, None],
            toe[:, None],
            heel[:, None],
            p3[:, names.index("foot_l_com")][:, None],
        ],
        axis=1,
    )
