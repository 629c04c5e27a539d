"""The viewer side without a browser: playback frames against the engine, pairing paths, the
exact-port rule, the per-tab sessions (latest value wins) and the page's endpoints."""

from __future__ import annotations

import socket

import numpy as np
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from starlette.websockets import WebSocketDisconnect

from app.config import Settings
from app.main import create_app
from app.scene import ViewerPortError, session_from_path, start_viewer
from app.scene.frames import build_frames
from app.scene.scene import PATH_TOL, simplify
from app.services import analysis, resolve_scenario
from app.views.controls import GROUPS, control_paths
from app.views.figures import PANELS
from app.web import ui
from app.web.sessions import SESSIONS, prepare_scenario
from engine.errors import ParameterError
from engine.params import Scenario, scenario_from_dict, scenario_to_dict


@pytest.fixture(scope="module")
def paper():
    return analysis(resolve_scenario({}))


def test_frames_match_the_engine(paper):
    fr = build_frames(paper)
    n1 = paper.stage1.motion.t.size
    assert fr.t.size == n1 + paper.stage2.t.size + paper.stage3.motion.t.size
    assert np.all(np.diff(fr.t) >= 0)
    # Stage 1: the centre of mass is the engine's; the crutch tip stays at its ground point.
    np.testing.assert_allclose(fr.com[:n1], paper.stage1.com, atol=1e-12)
    tip = fr.points[:, fr.index("tip")]
    np.testing.assert_allclose(
        tip[:n1], np.broadcast_to([paper.scenario.gait.d, 0], (n1, 2)), atol=1e-9
    )
    # Stage 2: the full model with (θ4, θ5, d6) re-inserted reproduces the reduced model's tip.
    n2 = n1 + paper.stage2.t.size
    np.testing.assert_allclose(tip[n1:n2], paper.stage2.tip_desired, atol=1e-9)
    assert np.isnan(fr.crutch_force[n1:]).all() and np.isfinite(fr.crutch_force[:n1]).all()


def test_stage_3_frames_keep_the_contacts_stage_3_plans(paper):
    """Stage 3 (N-S3.2): the crutch tip stays where stage 2 landed it; in the front heel
    rotation the front heel stays on the ground and the rear sole flat at the origin; in the
    rear toe rotation the front sole lies flat and the rear toe stays put. Read from the frames'
    points, i.e. from stage 3's chain rooted at the rear toe."""
    fr = build_frames(paper)
    s3 = paper.stage3
    k3 = fr.t.size - s3.motion.t.size
    assert (fr.stage[k3:] == 3).all() and fr.stage[k3 - 1] == 2
    pts = fr.points[k3:]
    at = {n: pts[:, fr.index(n)] for n in ("tip", "heel_r", "toe_r", "sole_l", "toe_l", "heel_l")}
    np.testing.assert_allclose(
        at["tip"], np.broadcast_to(fr.points[k3 - 1, fr.index("tip")], at["tip"].shape), atol=1e-9
    )
    one, two = s3.phase == 0, s3.phase == 1
    np.testing.assert_allclose(
        at["heel_r"][one], np.broadcast_to(at["heel_r"][0], at["heel_r"][one].shape), atol=1e-9
    )
    assert np.abs(at["heel_r"][:, 1]).max() < 1e-9  # the front heel on the ground throughout
    np.testing.assert_allclose(at["sole_l"][one], 0.0, atol=1e-9)
    np.testing.assert_allclose(at["heel_l"][one, 1], 0.0, atol=1e-9)
    np.testing.assert_allclose(at["toe_r"][two, 1], 0.0, atol=1e-9)  # the front foot flat
    b = paper.scenario.body
    np.testing.assert_allclose(
        at["toe_l"], np.broadcast_to([b.l_af, 0.0], at["toe_l"].shape), atol=1e-9
    )
    assert at["heel_l"][-1, 1] > 0.01  # the rear heel lifted by the toe-off


def test_the_scene_plays_three_steps_with_the_legs_swapped(paper):
    """Three steps of the cycle: each one step time long, one step length (the cycle's, from
    engine.cycle) ahead of the one before, continuous across the step change (the closure), and
    in the second step the right foot is the stance foot, fixed on the ground in stage 1."""
    fr = build_frames(paper)
    cy = paper.cycle
    assert fr.steps == 3
    np.testing.assert_allclose(fr.step_time, cy.step_time, rtol=1e-12)
    np.testing.assert_allclose(fr.advance, cy.step_length, atol=1e-12)
    lo, hi = fr.span
    np.testing.assert_allclose(hi - lo, 3 * cy.step_time, rtol=1e-12)
    dt = np.diff(fr.t)
    moved = np.abs(np.diff(fr.points, axis=0))[dt > 0]
    speed = (moved / dt[dt > 0, None, None]).max()  # the fastest point [m/s]
    for k in (1, 2):
        t = lo + k * fr.step_time
        before, after = fr.at(t - 1e-9), fr.at(t + 1e-9)
        assert (before.step, after.step) == (k - 1, k)
        assert np.abs(before.points - after.points).max() < 2e-9 * speed + 1e-12
    n1 = paper.stage1.motion.t.size
    second = [fr.at(t + fr.step_time) for t in fr.t[:n1:50]]
    sole_r = np.array([p.points[fr.index("sole_r")] for p in second])
    np.testing.assert_allclose(sole_r, np.broadcast_to([fr.advance, 0.0], sole_r.shape), atol=1e-9)
    for p in second:
        np.testing.assert_allclose(p.stance_sole, [fr.advance, 0.0], atol=1e-9)
    # the other leg swings: its ankle takes the first step's swing ankle path, one step ahead
    swing = np.array([p.points[fr.index("ankle_l")] for p in second])
    np.testing.assert_allclose(swing, fr.swing_ankle_path[::50] + [fr.advance, 0.0], atol=1e-9)


def test_the_scene_sends_the_paths_and_footprints_only_when_they_change(paper):
    """A trunk mass changes no planned path (stages 1-3 are planned kinematics): the scene's
    ground marks, paths and slip colours are not sent again; a step length moves them, and
    they are (each update rebuilds that geometry in the client, issue 33)."""
    from unittest.mock import MagicMock

    from app.scene.scene import ClientScene

    scene = ClientScene(MagicMock())
    scene.show(build_frames(paper), 1, 0.0)
    first = scene.marks.points
    assert first.shape[1:] == (2, 3) and len(first) > 20
    heavier = build_frames(analysis(resolve_scenario({"body": {"M4": 5.9}})))
    assert heavier.t.size != build_frames(paper).t.size  # another time law, the same paths
    for path in ("swing_ankle_path", "tip_path"):
        np.testing.assert_array_equal(getattr(heavier, path), getattr(build_frames(paper), path))
    scene.marks.points = scene.cones.batched_colors = None
    scene.show(heavier, 2, 0.0)
    assert scene.marks.points is None and scene.cones.batched_colors is None
    longer = build_frames(analysis(resolve_scenario({"gait": {"d": 0.25}})))
    scene.show(longer, 3, 0.0)
    assert scene.marks.points is not None and not np.array_equal(scene.marks.points, first)


def test_pose_interpolates_and_clamps(paper):
    fr = build_frames(paper)
    i = 100
    mid = 0.5 * (fr.t[i] + fr.t[i + 1])
    p = fr.at(mid)
    np.testing.assert_allclose(p.points, 0.5 * (fr.points[i] + fr.points[i + 1]), atol=1e-12)
    lo, hi = fr.span
    assert fr.at(-10).t == fr.t[0] and fr.at(1e3).t == pytest.approx(hi, abs=1e-12)
    assert fr.at(hi).stage == 3 and fr.at(hi).step == 2


def test_a_pose_from_its_own_samples_is_the_full_frames_pose(paper):
    """The scene's first pose and the drawn marks form only the samples they read
    (``Samples.points``); they agree with the same read from every sample's points, in every
    stage and on a mirrored step."""
    fr = build_frames(paper)
    lo, hi = fr.span
    times = np.linspace(lo, hi, 97)
    lazy = [fr.at(t) for t in times]
    assert "points" not in fr.__dict__  # nothing formed every sample's points yet
    assert {p.stage for p in lazy} == {1, 2, 3} and {p.step for p in lazy} == {0, 1, 2}
    pts, com = fr.points, fr.com
    full = [fr.at(t) for t in times]
    for a, b in zip(lazy, full, strict=True):
        np.testing.assert_allclose(a.points, b.points, atol=1e-12)
        np.testing.assert_allclose(a.com, b.com, atol=1e-12)
        np.testing.assert_allclose(a.stance_sole, b.stance_sole, atol=1e-12)
    n1 = paper.stage1.motion.t.size
    n12 = n1 + paper.stage2.t.size
    ih, it, itip = fr.index("heel_r"), fr.index("toe_r"), fr.index("tip")
    assert fr.footprints[2][1:] == pytest.approx(
        (pts[n1 - 1, ih, 0], pts[n1 - 1, it, 0]), abs=1e-12
    )
    assert fr.crutch_marks == pytest.approx((pts[0, itip, 0], pts[n12 - 1, itip, 0]), abs=1e-12)
    assert fr.advance == pytest.approx(pts[-1, fr.index("sole_r"), 0], abs=1e-12)
    np.testing.assert_allclose(fr.swing_ankle_path, pts[:n1, fr.index("ankle_r")], atol=1e-12)
    np.testing.assert_allclose(com[:n1], paper.stage1.com, atol=1e-12)


def _distance_to_polyline(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    u = np.einsum("pkd,kd->pk", points[:, None] - a, ab) / np.einsum("kd,kd->k", ab, ab)
    near = a + np.clip(u, 0, 1)[..., None] * ab
    return np.linalg.norm(points[:, None] - near, axis=-1).min(axis=1)


def test_drawn_paths_stay_within_the_tolerance_of_the_computed_ones(paper):
    fr = build_frames(paper)
    # the tip path (the planned path, reduced model) is the curve the tip takes in the frames'
    # stage-2 samples (the full model's positions at the time law's samples)
    moved = fr.points[fr.stage == 2, fr.index("tip")]
    assert len(moved) > 100 and _distance_to_polyline(moved, fr.tip_path).max() < 1e-5
    np.testing.assert_allclose(fr.tip_path[[0, -1]], moved[[0, -1]], atol=1e-9)
    for path in (fr.tip_path, fr.swing_ankle_path):
        drawn = simplify(path)
        assert np.array_equal(drawn[[0, -1]], path[[0, -1]])
        assert len(drawn) < len(path) / 4  # far fewer line instances to draw
        assert _distance_to_polyline(path, drawn).max() <= PATH_TOL * (1 + 1e-9)
    line = np.linspace([0.0, 0.0], [1.0, 2.0], 50)
    assert len(simplify(line)) == 2  # a straight line is its two ends
    zigzag = np.array([[0, 0], [1, 1], [2, 0], [3, 1.0]])
    np.testing.assert_array_equal(simplify(zigzag, tol=0.1), zigzag)  # corners are kept


def test_session_path():
    assert session_from_path("/session/abc-123") == "abc-123"
    assert session_from_path("/session/abc?x=1") == "abc"
    assert session_from_path("/") is None and session_from_path(None) is None
    assert session_from_path("/session/../etc") is None


def test_busy_port_is_an_error_naming_it():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(ViewerPortError, match=str(port)):
            start_viewer("127.0.0.1", port)


def test_viewer_starts_on_the_exact_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    v = start_viewer("127.0.0.1", port)
    try:
        assert v.server.get_port() == port
        # Pairing reads the client's websocket request from viser's private connection map.
        assert isinstance(v.server._websock_server._live_connections, dict)
    finally:
        v.stop()


def test_controls_cover_the_scenario():
    from engine.paths import known_paths, split_path

    fields = {".".join(split_path(p).keys) for p in known_paths()}  # nested fields dotted
    assert control_paths() == fields
    paths = [c["path"] for g in GROUPS for c in g["controls"]]
    assert [p for p in paths if p.startswith("body.motor_masses.")] == [
        f"body.motor_masses.{i}" for i in range(len(Scenario().body.motor_masses))
    ]
    assert [p for p in paths if p.startswith("body.com_fractions.")] == [
        f"body.com_fractions.{i}" for i in range(len(Scenario().body.com_fractions))
    ]
    for g in GROUPS:
        for c in g["controls"]:
            if c["kind"] in ("number", "int"):
                assert c["unit"] and c["min"] < c["max"]


def update_scenario(sid: str, data: dict, seq: int) -> tuple[bytes, dict] | None:
    """What the endpoint does: prepare, answer, then show."""
    out = prepare_scenario(sid, data, seq)
    if out is None:
        return None
    body, timing, show = out
    show()
    return body, timing


def test_update_scenario_latest_wins_and_errors():
    sid = "test-latest"
    try:
        body, timing = update_scenario(sid, {}, seq=1)
        assert timing["rev"] == 1 and body.startswith(b"{")
        s = SESSIONS.get(sid)
        s.latest_seq = 5  # a newer request arrived meanwhile
        assert update_scenario(sid, {"gait": {"d": 0.25}}, seq=3) is None
        assert s.rev == 1
        with pytest.raises(ParameterError) as exc:
            update_scenario(sid, {"gait": {"d": -1}}, seq=6)
        assert exc.value.field == "gait.d"
        assert s.rev == 1 and s.frames is not None  # the last good result stays
    finally:
        SESSIONS.drop(sid)


@pytest.fixture(scope="module")
def client():
    app = FastAPI()
    app.include_router(ui.router)
    return TestClient(app)


def test_page_endpoints(client):
    assert "ExoCrutch" in client.get("/").text
    assert client.get("/assets/app.js").status_code == 200
    assert client.get("/assets/nope.js").status_code == 404
    js = client.get("/vendor/plotly.min.js")
    assert js.status_code == 200 and len(js.content) > 1_000_000
    cfg = client.get("/api/v1/ui/config").json()
    assert {"controls", "defaults", "presets", "viser", "max_points"} <= set(cfg)
    assert set(cfg["presets"]) >= {"paper", "heavier-patient", "tight-bounds"}


def test_ui_scenario_endpoint(client):
    sid = "test-endpoint"
    try:
        r = client.post(f"/api/v1/ui/session/{sid}/scenario", json={"scenario": {}, "seq": 1})
        assert r.status_code == 200
        assert "Server-Timing" in r.headers
        body = r.json()
        assert body["seq"] == 1 and body["rev"] == 1 and "panels" in body
        r = client.post(
            f"/api/v1/ui/session/{sid}/scenario",
            json={"scenario": {"friction": {"mu_foot": 0}}, "seq": 2},
        )
        assert r.status_code == 422
        d = r.json()["detail"][0]
        assert d["loc"] == ["body", "friction", "mu_foot"] and "must lie in" in d["msg"]
        assert client.get(f"/api/v1/ui/session/{sid}").json()["rev"] == 1
        assert client.post(f"/api/v1/ui/session/{sid}/close").status_code == 204
        assert client.get(f"/api/v1/ui/session/{sid}").status_code == 404
    finally:
        SESSIONS.drop(sid)


class _FakeScene:
    def __init__(self) -> None:
        self.shown: list[int] = []

    def show(self, frames, rev, t) -> None:
        self.shown.append(rev)

    def set_time(self, t) -> None:
        pass


def test_pairing_survives_a_dropped_page_socket():
    sid, scene = "test-repair", _FakeScene()
    try:
        SESSIONS.attach(sid, 41, scene)
        update_scenario(sid, {}, seq=1)
        assert scene.shown == [1]
        SESSIONS.drop_if_orphan(sid)  # the page's socket closed for longer than the grace
        assert SESSIONS.get(sid, create=False) is None
        s = SESSIONS.get(sid)  # the page reconnects with the same id
        assert s.scene is scene and s.client_id == 41
        SESSIONS.detach(sid, 41)  # the viser client goes away
        assert SESSIONS.get(sid, create=False).scene is None
    finally:
        SESSIONS.detach(sid, 41)
        SESSIONS.drop(sid)


#: Controls the engine accepts only at their lower end: none since a damped lumbar spring and
#: spring or actuated ankles are analysed (MODEL.md N-J8, N-J10).
NOT_ANALYSED: set[str] = set()


def _kind_of(field: str) -> str:
    """The joint kind that has ``field`` (MODEL.md N-J2, N-J3)."""
    return "actuated" if field == "torque_max" else "spring"


def test_controls_show_the_engines_range_and_sliders_stay_inside_it():
    from app.schemas.scenario import FIELD_DOCS, field_docs
    from app.views.controls import controls
    from engine.paths import set_path, split_path

    for g in controls():
        for c in g["controls"]:
            if c["kind"] not in ("number", "int"):
                continue
            assert c["valid"] and c["doc"], c["path"]
            path = split_path(c["path"])
            if len(path.keys) > 2:  # a nested group's field (drives.tau5.peak)
                doc = field_docs()[".".join(path.keys)]
                lo, hi = c["min"] / c["scale"], c["max"] / c["scale"]
                name = ".".join(path.keys)
                # the engine takes both slider ends, under the kind the field belongs to
                motors = {  # the joint whose motor the drive is (N-DR8, N-DR9)
                    "tau4": {"lumbar": {"kind": "actuated", "torque_max": 100.0}},
                    "tau1l": {"ankles": {"kind": "actuated", "torque_max": 30.0}},
                }
                context = {
                    "drives": {
                        "drives": {"preset": "custom"},
                        "joints": motors.get(path.keys[1], {}),
                    },
                    "joints": {"joints": {path.keys[1]: {"kind": _kind_of(path.keys[2])}}},
                }[path.group]
                for v in (lo, hi) if name not in NOT_ANALYSED else (lo,):
                    scenario_from_dict(set_path(context, path, v))
                continue
            group, name, *element = c["path"].split(".")
            doc = FIELD_DOCS[group][name]
            lo, hi = c["min"] / c["scale"], c["max"] / c["scale"]
            if path.index is not None:  # a list element: the engine takes both slider ends
                group, name = path.keys
                for v in (lo, hi):
                    d = scenario_to_dict(Scenario())
                    d[group][name][path.index] = v
                    scenario_from_dict(d)
                continue
            if doc.range is not None and doc.lo is None:  # a worded range (angles in π)
                continue
            if doc.lo is not None:
                assert lo > doc.lo if doc.lo_open else lo >= doc.lo, c["path"]
            if doc.hi is not None:
                assert hi <= doc.hi, c["path"]


def test_a_late_show_of_an_older_revision_is_skipped():
    """The endpoint shows the scene after answering; if a newer request was prepared in
    between, the older show() does nothing and the scene gets only the newer revision."""
    sid, scene = "test-late-show", _FakeScene()
    try:
        SESSIONS.attach(sid, 43, scene)
        *_, show1 = prepare_scenario(sid, {}, seq=1)
        *_, show2 = prepare_scenario(sid, {"gait": {"d": 0.25}}, seq=2)
        show1()
        assert scene.shown == []
        show2()
        assert scene.shown == [2]
    finally:
        SESSIONS.detach(sid, 43)
        SESSIONS.drop(sid)


def test_the_answer_comes_before_the_frames_and_a_scene_paired_between_gets_the_old_ones():
    """``prepare_scenario`` answers without building the playback frames; ``show()`` builds
    them. A viser client that pairs in between is shown the frames the session has, under
    their own revision, and then the new ones."""
    sid, other, scene = "test-frames-later", "test-frames-later-2", _FakeScene()
    try:
        update_scenario(sid, {}, seq=1)
        s = SESSIONS.get(sid)
        first = s.frames
        assert first is not None and s.frames_rev == 1
        body, timing, show = prepare_scenario(sid, {"gait": {"d": 0.25}}, seq=2)
        assert timing["rev"] == 2 and "frames_ms" not in timing
        assert s.frames is first and s.frames_rev == 1
        SESSIONS.attach(sid, 44, scene)
        assert scene.shown == [1]
        show()
        assert scene.shown == [1, 2] and s.frames_rev == 2 and s.frames is not first
        assert s.frames.step == pytest.approx(0.25)
        # A session with no frames yet shows nothing on pairing.
        prepare_scenario(other, {}, seq=1)
        SESSIONS.attach(other, 45, fresh := _FakeScene())
        assert fresh.shown == []
    finally:
        SESSIONS.detach(sid, 44)
        SESSIONS.detach(other, 45)
        SESSIONS.drop(sid)
        SESSIONS.drop(other)


def test_scenario_requests_over_the_page_socket_answer_like_the_post():
    """The page's socket takes scenario requests: the answer carries the POST's status and
    JSON body (payload or error details), and the scene follows."""
    sid, other = "test-socket", "test-socket-post"
    app = create_app(Settings(max_body_bytes=20_000))
    try:
        with (
            TestClient(app) as client,
            client.websocket_connect(f"/api/v1/ui/session/{sid}/ws") as ws,
        ):
            assert ws.receive_json()["type"] == "viewer"
            scenario = {"body": {"M4": 6.0}}
            ws.send_json({"type": "scenario", "scenario": scenario, "seq": 1, "max_points": 120})
            m = ws.receive_json()
            assert m["type"] == "answer" and m["seq"] == 1 and m["status"] == 200
            post = client.post(
                f"/api/v1/ui/session/{other}/scenario?max_points=120",
                json={"scenario": scenario, "seq": 1},
            ).json()
            assert m["body"]["panels"] == post["panels"] and m["body"]["rev"] == 1
            news = ws.receive_json()  # the scene follows (no viser client paired here)
            assert news["type"] == "scene" and news["rev"] == 1 and news["paired"] is False
            bad = {"friction": {"mu_foot": 0}}
            ws.send_json({"type": "scenario", "scenario": bad, "seq": 2})
            err = ws.receive_json()
            want = client.post(
                f"/api/v1/ui/session/{other}/scenario", json={"scenario": bad, "seq": 2}
            )
            assert err["status"] == want.status_code == 422 and err["body"] == want.json()
            ws.send_json({"type": "scenario", "scenario": {}, "seq": "3"})
            assert ws.receive_json()["body"]["detail"][0]["loc"] == ["body", "seq"]
            ws.send_json({"type": "scenario", "scenario": {}, "seq": 4, "max_points": 5})
            assert ws.receive_json()["body"]["detail"][0]["loc"] == ["max_points"]
            assert client.get(f"/api/v1/ui/session/{sid}").json()["rev"] == 1  # kept
            ws.send_text("x" * 20_001)  # over the body limit: the socket is closed
            with pytest.raises(WebSocketDisconnect) as closed:
                ws.receive_json()
            assert closed.value.code == 1009
    finally:
        SESSIONS.drop(sid)
        SESSIONS.drop(other)


def test_the_page_socket_sends_the_parts_asked_for_and_the_others_on_request():
    """A scenario request naming ``parts`` is answered with those panels only (and the
    verdicts, tables and summary); a ``parts`` request brings the others, each the same as
    in the whole payload of a POST; a part of a revision no longer shown is a 409, an unknown
    part a 422 naming it."""
    sid, other = "test-parts", "test-parts-post"
    scenario = {"body": {"M4": 6.5}, "drives": {"preset": "mina-v2"}}
    try:
        with (
            TestClient(create_app(Settings())) as client,
            client.websocket_connect(f"/api/v1/ui/session/{sid}/ws") as ws,
        ):
            assert ws.receive_json()["type"] == "viewer"
            whole = client.post(
                f"/api/v1/ui/session/{other}/scenario?max_points=120",
                json={"scenario": scenario, "seq": 1},
            ).json()
            assert set(whole["panels"]) == set(whole["digests"]) == set(PANELS)
            assert whole["torque_speed"]
            msg = {"type": "scenario", "scenario": scenario, "seq": 1, "max_points": 120}
            ws.send_json({**msg, "parts": ["fig7"]})
            m = ws.receive_json()
            assert m["status"] == 200 and m["body"]["rev"] == 1
            body = m["body"]
            assert set(body["panels"]) == set(body["digests"]) == {"fig7"}
            assert "torque_speed" not in body
            assert body["panels"]["fig7"] == whole["panels"]["fig7"]
            assert body["digests"]["fig7"] == whole["digests"]["fig7"]
            for key in ("verdicts", "paper", "timeline", "summary", "sizing"):
                assert body[key] == whole[key], key
            assert ws.receive_json()["type"] == "scene"
            asked = ["feet", "torque_speed.tau5", "torque_speed.f6", "torque_speed.tau4"]
            ws.send_json({"type": "parts", "rev": 1, "parts": asked})
            got = ws.receive_json()
            assert got["type"] == "parts" and got["rev"] == 1 and got["status"] == 200
            assert got["parts"] == asked
            assert set(got["body"]["panels"]) == {"feet"}
            assert got["body"]["panels"]["feet"] == whole["panels"]["feet"]
            assert got["body"]["digests"]["feet"] == whole["digests"]["feet"]
            planes = got["body"]["torque_speed"]  # no tau4 under the paper's passive lumbar
            assert planes == {a: whole["torque_speed"][a] for a in ("tau5", "f6")}
            ws.send_json({"type": "parts", "rev": 1, "parts": ["fig99"]})
            bad = ws.receive_json()
            assert bad["status"] == 422 and "fig99" in bad["body"]["detail"][0]["msg"]
            ws.send_json({**msg, "seq": 2, "scenario": {"body": {"M4": 6.6}}, "parts": []})
            assert ws.receive_json()["body"]["panels"] == {}
            assert ws.receive_json()["type"] == "scene"
            ws.send_json({"type": "parts", "rev": 1, "parts": ["feet"]})  # rev 2 is shown
            assert ws.receive_json()["status"] == 409
            ws.send_json({**msg, "seq": 3, "parts": "fig7"})
            err = ws.receive_json()["body"]["detail"][0]
            assert err["loc"] == ["body", "parts"]
    finally:
        SESSIONS.drop(sid)
        SESSIONS.drop(other)


def test_a_scene_out_of_view_follows_when_the_page_asks():
    """A scenario request with ``"scene": false`` leaves the scene as it is: no frames, no
    scene news; ``{"type": "scene"}`` then shows the revision last prepared (once: asked again,
    nothing more is sent), and the frames are those of that revision's scenario."""
    sid = "test-scene-lazy"
    try:
        with (
            TestClient(create_app(Settings())) as client,
            client.websocket_connect(f"/api/v1/ui/session/{sid}/ws") as ws,
        ):
            assert ws.receive_json()["type"] == "viewer"
            msg = {"type": "scenario", "seq": 1, "max_points": 120, "parts": [], "scene": False}
            ws.send_json({**msg, "scenario": {"body": {"M4": 6.2}}})
            assert ws.receive_json()["type"] == "answer"
            ws.send_json({**msg, "seq": 2, "scenario": {"body": {"M4": 6.3}}})
            second = ws.receive_json()  # the next message: no scene news came in between
            assert second["type"] == "answer" and second["body"]["rev"] == 2
            assert SESSIONS.get(sid, create=False).frames is None
            ws.send_json({"type": "scene"})
            news = ws.receive_json()
            assert news["type"] == "scene" and news["rev"] == 2
            frames = SESSIONS.get(sid, create=False).frames
            want = build_frames(analysis(resolve_scenario({"body": {"M4": 6.3}})))
            np.testing.assert_allclose(frames.t, want.t, atol=1e-12)
            ws.send_json({"type": "scene"})  # shown already: nothing is sent
            ws.send_json({**msg, "seq": 3, "scenario": {"body": {"M4": 6.4}}, "scene": True})
            third = ws.receive_json()
            assert third["type"] == "answer" and third["body"]["rev"] == 3
            news = ws.receive_json()  # the scene follows again
            assert news["type"] == "scene" and news["rev"] == 3
    finally:
        SESSIONS.drop(sid)


def test_the_page_socket_analyses_only_the_parts_its_answer_reads():
    """A scenario request whose parts read no optional analysis part is analysed without them
    (``analysis_parts``: no eq. (29) simulation, no conflict); a panel asked for later that
    reads them is built from the analysis with every part, the same as a POST's (issue 33)."""
    from app.services import CACHE, canonical_key
    from app.views.page import PAGE_PARTS
    from engine.results import ALL_PARTS

    sid, other = "test-lean", "test-lean-post"
    scenario = {"body": {"M4": 6.37}}
    sc = scenario_from_dict(scenario)
    try:
        with (
            TestClient(create_app(Settings())) as client,
            client.websocket_connect(f"/api/v1/ui/session/{sid}/ws") as ws,
        ):
            assert ws.receive_json()["type"] == "viewer"
            msg = {"type": "scenario", "scenario": scenario, "seq": 1, "max_points": 120}
            ws.send_json({**msg, "parts": ["fig7", "torque_speed.tau5"]})
            body = ws.receive_json()["body"]
            assert set(body["panels"]) == {"fig7"}
            assert CACHE.lookup(sc, parts=PAGE_PARTS).parts == PAGE_PARTS
            assert CACHE.lookup(sc) is None  # the full result is not there yet
            assert ws.receive_json()["type"] == "scene"
            asked = ["fig11", "phase", "feet"]
            ws.send_json({"type": "parts", "rev": 1, "parts": asked})
            got = ws.receive_json()["body"]
            assert CACHE.lookup(sc).parts == ALL_PARTS
            whole = client.post(
                f"/api/v1/ui/session/{other}/scenario?max_points=120",
                json={"scenario": scenario, "seq": 1},
            ).json()
            for name in asked:
                assert got["panels"][name] == whole["panels"][name], name
                assert got["digests"][name] == whole["digests"][name], name
            assert body["panels"]["fig7"] == whole["panels"]["fig7"]
            for key in ("verdicts", "paper", "timeline", "sizing"):
                assert body[key] == whole[key], key
            same = set(body["summary"]) - {"timing_ms"}
            assert same == set(whole["summary"]) - {"timing_ms"}
            assert {k: body["summary"][k] for k in same} == {k: whole["summary"][k] for k in same}
            assert canonical_key(sc) == CACHE.lookup(sc).key
    finally:
        SESSIONS.drop(sid)
        SESSIONS.drop(other)


def _agreed_extensions(live) -> str | None:
    from websockets.sync.client import connect

    url = f"ws://127.0.0.1:{live.port}/api/v1/ui/session/test-deflate/ws"
    with connect(url, compression="deflate") as ws:  # the client offers permessage-deflate
        assert "type" in ws.recv(timeout=10)
        return ws.response.headers.get("Sec-WebSocket-Extensions")


def test_websocket_compression_is_agreed_when_offered():
    """The server (Hypercorn, app.server) agrees to permessage-deflate when the client offers
    it: ~4 ms of CPU per page answer on loopback, a 110 kB answer sent smaller off it."""
    from app.live import start_live

    live = start_live("127.0.0.1")
    try:
        agreed = _agreed_extensions(live)
    finally:
        live.stop()
    assert (agreed or "").startswith("permessage-deflate"), agreed
