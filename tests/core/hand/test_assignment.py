"""Marker assignment: labels against synthetic ground truth, drops, spurious points, tracker."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.assignment import assign_finger, choose_labelling, distance_bands
from handle_app.core.hand.bone_lengths import BoneLengthTracker
from handle_app.core.hand.limits import DOF_INDEX, JOINT_DOFS, dof
from handle_app.core.hand.pose import HandPose
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import finger_marker_positions
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, Motion, motion_frames
from handle_app.core.synth.skeleton import hand_skeleton
from helpers.hand_markers import glove_points, true_name

DIMS = HandDimensions.thesis()
THRESHOLDS = glove_color_thresholds()


@pytest.fixture(scope="module")
def poses():
    return {m: [f.pose for f in motion_frames(m, 30, seed=5)] for m in sorted(HAND_MOTIONS)}


@pytest.mark.parametrize("motion", sorted(HAND_MOTIONS))
def test_complete_frames_are_all_labelled_right(poses, motion: Motion) -> None:
    rng = np.random.default_rng(11)
    reconstructor = HandReconstructor(DIMS, THRESHOLDS)
    for index, pose in enumerate(poses[motion]):
        points, names, _ = glove_points(pose, DIMS, rng)
        config = reconstructor.reconstruct(points, frame=index)
        assert config.model_complete, config.problems
        assert len(config.markers) == 23 and not config.unassigned
        for marker in config.markers:
            assert true_name(marker.position, points, names) == (marker.finger, marker.name)


@pytest.mark.parametrize("motion", sorted(HAND_MOTIONS))
def test_dropped_markers_are_never_labelled_and_labels_stay_right(poses, motion: Motion) -> None:
    rng = np.random.default_rng(12)
    reconstructor = HandReconstructor(DIMS, THRESHOLDS)
    finger_names = [(f.value, j) for f in FINGERS for j in f.marker_joints]
    labelled = 0
    for index, pose in enumerate(poses[motion]):
        drop = [finger_names[i] for i in rng.choice(20, size=int(rng.integers(1, 7)), replace=False)]
        points, names, _ = glove_points(pose, DIMS, rng, drop=drop)
        config = reconstructor.reconstruct(points, frame=index)
        assert not config.model_complete
        for marker in config.markers:
            name = (marker.finger, marker.name)
            assert name not in drop
            assert true_name(marker.position, points, names) == name
        labelled += len(config.markers)
        assert len(config.markers) + len(config.unassigned) == len(points)
        # a finger's labels are a prefix of its chain, ending before its first drop,
        # and beyond one dropped marker only a run that reaches the tip
        for finger in FINGERS:
            got = [m.name for m in config.markers if m.finger == finger.value]
            first_drop = min((finger.marker_joints.index(j) for f, j in drop if f == finger.value), default=4)
            prefix = [j for j in got if finger.marker_joints.index(j) < first_drop]
            beyond = [j for j in got if finger.marker_joints.index(j) > first_drop]
            assert tuple(prefix) == finger.marker_joints[: len(prefix)]
            if beyond:
                assert tuple(beyond) == finger.marker_joints[-len(beyond) :]
                assert tuple(beyond) == finger.marker_joints[first_drop + 1 :]
    assert labelled > 0


def test_spurious_points_of_a_colour_stay_unassigned(poses) -> None:
    rng = np.random.default_rng(13)
    reconstructor = HandReconstructor(DIMS, THRESHOLDS)
    for index, pose in enumerate(poses[Motion.TIP_TO_TIP][:15]):
        points, names, skeleton = glove_points(pose, DIMS, rng)
        extra = []
        for finger in (Finger.INDEX, Finger.LITTLE, Finger.THUMB):
            template = next(p for p, n in zip(points, names, strict=True) if n == (finger.value, "tip"))
            far = skeleton.wrist_centre + rng.normal(0.0, 1.0, 3) * 5.0 + np.array([0.0, 0.0, 160.0])
            extra.append(type(template)(far, template.color, template.kind, template.pairs))
        config = reconstructor.reconstruct(points + extra, frame=index)
        for marker in config.markers:
            assert true_name(marker.position, points, names) == (marker.finger, marker.name)
        assert config.model_complete
        assert len(config.unassigned) == len(extra)


def test_near_duplicate_tip_is_left_unlabelled_not_guessed(poses) -> None:
    skeleton = hand_skeleton(poses[Motion.FIST][10], DIMS)
    truth = {k.joint: v for k, v in finger_marker_positions(skeleton, DIMS).items() if k.finger == "index"}
    points = np.array(
        [truth["mcp"], truth["pip"], truth["dip"], truth["tip"], truth["tip"] + [0.4, 0.0, 0.0]]
    )
    bands = distance_bands(Finger.INDEX, BoneLengthTracker.from_dimensions(DIMS).lengths(Finger.INDEX), DIMS)
    result = assign_finger(Finger.INDEX, points, skeleton.wrist_centre, bands)
    assert result.ambiguous
    assert result.indices == (0, 1, 2)
    assert "labellings" in result.reason


def test_no_candidates_and_too_many_candidates() -> None:
    bands = distance_bands(Finger.RING, BoneLengthTracker.from_dimensions(DIMS).lengths(Finger.RING), DIMS)
    empty = assign_finger(Finger.RING, np.empty((0, 3)), np.zeros(3), bands)
    assert empty.indices == () and "no marker" in empty.reason
    crowd = assign_finger(Finger.RING, np.random.default_rng(0).normal(size=(9, 3)), np.zeros(3), bands)
    assert crowd.indices == () and "9 points" in crowd.reason


def test_flexed_marker_distances_lie_in_their_bands(poses) -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS)
    for pose in poses[Motion.FIST] + poses[Motion.FINGER_FLEX]:
        skeleton = hand_skeleton(pose, DIMS)
        markers = finger_marker_positions(skeleton, DIMS)
        for finger in FINGERS:
            chain = [skeleton.wrist_centre] + [markers[k] for k in markers if k.finger == finger.value]
            bands = distance_bands(finger, tracker.lengths(finger), DIMS)
            for k in range(4):
                band = bands[(k - 1, k)]
                d = float(np.linalg.norm(chain[k + 1] - chain[k]))
                # inside the band even without the 5 mm tolerance
                assert band.low + 5.0 - 1.0 <= d <= band.high - 5.0 + 1.0, (finger, k, d, band)


def test_tracker_follows_consistent_lengths_by_running_median() -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS, window=9, min_samples=3)
    anchor = tracker.lengths(Finger.INDEX)
    measured = anchor * 1.05
    tracker.update(Finger.INDEX, measured)
    tracker.update(Finger.INDEX, measured)
    np.testing.assert_array_equal(tracker.lengths(Finger.INDEX), anchor)  # too few samples yet
    tracker.update(Finger.INDEX, measured * 1.01)
    np.testing.assert_allclose(tracker.lengths(Finger.INDEX), measured)  # the median, not the last
    np.testing.assert_array_equal(tracker.lengths(Finger.RING), tracker.lengths(Finger.RING))


def test_tracker_rejects_outliers_and_cannot_drift_out_of_its_window() -> None:
    tracker = BoneLengthTracker.from_dimensions(DIMS, window=5, min_samples=1, max_relative_deviation=0.1)
    anchor = tracker.lengths(Finger.MIDDLE)
    assert tracker.update(Finger.MIDDLE, anchor * 1.5) == 0
    assert tracker.update(Finger.MIDDLE, np.full(4, np.nan)) == 0
    np.testing.assert_array_equal(tracker.lengths(Finger.MIDDLE), anchor)
    # a slow creep upwards saturates at the edge of the window around the anchor
    for step in range(40):
        tracker.update(Finger.MIDDLE, anchor * (1.0 + 0.005 * step))
    assert np.all(tracker.lengths(Finger.MIDDLE) <= anchor * 1.1 + 1e-9)
    assert tracker.rejected > 0


def test_close_labellings_are_decided_by_the_last_frame_set() -> None:
    nodes = [[0.0, 0.0, 0.0], [0.0, 40.0, 0.0], [0.0, 42.0, 20.0], [0.0, 60.0, 25.0]]
    # two hypotheses as good as each other: points 1 and 2 swap the PIP and DIP
    found = [((), 0.0, 0), ((0, 1, 2, 3), 1.0, 4), ((0, 2, 1, 3), 1.2, 4)]
    alone = choose_labelling(Finger.INDEX, found, n_points=4)
    assert alone.ambiguous and alone.indices == (0,)
    last = {0: (0.5, 0.0, 0.0), 1: (0.0, 41.0, 0.5), 2: (0.0, 42.5, 19.0), 3: (0.0, 60.0, 24.0)}
    followed = choose_labelling(Finger.INDEX, found, n_points=4, nodes=nodes, previous=last)
    assert followed.followed and not followed.ambiguous and followed.indices == (0, 1, 2, 3)
    swapped = {0: last[0], 1: last[2], 2: last[1], 3: last[3]}
    assert choose_labelling(Finger.INDEX, found, n_points=4, nodes=nodes, previous=swapped).indices == (
        0,
        2,
        1,
        3,
    )
    # moved too far to tell (between a quarter and a half of the markers' spacing)
    fast = {k: (x + 6.0, y, z) for k, (x, y, z) in last.items()}
    too_fast = choose_labelling(Finger.INDEX, found, n_points=4, nodes=nodes, previous=fast)
    assert too_fast.ambiguous and not too_fast.followed


@pytest.mark.parametrize("missing", ["pip", "dip"])
def test_a_chain_with_a_missing_middle_marker_still_labels_its_tip(poses, missing: str) -> None:
    rng = np.random.default_rng(14)
    reconstructor = HandReconstructor(DIMS, THRESHOLDS)
    tips = 0
    frames = poses[Motion.FINGER_FLEX]
    for index, pose in enumerate(frames):
        points, names, _ = glove_points(pose, DIMS, rng, drop=[("index", missing)])
        config = reconstructor.reconstruct(points, frame=index)
        index_labels = {m.name: m.position for m in config.markers if m.finger == "index"}
        assert missing not in index_labels
        for name, position in index_labels.items():
            assert true_name(position, points, names) == ("index", name)
        tips += "tip" in index_labels
    assert tips >= 0.9 * len(frames)


def test_a_point_where_another_marker_was_ends_the_labels() -> None:
    # one plausible chain, MCP then PIP; but its "MCP" point is where the DIP was
    nodes = [[0.0, 66.0, 10.0], [0.0, 90.0, 12.0]]
    found = [((), 0.0, 0), ((0, 1), 0.5, 2)]
    last = {0: (0.0, 40.0, 0.0), 1: (0.0, 60.0, 0.0), 2: (0.0, 67.0, 9.0)}
    alone = choose_labelling(Finger.INDEX, found, n_points=2)
    assert alone.indices == (0, 1)
    vetoed = choose_labelling(Finger.INDEX, found, n_points=2, nodes=nodes, previous=last)
    assert vetoed.indices == ()
    assert "mcp point lies where its dip marker was" in vetoed.reason


def test_a_curled_finger_whose_dip_and_tip_are_hidden_labels_its_pip() -> None:
    """A hook grip (MCPs straight, PIPs flexed 100 degrees, DIPs 60): the MCP and PIP
    markers seen, the DIP and tip hidden. "PIP missing, this point its DIP" also fits the
    bands, but clearly worse; main 229941e took every hypothesis with a missing marker for
    a close competitor and left every PIP unlabelled."""
    angles = np.zeros(len(JOINT_DOFS))
    for finger in FINGERS[1:]:
        for joint, degrees in (("pip", 100.0), ("dip", 60.0)):
            angles[DOF_INDEX[dof(finger, joint)]] = np.radians(degrees)
    hidden = [(f.value, j) for f in FINGERS[1:] for j in ("dip", "tip")]
    points, names, _ = glove_points(HandPose(angles=angles), DIMS, np.random.default_rng(3), drop=hidden)
    config = HandReconstructor(DIMS, THRESHOLDS).reconstruct(points, frame=0)
    labels = {(m.finger, m.name): m.position for m in config.markers}
    for finger in FINGERS[1:]:
        assert (finger.value, "pip") in labels, config.problems
    for name, position in labels.items():
        assert true_name(position, points, names) == name
