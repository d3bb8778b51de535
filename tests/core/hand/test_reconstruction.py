"""The hand stage end to end: angles, degraded and bad input."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.angles import fingertip_distances, joint_angles
from handle_app.core.hand.pose import HandPose
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, Motion, motion_frames
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()
THRESHOLDS = glove_color_thresholds()


@pytest.fixture(scope="module")
def frames():
    return {m: motion_frames(m, 25, seed=9) for m in sorted(HAND_MOTIONS)}


@pytest.fixture
def reconstructor() -> HandReconstructor:
    return HandReconstructor(DIMS, THRESHOLDS)


def test_hinge_flexion_within_2_degrees(frames) -> None:
    rng = np.random.default_rng(41)
    errors: dict[str, list[float]] = {}
    for content in frames.values():
        reconstructor = HandReconstructor(DIMS, THRESHOLDS)
        for frame in content:
            points, _, _ = glove_points(frame.pose, DIMS, rng)
            angles = joint_angles(reconstructor.reconstruct(points, frame=frame.index))
            truth = {d.label: float(np.degrees(v)) for d, v in frame.pose.as_dict().items()}
            for label, value in angles.items():
                errors.setdefault(label, []).append(value - truth[label])
    hinges = [f"{f.value}.{j}.flexion" for f in FINGERS[1:] for j in ("pip", "dip")] + ["thumb.ip.flexion"]
    for label in hinges:
        assert np.median(np.abs(errors[label])) <= 2.0, label
    for label in [f"{f.value}.mcp.{k}" for f in FINGERS for k in ("flexion", "abduction")]:
        assert np.median(np.abs(errors[label])) <= 2.0, label
    assert "thumb.cmc.flexion" not in errors


def test_wrist_angles_relative_to_a_neutral_pose(frames, reconstructor) -> None:
    rng = np.random.default_rng(42)
    rest = frames[Motion.WRIST][0].pose.rest(
        wrist_position=frames[Motion.WRIST][0].pose.wrist_position,
        forearm2ref=frames[Motion.WRIST][0].pose.forearm2ref,
    )
    neutral = joint_angles(reconstructor.reconstruct(glove_points(rest, DIMS, rng, sigma=0.0)[0], frame=0))
    errors = []
    for frame in frames[Motion.WRIST]:
        points, _, _ = glove_points(frame.pose, DIMS, rng)
        angles = joint_angles(reconstructor.reconstruct(points, frame=frame.index), neutral=neutral)
        for label in ("wrist.ru.flexion", "wrist.ru.abduction"):
            d = next(d for d in frame.pose.as_dict() if d.label == label)
            errors.append(angles[label] - np.degrees(frame.pose.as_dict()[d]))
    assert np.median(np.abs(errors)) <= 3.0


def test_fingertip_distances_match_the_skeleton(frames, reconstructor) -> None:
    rng = np.random.default_rng(43)
    for frame in frames[Motion.TIP_TO_TIP]:
        points, _, skeleton = glove_points(frame.pose, DIMS, rng)
        distances = fingertip_distances(reconstructor.reconstruct(points, frame=frame.index))
        assert len(distances) == 4
        for finger in FINGERS[1:]:
            truth = np.linalg.norm(
                skeleton.centres[(finger, "tip")] - skeleton.centres[(Finger.THUMB, "tip")]
            )
            assert abs(distances[f"thumb.tip-{finger.value}.tip"] - truth) < 3.0


def test_missing_finger_gives_an_empty_chain_and_a_degraded_model(frames, reconstructor) -> None:
    rng = np.random.default_rng(44)
    drop = [("little", j) for j in Finger.LITTLE.marker_joints]
    points, _, _ = glove_points(frames[Motion.TIP_TO_TIP][5].pose, DIMS, rng, drop=drop)
    config = reconstructor.reconstruct(points, frame=5, timestamp=12.5)
    assert not config.model_complete
    assert config.chains[Finger.LITTLE] == []
    assert len(config.chains[Finger.INDEX]) == 5 and len(config.chains[Finger.THUMB]) == 6
    assert any("little" in p.message for p in config.problems)
    assert (config.frame, config.timestamp) == (5, 12.5)
    assert "thumb.tip-little.tip" not in fingertip_distances(config)


def test_missing_middle_finger_still_gives_a_wrist_frame(frames, reconstructor) -> None:
    rng = np.random.default_rng(45)
    drop = [("middle", j) for j in Finger.MIDDLE.marker_joints]
    points, _, _ = glove_points(frames[Motion.FIST][3].pose, DIMS, rng, drop=drop)
    config = reconstructor.reconstruct(points, frame=3)
    assert len(config.wrist_chain) == 1
    assert len(config.chains[Finger.RING]) == 5
    assert any("middle MCP" in p.message for p in config.problems)


def test_empty_input(reconstructor) -> None:
    config = reconstructor.reconstruct([], frame=0)
    assert not config.model_complete
    assert config.base_frame is None and config.markers == [] and config.unassigned == []
    assert config.chains == {f: [] for f in FINGERS}
    assert config.problems and "base frame" in config.problems[0].message
    assert joint_angles(config) == {} and fingertip_distances(config) == {}


def test_fewer_than_three_wrist_points_fails_the_frame_keeping_the_points(frames, reconstructor) -> None:
    rng = np.random.default_rng(46)
    points, _, _ = glove_points(frames[Motion.FIST][0].pose, DIMS, rng, drop=[("wrist", "w2")])
    config = reconstructor.reconstruct(points, frame=0)
    assert not config.model_complete and config.base_frame is None
    assert config.markers == []
    assert len(config.unassigned) == len(points)
    assert "2 wrist marker" in config.problems[-1].message


def test_non_finite_and_unknown_colour_points_are_reported_not_fatal(frames, reconstructor) -> None:
    rng = np.random.default_rng(47)
    points, _, _ = glove_points(frames[Motion.FINGER_FLEX][2].pose, DIMS, rng)
    bad = [
        MarkerPoint(np.array([np.nan, 0.0, 500.0]), "blue", MarkerKind.FINGER, frozenset({1})),
        MarkerPoint(np.array([0.0, 0.0, 500.0]), "purple", MarkerKind.FINGER, frozenset({1})),
    ]
    config = reconstructor.reconstruct(points + bad, frame=2)
    assert config.model_complete
    assert len(config.unassigned) == 1
    messages = " ".join(p.message for p in config.problems)
    assert "finite" in messages and "purple" in messages


def test_incomplete_dimensions_are_refused() -> None:
    dims = copy.deepcopy(DIMS)
    del dims.fingers[Finger.RING].joints["pip"]
    with pytest.raises(ProcessingError, match="ring joint 'pip'"):
        HandReconstructor(dims, THRESHOLDS)
    thresholds = copy.deepcopy(THRESHOLDS)
    thresholds.colors[0].finger = None
    with pytest.raises(ProcessingError, match="color_thresholds"):
        HandReconstructor(DIMS, thresholds)


def test_tracker_learns_only_from_complete_fingers(frames, reconstructor) -> None:
    rng = np.random.default_rng(48)
    drop = [("ring", "tip")]
    for frame in frames[Motion.FINGER_FLEX][:8]:
        points, _, _ = glove_points(frame.pose, DIMS, rng, drop=drop)
        reconstructor.reconstruct(points, frame=frame.index)
    assert reconstructor.tracker.samples(Finger.RING, "proximal") == 0
    assert reconstructor.tracker.samples(Finger.INDEX, "proximal") == 8
    np.testing.assert_allclose(
        reconstructor.tracker.lengths(Finger.INDEX),
        [DIMS.bone_length(Finger.INDEX, b) for b in Finger.INDEX.bones],
        atol=1.0,
    )


def test_a_nearly_straight_thumb_still_has_its_angles(reconstructor) -> None:
    """The rest pose bends the thumb 10 (MCP) and 5 (IP) degrees: too little for the plane
    of its joints to give the flexion axis, so the hand stage's prior axis stands in."""
    pose = HandPose.rest()
    points, _, _ = glove_points(pose, DIMS, np.random.default_rng(5))
    angles = joint_angles(reconstructor.reconstruct(points, frame=0))
    truth = {d.label: float(np.degrees(v)) for d, v in pose.as_dict().items()}
    for label in ("thumb.mcp.flexion", "thumb.ip.flexion", "thumb.mcp.abduction"):
        assert abs(angles[label] - truth[label]) <= 2.0, label


def test_the_state_carries_the_session_from_one_reconstructor_to_the_next(frames) -> None:
    rng = np.random.default_rng(44)
    content = frames[Motion.FINGER_FLEX]
    point_sets = [glove_points(f.pose, DIMS, rng, drop=[("index", "pip")])[0] for f in content]
    one = HandReconstructor(DIMS, THRESHOLDS)
    whole = [one.reconstruct(points, frame=k) for k, points in enumerate(point_sets)]
    first = HandReconstructor(DIMS, THRESHOLDS)
    halves = [first.reconstruct(points, frame=k) for k, points in enumerate(point_sets[:12])]
    second = HandReconstructor(DIMS, THRESHOLDS, state=first.state)
    halves += [second.reconstruct(points, frame=k + 12) for k, points in enumerate(point_sets[12:])]
    assert halves == whole
    assert len(first.state.fixture.samples) == len(point_sets)  # the learned triangle's samples
