"""The synthetic rig's motions: limits, smoothness, views, determinism, ground truth."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.errors import SynthError
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import GLOVE_COLORS, glove_marker_positions
from handle_app.core.synth.motions import (
    COLOR_ROI,
    HAND_MOTIONS,
    PLATE_ORIENTATIONS,
    FrameContent,
    Motion,
    motion_frames,
    nominal_frames,
)
from handle_app.core.synth.rig import IMAGE_SIZE, thesis_rig
from handle_app.core.synth.scene import Scene
from handle_app.core.synth.skeleton import hand_skeleton

DIMS = HandDimensions.thesis()
RIG = thesis_rig()
HAND = sorted(HAND_MOTIONS, key=lambda m: m.value)


@pytest.fixture(scope="module")
def nominal() -> dict[Motion, list[FrameContent]]:
    return {m: motion_frames(m, nominal_frames(m)) for m in HAND}


def test_bad_motion_name_and_arguments_raise_synth_error():
    with pytest.raises(SynthError, match=r"no motion 'juggling'.*tip-to-tip"):
        motion_frames("juggling", 10)
    with pytest.raises(SynthError, match="at least one frame"):
        motion_frames(Motion.FIST, 0)
    with pytest.raises(SynthError, match="fps"):
        motion_frames("fist", 5, fps=0.0)
    assert Motion.parse("color-plates") is Motion.COLOR_PLATES


@pytest.mark.parametrize("motion", HAND)
def test_hand_motions_stay_within_joint_limits(nominal, motion: Motion):
    for frame in nominal[motion]:
        assert frame.pose is not None
        assert frame.pose.violations() == [], frame.index
        assert frame.pose.flexion(Finger.THUMB, "mcp") > 0.0  # thesis 4.2.1 constraint 2


@pytest.mark.parametrize("motion", HAND)
@pytest.mark.parametrize("n_frames", [None, 40, 3000])
def test_hand_trajectories_are_smooth_at_60_fps(motion: Motion, n_frames: int | None):
    frames = motion_frames(motion, n_frames or nominal_frames(motion))
    angles = np.array([f.pose.angles for f in frames if f.pose is not None])
    positions = np.array([f.pose.wrist_position for f in frames if f.pose is not None])
    rotations = np.array([f.pose.forearm2ref for f in frames if f.pose is not None])
    assert np.abs(np.diff(angles, axis=0)).max() < 0.1  # rad per frame (6 rad/s)
    assert np.linalg.norm(np.diff(positions, axis=0), axis=1).max() < 6.0  # mm per frame
    turn = np.einsum("kij,kij->k", rotations[1:], rotations[:-1])  # trace(R_k^T R_k+1)
    assert np.degrees(np.arccos(np.clip((turn - 1) / 2, -1, 1))).max() < 1.0
    # accelerations stay bounded too: no jumps in velocity
    assert np.abs(np.diff(angles, n=2, axis=0)).max() < 0.01


@pytest.mark.parametrize("motion", HAND)
def test_hand_stays_in_all_three_views(nominal, motion: Motion):
    width, height = IMAGE_SIZE
    for frame in nominal[motion][::10]:
        assert frame.pose is not None
        skeleton = hand_skeleton(frame.pose, DIMS)
        points = np.array(list(glove_marker_positions(skeleton, DIMS).values()))
        assert np.all(points[:, 2] > 450.0) and np.all(points[:, 2] < 850.0)
        assert np.all(np.abs(points[:, 0]) < 150.0)
        for camera in RIG.cameras:
            uv = camera.project(points)
            assert np.all(uv > 10.0), (camera.number, frame.index)
            assert np.all(uv[:, 0] < width - 10) and np.all(uv[:, 1] < height - 10)


@pytest.mark.parametrize("motion", list(Motion))
def test_motions_are_deterministic_for_a_seed(motion: Motion):
    a = motion_frames(motion, 12, seed=3)
    b = motion_frames(motion, 12, seed=3)
    c = motion_frames(motion, 12, seed=4)

    def signature(frames: list[FrameContent]) -> np.ndarray:
        values = []
        for f in frames:
            if f.pose is not None:
                values.append(f.pose.vector())
                values.append(f.pose.forearm2ref.ravel())
            scene = f.scene(DIMS) if f.pose is None else Scene()
            values += [s.centre for s in scene.spheres] + [q.quad2ref.ravel() for q in scene.quads]
        return np.concatenate(values)

    assert np.array_equal(signature(a), signature(b))
    assert not np.array_equal(signature(a), signature(c))
    assert [f.index for f in a] == list(range(12))
    assert a[1].time == pytest.approx(1 / 60)


def test_back_of_the_hand_faces_the_cameras_fingers_up(nominal):
    for frame in nominal[Motion.WRIST][::20]:
        assert frame.pose is not None
        skeleton = hand_skeleton(frame.pose, DIMS)
        assert skeleton.palm2ref[2, 2] < -0.5  # dorsal towards -Z, the cameras
        assert skeleton.base2ref[1, 0] < -0.8  # forearm X (to the fingers) up


def tip_distance(frame: FrameContent) -> float:
    assert frame.pose is not None
    skeleton = hand_skeleton(frame.pose, DIMS)
    return float(
        np.linalg.norm(skeleton.centres[(Finger.THUMB, "tip")] - skeleton.centres[(Finger.INDEX, "tip")])
    )


def test_tip_to_tip_closes_seven_times(nominal):
    d = np.array([tip_distance(f) for f in nominal[Motion.TIP_TO_TIP]])
    closed = d < 16.0
    closings = np.count_nonzero(closed[1:] & ~closed[:-1])
    assert closings == 7
    assert d.max() > 45.0
    # the fingertip spheres (table 4.8) never pass through each other
    assert d.min() > (DIMS.joint_diameter(Finger.THUMB, "tip") + DIMS.joint_diameter(Finger.INDEX, "tip")) / 2


def test_object_rotation_holds_a_black_object_the_tips_never_enter(nominal):
    frames = nominal[Motion.OBJECT_ROTATION]
    ball = frames[0].objects[0]
    assert all(f.objects[0] is ball for f in frames)
    assert np.all(ball.albedo < 0.05) and ball.marker is None and ball.radius > 10.0
    touching = 0
    for frame in frames[::3]:
        assert frame.pose is not None
        skeleton = hand_skeleton(frame.pose, DIMS)
        gaps = [
            np.linalg.norm(skeleton.centres[(f, "tip")] - ball.centre)
            - DIMS.joint_diameter(f, "tip") / 2
            - ball.radius
            for f in (Finger.THUMB, Finger.INDEX)
        ]
        assert min(gaps) > 0.0
        touching += max(gaps) < 3.0
    assert touching > 20


def test_fist_curls_every_fingertip_to_the_palm(nominal):
    frames = nominal[Motion.FIST]
    curl = []
    for frame in frames:
        assert frame.pose is not None
        skeleton = hand_skeleton(frame.pose, DIMS)
        ru = skeleton.wrist_centre
        curl.append(max(np.linalg.norm(skeleton.centres[(f, "tip")] - ru) for f in FINGERS[1:]))
    assert min(curl) < 110.0
    assert max(curl) > 180.0


def test_finger_flex_moves_each_finger_in_turn(nominal):
    frames = nominal[Motion.FINGER_FLEX]
    order: list[Finger] = []
    for frame in frames:
        assert frame.pose is not None
        flexed = [f for f in FINGERS if frame.pose.flexion(f, f.joints[-1]) > np.radians(30)]
        if flexed and (not order or order[-1] != flexed[0]):
            order.append(flexed[0])
        assert len(flexed) <= 1
    assert order == list(FINGERS)


def test_rod_is_100_mm_and_travels_400_to_850_mm():
    frames = motion_frames(Motion.ROD, nominal_frames(Motion.ROD))
    depths = []
    for frame in frames:
        assert frame.rod is not None and frame.pose is None
        assert frame.rod.length == pytest.approx(100.0)
        spheres = [o for o in frame.objects if hasattr(o, "centre")]
        assert len(spheres) == 2
        assert all(s.radius == 7.5 and s.color == "yellow" for s in spheres)
        depths.append(frame.rod.centres[:, 2].mean())
    assert min(depths) == pytest.approx(400.0, abs=1.0)
    assert max(depths) == pytest.approx(850.0, abs=1.0)
    step = np.abs(np.diff([f.rod.centres for f in frames if f.rod is not None], axis=0)).max()
    assert step < 6.0
    scene = frames[0].scene()
    assert len(scene.spheres) == 2 and len(scene.capsules) == 2


def test_checkerboard_views_fit_their_pairs():
    frames = motion_frames(Motion.CHECKERBOARD, 12, seed=1)
    width, height = IMAGE_SIZE
    seen = set()
    for frame in frames:
        view = frame.checkerboard
        assert view is not None
        seen.add(view.pairs)
        R = view.board2ref[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
        corners = view.corners_ref()
        assert corners.shape == (54, 3)
        assert np.linalg.norm(corners[1] - corners[0]) == pytest.approx(25.0)
        assert np.linalg.norm(corners[9] - corners[0]) == pytest.approx(25.0)
        for number in view.cameras:
            uv = RIG.camera(number).project(corners)
            assert np.all(uv > 0) and np.all(uv[:, 0] < width) and np.all(uv[:, 1] < height)
        assert len(frame.objects) == 2 and len(frame.scene().quads) == 2
    assert seen == {(1,), (2,), (1, 2)}
    assert frames[0].checkerboard is not None and frames[0].checkerboard.cameras == (1, 2)


def _inside_convex(point: np.ndarray, polygon: np.ndarray) -> bool:
    cross = [
        (b - a)[0] * (point - a)[1] - (b - a)[1] * (point - a)[0]
        for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True)
    ]
    return all(c > 0 for c in cross) or all(c < 0 for c in cross)


def test_color_plates_cover_the_centre_of_every_camera():
    frames = motion_frames(Motion.COLOR_PLATES, nominal_frames(Motion.COLOR_PLATES))
    assert len(frames) == len(GLOVE_COLORS) * PLATE_ORIENTATIONS
    counts: dict[str, set[int]] = {}
    width, height = IMAGE_SIZE
    half = COLOR_ROI / 2
    roi = np.array([[width / 2 + dx, height / 2 + dy] for dx in (-half, half) for dy in (-half, half)])
    for frame in frames:
        plate = frame.color_plate
        assert plate is not None
        counts.setdefault(plate.color, set()).add(plate.orientation)
        quad = plate.quad()
        assert np.array_equal(quad.albedo, GLOVE_COLORS[plate.color].albedo)
        s = plate.size
        outline = np.array([[0, 0, 0], [s, 0, 0], [s, s, 0], [0, s, 0]], float)
        outline = outline @ plate.plate2ref[:3, :3].T + plate.plate2ref[:3, 3]
        for number in plate.cameras:
            polygon = RIG.camera(number).project(outline)
            assert all(_inside_convex(p, polygon) for p in roi), (plate.color, plate.orientation, number)
    assert counts == {name: set(range(PLATE_ORIENTATIONS)) for name in GLOVE_COLORS}


def test_hand_frame_scene_has_the_glove():
    frame = motion_frames(Motion.TIP_TO_TIP, 1)[0]
    scene = frame.scene(DIMS)
    assert len(scene.spheres) == 23 and scene.capsules and scene.boxes
