"""Left and right hands: the vote, the session's decision, a left hand processed as its
mirror image against the mirrored skeleton's ground truth."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handle_app.core.hand.anatomy import FINGERS, WRIST, Finger, Handedness
from handle_app.core.hand.angles import joint_angles
from handle_app.core.hand.fixture import hand_cue
from handle_app.core.hand.handed_reconstruction import HandedReconstructor
from handle_app.core.hand.handedness import (
    HandednessDecision,
    HandednessOptions,
    HandednessVote,
    handedness_vote,
)
from handle_app.core.hand.mirroring import handedness_of, left_hand_configuration
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.hand_dimensions import HandDimensions, MeasuredFixture
from handle_app.core.session.output import read_hand_configuration, write_hand_configuration
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove import FIXTURE_OFFSETS_BASE
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, motion_frames
from helpers.hand_markers import glove_points, true_name

DIMS = HandDimensions.thesis()
THRESHOLDS = glove_color_thresholds()


def _measured(offsets: dict[str, np.ndarray]) -> HandDimensions:
    markers = {k: (float(v[0]), float(v[1]), float(v[2])) for k, v in offsets.items()}
    return dataclasses.replace(DIMS, fixture=MeasuredFixture(markers=markers))


MEASURED = _measured(FIXTURE_OFFSETS_BASE)


@pytest.fixture(scope="module")
def frames():
    return [f for m in sorted(HAND_MOTIONS) for f in motion_frames(m, 12, seed=5)]


def _vote(points: list[MarkerPoint], dims: HandDimensions) -> HandednessVote | None:
    wrist = np.array([p.position for p in points if p.kind is MarkerKind.WRIST])
    by_finger = {
        f: np.array([p.position for p in points if p.kind is MarkerKind.FINGER and p.color == c]).reshape(
            -1, 3
        )
        for f, c in ((c.finger, c.name) for c in THRESHOLDS.colors if c.finger is not None)
    }
    return handedness_vote(wrist, hand_cue(by_finger), dims)


@pytest.mark.parametrize("hand", list(Handedness))
@pytest.mark.parametrize("dims", [DIMS, MEASURED], ids=["learned", "measured"])
def test_every_frame_set_votes_for_its_own_hand(frames, hand: Handedness, dims: HandDimensions) -> None:
    rng = np.random.default_rng(3)
    votes = [_vote(glove_points(f.pose, DIMS, rng, hand=hand)[0], dims) for f in frames]
    assert all(v is not None and v.hand is hand for v in votes)
    assert all(v is not None and v.by_sides == (dims is MEASURED) for v in votes)


def test_an_equilateral_triangle_leaves_the_vote_to_the_fingers(frames) -> None:
    side = 40.0
    fixture = {
        "w1": np.array([0.0, side / 2, 0.0]),
        "w2": np.array([0.0, -side / 2, 0.0]),
        "w3": np.array([0.0, 0.0, side * np.sqrt(3) / 2]),
    }
    measured = _measured(fixture)
    rng = np.random.default_rng(4)
    for hand in Handedness:
        for frame in frames[::3]:
            vote = _vote(glove_points(frame.pose, DIMS, rng, hand=hand, fixture=fixture)[0], measured)
            assert vote is not None and vote.hand is hand and not vote.by_sides


def test_no_vote_without_three_wrist_markers_or_fingers(frames) -> None:
    rng = np.random.default_rng(5)
    points, _, _ = glove_points(frames[0].pose, DIMS, rng, drop=[(WRIST, "w2")])
    assert _vote(points, DIMS) is None
    wrist_only = [p for p in glove_points(frames[0].pose, DIMS, rng)[0] if p.kind is MarkerKind.WRIST]
    assert _vote(wrist_only, DIMS) is None


def test_the_decision_needs_a_clear_majority_and_a_declared_hand_wins() -> None:
    options = HandednessOptions(dominance=4, max_votes=10)
    decision = HandednessDecision(options=options)
    assert decision.hand is None
    assert "not known yet" in decision.why_unknown()
    right, left = HandednessVote(Handedness.RIGHT, True), HandednessVote(Handedness.LEFT, True)
    decision.add(right)
    assert decision.hand is Handedness.RIGHT
    decision.add(left)
    assert decision.hand is None
    assert "1 frame set(s) look like a right hand, 1 like a left one" in decision.why_unknown()
    for _ in range(3):
        decision.add(right)
    assert decision.hand is Handedness.RIGHT  # 4 to 1
    for _ in range(20):
        decision.add(left)
    assert sum(decision.votes.values()) == 10  # the decision stands after max_votes
    declared = HandednessDecision.of(dataclasses.replace(DIMS, hand=Handedness.LEFT), options)
    declared.add(left)
    assert declared.hand is Handedness.LEFT and declared.contradiction() is None
    for _ in range(4):
        declared.add(right)
    assert declared.hand is Handedness.LEFT  # declared, but the votes say otherwise:
    assert "says <hand>left</hand>, but the markers look like a right hand" in str(declared.contradiction())


def _names(config, points, names) -> dict[tuple[str, str], tuple[str, str] | None]:
    return {(m.finger, m.name): true_name(m.position, points, names) for m in config.markers}


def test_a_left_hand_is_labelled_and_its_angles_match_the_mirrored_truth(frames, tmp_path) -> None:
    rng = np.random.default_rng(6)
    reconstructor = HandedReconstructor(DIMS, THRESHOLDS)
    errors: dict[str, list[float]] = {}
    centre_errors: list[float] = []
    for frame in frames:
        points, names, skeleton = glove_points(frame.pose, DIMS, rng, hand=Handedness.LEFT)
        config = reconstructor.reconstruct(points, frame=frame.index)
        assert config.model_complete, [p.message for p in config.problems]
        labels = _names(config, points, names)
        assert len(labels) == 23 and all(label == truth for label, truth in labels.items())
        assert handedness_of(config) is Handedness.LEFT
        # the format's frame: X to the hand, Z dorsal, Y = Z x X (ulnar on a left hand)
        base = config.base_frame
        assert base is not None
        turn = base.base2ref[:3, :3].T @ skeleton.base2ref[:3, :3]
        assert np.degrees(np.arccos(np.clip((np.trace(turn) - 1.0) / 2.0, -1.0, 1.0))) < 4.0  # marker noise
        assert np.linalg.det(base.base2ref[:3, :3]) == pytest.approx(1.0)
        w = {m.name: m.position for m in config.markers if m.finger == WRIST}
        assert np.dot(w["w1"] - w["w2"], base.y_axis) < 0.0  # w1 is radial, Y ulnar
        centres = {(j.finger, j.name): j.position for j in config.joint_centres}
        truth_centres = skeleton.named_centres()
        centre_errors += [float(np.linalg.norm(p - truth_centres[k])) for k, p in centres.items()]
        truth = {d.label: float(np.degrees(v)) for d, v in frame.pose.as_dict().items()}
        for label, value in joint_angles(config).items():
            errors.setdefault(label, []).append(value - truth[label])
    assert reconstructor.hand is Handedness.LEFT
    assert np.median(centre_errors) <= 2.0 and max(centre_errors) < 6.0  # the measured hand's centres
    for finger in FINGERS:
        for kind in ("flexion", "abduction"):
            label = f"{finger.value}.mcp.{kind}"
            assert np.median(np.abs(errors[label])) <= 2.0, label  # the same signs as a right hand's
    for label in [f"{f.value}.{j}.flexion" for f in FINGERS[1:] for j in ("pip", "dip")]:
        assert np.median(np.abs(errors[label])) <= 2.0, label
    # what a reader gets back from the file: the same angles, the hand named
    path = tmp_path / "000000.xml"
    write_hand_configuration(path, config)
    assert b"<hand>left</hand>" in path.read_bytes()
    read = read_hand_configuration(path)
    assert handedness_of(read) is Handedness.LEFT
    assert joint_angles(read) == pytest.approx(joint_angles(config), abs=1e-3)


def test_a_right_hand_is_processed_exactly_as_before(frames) -> None:
    rng = np.random.default_rng(7)
    handed = HandedReconstructor(DIMS, THRESHOLDS)
    plain = HandReconstructor(DIMS, THRESHOLDS)
    for frame in frames[:20]:
        points, _, _ = glove_points(frame.pose, DIMS, rng)
        config = handed.reconstruct(points, frame=frame.index)
        assert config == plain.reconstruct(points, frame=frame.index)
        assert handedness_of(config) is Handedness.RIGHT and not config.extras


def test_a_declared_left_hand_needs_no_votes(frames) -> None:
    rng = np.random.default_rng(8)
    dims = dataclasses.replace(DIMS, hand=Handedness.LEFT)
    reconstructor = HandedReconstructor(dims, THRESHOLDS)
    points, names, _ = glove_points(frames[0].pose, DIMS, rng, hand=Handedness.LEFT, drop=[(WRIST, "w1")])
    config = reconstructor.reconstruct(points, frame=0)
    assert handedness_of(config) is Handedness.LEFT
    assert all(label == truth for label, truth in _names(config, points, names).items())


def test_a_wrongly_declared_hand_is_reported(frames) -> None:
    rng = np.random.default_rng(14)
    reconstructor = HandedReconstructor(dataclasses.replace(DIMS, hand=Handedness.RIGHT), THRESHOLDS)
    configs = [
        reconstructor.reconstruct(glove_points(f.pose, DIMS, rng, hand=Handedness.LEFT)[0], frame=k)
        for k, f in enumerate(frames[:3])
    ]
    assert all(handedness_of(c) is Handedness.RIGHT for c in configs)  # as declared
    assert all(any("but the markers look like a left hand" in p.message for p in c.problems) for c in configs)


def test_an_unknown_hand_is_reported_not_guessed(frames) -> None:
    rng = np.random.default_rng(9)
    reconstructor = HandedReconstructor(DIMS, THRESHOLDS)
    wrist_only = [p for p in glove_points(frames[0].pose, DIMS, rng)[0] if p.kind is MarkerKind.WRIST]
    config = reconstructor.reconstruct(wrist_only, frame=0)
    assert config.base_frame is None and not config.markers and len(config.unassigned) == 3
    assert "left or a right hand" in config.problems[0].message
    assert "<hand>left</hand>" in config.problems[0].message


def test_a_session_whose_frame_sets_disagree_is_reported(frames) -> None:
    rng = np.random.default_rng(10)
    reconstructor = HandedReconstructor(DIMS, THRESHOLDS)
    outcomes = []
    for k, frame in enumerate(frames[:12]):
        hand = Handedness.RIGHT if k % 2 == 0 else Handedness.LEFT
        config = reconstructor.reconstruct(glove_points(frame.pose, DIMS, rng, hand=hand)[0], frame=k)
        outcomes.append(config.base_frame is not None)
        if config.base_frame is None:
            assert "cannot tell a left from a right hand" in config.problems[0].message
    assert outcomes[0] and not any(outcomes[1:])  # after the first vote against, nothing is guessed


def test_a_change_of_hands_after_writing_is_said_in_every_later_frame_set(frames) -> None:
    rng = np.random.default_rng(11)
    reconstructor = HandedReconstructor(DIMS, THRESHOLDS, options=HandednessOptions(dominance=2))
    first = reconstructor.reconstruct(glove_points(frames[0].pose, DIMS, rng)[0], frame=0)
    assert handedness_of(first) is Handedness.RIGHT
    later = [
        reconstructor.reconstruct(glove_points(f.pose, DIMS, rng, hand=Handedness.LEFT)[0], frame=k)
        for k, f in enumerate(frames[1:6], start=1)
    ]
    assert any(handedness_of(c) is Handedness.LEFT for c in later)
    for config in later:
        if handedness_of(config) is Handedness.LEFT:
            assert any("earlier frame sets as a right one" in p.message for p in config.problems)


def test_the_mirror_image_is_an_involution_on_positions() -> None:
    rng = np.random.default_rng(12)
    pose = motion_frames(sorted(HAND_MOTIONS)[0], 1)[0].pose
    assert pose is not None
    points, _, _ = glove_points(pose, DIMS, rng)
    config = HandReconstructor(DIMS, THRESHOLDS).reconstruct(points, frame=0)
    left = left_hand_configuration(config)
    for a, b in zip(config.markers, left.markers, strict=True):
        assert np.allclose(b.position, a.position * np.array([-1.0, 1.0, 1.0]))
    assert left.chains == config.chains and left.wrist_chain == config.wrist_chain
    assert left.base_frame is not None and config.base_frame is not None
    assert np.allclose(np.cross(left.base_frame.z_axis, left.base_frame.x_axis), left.base_frame.y_axis)


def test_every_finger_keeps_its_colour_on_a_left_hand(frames) -> None:
    rng = np.random.default_rng(13)
    points, _, _ = glove_points(frames[0].pose, DIMS, rng, hand=Handedness.LEFT)
    config = HandedReconstructor(DIMS, THRESHOLDS).reconstruct(points, frame=0)
    colour = {c.finger: c.name for c in THRESHOLDS.colors if c.finger is not None}
    by_position = {tuple(p.position): p.color for p in points}
    for marker in config.markers:
        if marker.finger != WRIST:
            assert by_position[tuple(marker.position)] == colour[Finger(marker.finger)]
