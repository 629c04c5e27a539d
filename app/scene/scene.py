"""The 3D scene of one viser client: built once with stable paths, then only updated.

Everything lives under ``/exo``, in few nodes: each node is at least one draw call per frame,
and in software WebGL (headless, no GPU) a draw call costs milliseconds of CPU in every frame
viser renders after an update. So: the links, the centre of mass's drop line and
its ground mark are one batched cylinder mesh; the joints and the centre of mass one batched
sphere mesh; both friction cones (half-angle atan(μ), at the crutch tip and the stance foot) one
batched cone mesh; the step marks, footprints and the swing-ankle and crutch-tip paths
(simplified to ``PATH_TOL``) one line-segments node; the reaction forces are arrows
(``SCALE_N_PER_M`` newtons per metre). Poses are set inside ``client.atomic()`` and flushed at
once. The scene holds no physics: it draws ``Frames``.
"""

from __future__ import annotations

import threading

import numpy as np
import viser

from .frames import Frames, Pose

SCALE_N_PER_M = 500.0  # arrow length: 1 m per 500 N
CONE_HEIGHT = 0.22  # [m]
#: The drawn swing-ankle and crutch-tip paths stay this close to the computed ones [m]: each
#: line segment is one instance of viser's line shader, and software WebGL pays ~50 µs of CPU
#: per instance per frame (257 segments at every 2nd–10th sample cost ~13 ms a frame).
PATH_TOL = 0.001
#: The reaction arrows and the centre of mass are drawn this far in front of the sagittal plane
#: (toward the default camera, −y) so the links do not hide them.
ARROW_OFFSET_Y = -0.1

BLUE, ORANGE, GREY = (31, 119, 180), (255, 127, 14), (82, 96, 109)
GREEN, DARK = (44, 160, 44), (31, 41, 51)

#: (name, from point, to point, radius [m], colour): both legs with feet, pelvis, trunk, crutch.
LINKS = (
    ("stance sole", "heel_l", "toe_l", 0.014, BLUE),
    ("stance foot", "ankle_l", "sole_l", 0.016, BLUE),
    ("stance shank", "ankle_l", "knee_l", 0.028, BLUE),
    ("stance thigh", "knee_l", "hip", 0.034, BLUE),
    ("pelvis", "hip", "lowback", 0.045, GREY),
    ("trunk", "lowback", "shoulder", 0.055, GREY),
    ("crutch tube", "shoulder", "tube_end", 0.022, GREEN),
    ("crutch rod", "rod_top", "tip", 0.013, (120, 200, 120)),
    ("swing thigh", "hip", "knee_r", 0.034, ORANGE),
    ("swing shank", "knee_r", "ankle_r", 0.028, ORANGE),
    ("swing foot", "ankle_r", "sole_r", 0.016, ORANGE),
    ("swing sole", "heel_r", "toe_r", 0.014, ORANGE),
)
#: The scene's clock label per stage.
STAGE_LABELS = {
    1: "stage 1 — crutch on the ground, leg swing",
    2: "stage 2 — crutch swing",
    3: "stage 3 — front foot rolls flat, rear foot to toe-off",
}
JOINTS = ("ankle_l", "knee_l", "hip", "lowback", "shoulder", "tube_end", "knee_r", "ankle_r")
JOINT_RADIUS = 0.036
COM_RADIUS = 0.045  # [m]
COM_COLOR, COM_DROP_COLOR = (250, 200, 0), (160, 120, 0)
SLIP_COLOR = (214, 39, 40)
HIDDEN = 1e-4  # scale of a batch instance that is not shown


def _cylinder(segments: int = 14) -> tuple[np.ndarray, np.ndarray]:
    """Unit cylinder: radius 1 about +z from z = 0 to z = 1, capped."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a)], axis=1)
    v = np.vstack(
        [np.c_[ring, np.zeros(segments)], np.c_[ring, np.ones(segments)], [[0, 0, 0], [0, 0, 1]]]
    )
    f = []
    for i in range(segments):
        j = (i + 1) % segments
        f += [[i, j, segments + j], [i, segments + j, segments + i]]
        f += [[2 * segments, j, i], [2 * segments + 1, segments + i, segments + j]]
    return v.astype(np.float32), np.array(f, dtype=np.uint32)


def _sphere(n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Unit UV sphere."""
    th = np.linspace(0, np.pi, n)
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    v = [[0, 0, 1]]
    for t in th[1:-1]:
        v += [[np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)] for p in ph]
    v.append([0, 0, -1])
    m = 2 * n
    f = [[0, 1 + i, 1 + (i + 1) % m] for i in range(m)]
    for r in range(n - 3):
        a0, b0 = 1 + r * m, 1 + (r + 1) * m
        for i in range(m):
            j = (i + 1) % m
            f += [[a0 + i, b0 + i, b0 + j], [a0 + i, b0 + j, a0 + j]]
    last = len(v) - 1
    base = 1 + (n - 3) * m
    f += [[last, base + (i + 1) % m, base + i] for i in range(m)]
    return np.array(v, dtype=np.float32), np.array(f, dtype=np.uint32)


def _cone(segments: int = 20) -> tuple[np.ndarray, np.ndarray]:
    """Unit cone, apex at the origin, opening up to a radius-1 rim at z = 1 (no cap)."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    v = np.vstack([[0, 0, 0], np.c_[np.cos(a), np.sin(a), np.ones(segments)]])
    f = [[0, 1 + (i + 1) % segments, 1 + i] for i in range(segments)]
    return v.astype(np.float32), np.array(f, dtype=np.uint32)


def _batch(
    sc: viser.SceneApi,
    name: str,
    mesh: tuple[np.ndarray, np.ndarray],
    scales: np.ndarray,
    colors: list,
    **extra: object,
) -> viser.BatchedMeshHandle:
    """One batched mesh, one instance per entry of ``scales``/``colors``, hidden until the first
    scenario poses it; no shadows, no level-of-detail switching."""
    n = len(colors)
    return sc.add_batched_meshes_simple(
        name,
        *mesh,
        batched_wxyzs=np.tile([1.0, 0, 0, 0], (n, 1)),
        batched_positions=np.zeros((n, 3)),
        batched_scales=scales,
        batched_colors=np.array(colors, dtype=np.uint8),
        lod="off",
        cast_shadow=False,
        receive_shadow=False,
        visible=False,
        **extra,
    )


def _xyz(p: np.ndarray) -> np.ndarray:
    """Planar x–z points (..., 2) → scene points (..., 3) with y = 0."""
    p = np.asarray(p, dtype=np.float32)
    out = np.zeros(p.shape[:-1] + (3,), dtype=np.float32)
    out[..., 0], out[..., 2] = p[..., 0], p[..., 1]
    return out


def simplify(path: np.ndarray, tol: float = PATH_TOL) -> np.ndarray:
    """The vertices of polyline ``path`` (K, d) that keep every dropped vertex within ``tol``
    [m] of the simplified line (Ramer–Douglas–Peucker); end points always kept."""
    path = np.asarray(path, dtype=float)
    if len(path) < 3:
        return path
    keep = np.zeros(len(path), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(path) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, chord = path[i], path[j] - path[i]
        rel = path[i + 1 : j] - a
        n = np.linalg.norm(chord)
        if n > 0:  # distance to the chord's segment (projection clipped to it)
            u = np.clip(rel @ chord / n**2, 0.0, 1.0)
            dist = np.linalg.norm(rel - u[:, None] * chord, axis=1)
        else:
            dist = np.linalg.norm(rel, axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tol:
            keep[i + 1 + k] = True
            stack += [(i, i + 1 + k), (i + 1 + k, j)]
    return path[keep]


def _segments(path: np.ndarray) -> np.ndarray:
    """Polyline (K, 3) → segments (K−1, 2, 3); a degenerate segment if K < 2."""
    if len(path) < 2:
        return np.zeros((1, 2, 3), dtype=np.float32)
    return np.stack([path[:-1], path[1:]], axis=1).astype(np.float32)


class ClientScene:
    """The scene nodes of one connected viser client and their handles."""

    def __init__(self, client: viser.ClientHandle) -> None:
        self.client = client
        self.frames: Frames | None = None
        self.rev = 0
        self._lock = threading.Lock()
        self._idx_a: np.ndarray | None = None
        self._crutch_cone_shown: bool | None = None
        self._cone_step: int | None = None  # the step the contact cones stand at
        self._sent: dict[str, tuple] = {}  # the per-scenario values last sent (_changed)
        sc = client.scene
        with client.atomic():
            client.gui.configure_theme(
                control_width="small", show_logo=False, show_share_button=False, dark_mode=False
            )
            sc.set_up_direction("+z")
            # No shadow maps: they double the draw work (and software WebGL feels it).
            sc.configure_default_lights(enabled=True, cast_shadow=False)
            sc.configure_environment_map(hdri=None)  # lit by the two lights below instead
            sc.add_light_hemisphere("/exo/light_sky", intensity=1.5)
            sc.add_light_directional(
                "/exo/light_sun", intensity=1.8, wxyz=(0.88, 0.2, 0.3, 0.3), cast_shadow=False
            )
            self.ground = sc.add_grid(
                "/exo/ground",
                width=3.2,
                height=1.2,
                plane="xy",
                cell_size=0.1,
                section_size=0.5,
                position=(0.3, 0, 0),
                cell_color=(210, 214, 220),
                section_color=(150, 160, 170),
            )
            z = np.zeros((1, 2, 3), dtype=np.float32)
            self.marks = sc.add_line_segments(
                "/exo/marks", z, GREY, thickness=2.5, thickness_units="screen"
            )
            n = len(LINKS) + 2  # + the centre of mass's drop line and ground mark
            self.links = _batch(
                sc,
                "/exo/links",
                _cylinder(),
                np.full((n, 3), HIDDEN),
                [c for *_, c in LINKS] + [COM_DROP_COLOR, COM_COLOR],
            )
            self.joints = _batch(  # + the centre of mass
                sc,
                "/exo/joints",
                _sphere(),
                np.array([JOINT_RADIUS] * len(JOINTS) + [COM_RADIUS], np.float32),
                [(40, 48, 60)] * len(JOINTS) + [COM_COLOR],
            )
            self.forces = sc.add_arrows(
                "/exo/forces",
                np.zeros((2, 2, 3), dtype=np.float32),
                np.array([[214, 39, 40], [214, 39, 40]], dtype=np.uint8),
                shaft_radius=0.012,
                head_radius=0.03,
                head_length=0.06,
                visible=False,
            )
            self.cones = _batch(  # [crutch tip, stance foot]
                sc,
                "/exo/cones",
                _cone(),
                np.full((2, 3), HIDDEN),
                [GREEN, BLUE],
                opacity=0.3,
                side="double",
            )
            self.label = sc.add_label(
                "/exo/clock",
                "waiting for a scenario",
                position=(-0.4, 0, 1.75),
                anchor="bottom-left",
                font_screen_scale=1.1,
            )
            self.status = client.gui.add_markdown("**ExoCrutch scene** · waiting for a scenario")
        client.flush()

    # ------------------------------------------------------------------ per scenario

    def show(self, frames: Frames, rev: int, t: float) -> None:
        """Replace the scenario (rev ``rev``) and pose the model at time ``t``."""
        with self._lock:
            self.frames, self.rev = frames, rev
            fr = frames
            names = fr.names
            self._idx_a = np.array([names.index(a) for _, a, _, _, _ in LINKS])
            self._idx_b = np.array([names.index(b) for _, _, b, _, _ in LINKS])
            self._radius = np.array([r for *_, r, _ in LINKS], dtype=np.float32)
            self._idx_j = np.array([names.index(j) for j in JOINTS])
            self._itip = names.index("tip")
            self._cone_step = None  # new steps: _pose places the contact cones
            d = fr.step
            marks = [[[k * d, -0.3, 0.001], [k * d, 0.3, 0.001]] for k in range(-2, 4)]
            prints, pc, paths = [], [], []
            ankle = simplify(fr.swing_ankle_path)  # once: every step shows them shifted
            tip = simplify(fr.tip_path) if fr.stage2_feasible else None
            for k in range(fr.steps):  # every step's prints and paths, k·advance ahead
                dx = k * fr.advance
                # coloured by the leg, as the links: the legs swap roles every step
                stance, swing = (BLUE, ORANGE) if k % 2 == 0 else (ORANGE, BLUE)
                for j, (_, x0, x1) in enumerate(fr.footprints):
                    c = [[x0 + dx, -0.05], [x1 + dx, -0.05], [x1 + dx, 0.05], [x0 + dx, 0.05]]
                    prints += [[[*c[i], 0.002], [*c[(i + 1) % 4], 0.002]] for i in range(4)]
                    pc += [stance if j == 0 else swing] * 4
                for x in fr.crutch_marks:
                    prints += [
                        [[x + dx - 0.04, 0, 0.002], [x + dx + 0.04, 0, 0.002]],
                        [[x + dx, -0.04, 0.002], [x + dx, 0.04, 0.002]],
                    ]
                    pc += [GREEN] * 2
                shift = np.array([dx, 0.0])
                paths.append((_segments(_xyz(ankle + shift)), swing))
                if tip is not None:
                    paths.append((_segments(_xyz(tip + shift)), GREEN))
            points = np.concatenate(
                [np.array(marks, np.float32), np.array(prints, np.float32)] + [p for p, _ in paths]
            )
            colors = np.array(
                [(150, 160, 170)] * len(marks) + pc + [c for p, c in paths for _ in range(len(p))],
                dtype=np.uint8,
            )
            h = CONE_HEIGHT
            self._cone_scale = np.array(
                [[fr.mu_crutch * h, fr.mu_crutch * h, h], [fr.mu_foot * h, fr.mu_foot * h, h]],
                dtype=np.float32,
            )
            slip = np.array(
                [SLIP_COLOR if fr.slip_crutch else GREEN, SLIP_COLOR if fr.slip_foot else BLUE],
                dtype=np.uint8,
            )
            with self.client.atomic():
                # only what changed goes out: a mass changes no planned path nor footprint,
                # and each update makes the client rebuild that geometry (issue 33)
                if self._changed("marks", points, colors):
                    self.marks.points = points
                    self.marks.colors = np.repeat(colors[:, None, :], 2, axis=1)
                if self._changed("slip", slip):
                    self.cones.batched_colors = slip
                if self._changed("visible", True):
                    for node in (self.links, self.joints, self.cones):
                        node.visible = True
                self._crutch_cone_shown = None  # new μ: _pose sends the cone scales
                stage2 = "feasible" if fr.stage2_feasible else "infeasible"
                if fr.stage2_feasible and not fr.stage2_executable:
                    stage2 = "**NOT EXECUTABLE** (shown at the legs-welded ṡ0)"
                steps = f" · {fr.steps} steps, the legs swapping" if fr.steps > 1 else ""
                self.status.content = (
                    f"**Scenario #{rev}** · d = {fr.step:.3g} m · stage 2 {stage2}{steps}  \n"
                    f"arrows: 1 m = {SCALE_N_PER_M:.0f} N · cones: your μ "
                    f"(red = slips)"
                )
                self._pose(fr.at(t))
            self.client.flush()

    def _changed(self, what: str, *values: object) -> bool:
        """Whether ``values`` differ from those last sent as ``what`` (then kept as sent)."""
        last = self._sent.get(what)
        same = last is not None and all(map(np.array_equal, last, values))
        if same:
            return False
        self._sent[what] = values
        return True

    # ------------------------------------------------------------------ per frame

    def set_time(self, t: float) -> None:
        """Pose the model at playback time ``t`` [s]."""
        with self._lock:
            if self.frames is None:
                return
            with self.client.atomic():
                self._pose(self.frames.at(t))
            self.client.flush()

    def _pose(self, p: Pose) -> None:
        a, b = p.points[self._idx_a], p.points[self._idx_b]
        v = b - a
        length = np.hypot(v[:, 0], v[:, 1])
        phi = np.arctan2(v[:, 0], v[:, 1])  # from +z toward +x: a rotation about +y
        n = len(LINKS)
        wxyz = np.zeros((n + 2, 4), dtype=np.float32)
        wxyz[:n, 0], wxyz[:n, 2] = np.cos(phi / 2), np.sin(phi / 2)
        wxyz[n:, 0] = 1.0  # the drop line and the ground mark stand along +z
        com = _xyz(p.com)
        com[1] = ARROW_OFFSET_Y  # in front of the links, like the arrows (it sits inside them)
        ground = com.copy()
        ground[2] = 0.0
        pos = np.concatenate([_xyz(a), [ground, ground]])
        scales = np.empty((n + 2, 3), dtype=np.float32)
        scales[:n, 0] = scales[:n, 1] = self._radius
        scales[:n, 2] = np.maximum(length, 1e-4)
        scales[n] = (0.005, 0.005, max(float(com[2]), 1e-4))
        scales[n + 1] = (COM_RADIUS, COM_RADIUS, 0.004)
        self.links.batched_positions = pos.astype(np.float32)
        self.links.batched_wxyzs = wxyz
        self.links.batched_scales = scales
        self.joints.batched_positions = np.concatenate([_xyz(p.points[self._idx_j]), [com]])
        in_contact = p.stage == 1
        has_force = bool(np.isfinite(p.crutch_force).all() and np.isfinite(p.foot_force).all())
        if p.step != self._cone_step:  # each step's crutch tip and stance sole on the ground
            start = self.frames.at(self.frames.span[0] + p.step * self.frames.step_time)
            self.cones.batched_positions = _xyz(
                np.stack([start.points[self._itip], start.stance_sole])
            )
            self._cone_step = p.step
        if has_force:
            tip, sole = _xyz(p.points[self._itip]), _xyz(p.stance_sole)
            tip[1] = sole[1] = ARROW_OFFSET_Y
            fc, ff = _xyz(p.crutch_force / SCALE_N_PER_M), _xyz(p.foot_force / SCALE_N_PER_M)
            self.forces.points = np.array([[tip, tip + fc], [sole, sole + ff]], dtype=np.float32)
        self.forces.visible = has_force
        if in_contact != self._crutch_cone_shown:  # the crutch cone goes with the contact
            cs = self._cone_scale.copy()
            if not in_contact:
                cs[0] = HIDDEN
            self.cones.batched_scales = cs
            self._crutch_cone_shown = in_contact
        stage = STAGE_LABELS[p.stage]
        steps = f"step {p.step + 1} of {self.frames.steps}   " if self.frames.steps > 1 else ""
        self.label.text = f"t = {p.t:.3f} s   {steps}{stage}"
