"""The wrist fixture of any shape and mount, labelled from the data and followed.

Ground truth: the synthetic skeleton's markers with fixtures of random shape (scalene,
isosceles both ways, near-equilateral), mounts turned and tilted, and the whole hand
turned in the reference frame; the true base frame is the session format's, built from
the truly labelled markers.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Iterator

import numpy as np
import pytest

from handle_app.core.hand.anatomy import WRIST, WRIST_MARKERS
from handle_app.core.hand.base_frame import base_frame_from_fixture
from handle_app.core.hand.fixture import (
    FixtureIdentifier,
    FixtureTrack,
    HandCue,
    LabelSource,
    hand_cue,
    identify_wrist_fixture,
    measured_sides,
)
from handle_app.core.hand.pose import rotation_x, rotation_y, rotation_z
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.hand_dimensions import HandDimensions, MeasuredFixture
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import Motion, motion_frames
from helpers.hand_markers import MarkerName, glove_points

DIMS = HandDimensions.thesis()
THRESHOLDS = glove_color_thresholds()
SHAPES = ("scalene", "isosceles-apex", "isosceles-w1", "near-equilateral")


def triangle(shape: str, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``w1 w2 w3`` offsets from ``P`` in the base frame (mm) of a random triangle."""
    if shape == "scalene":
        while True:
            a, b, h = rng.uniform(12.0, 42.0), rng.uniform(12.0, 42.0), rng.uniform(18.0, 45.0)
            sides = sorted([a + b, np.hypot(a, h), np.hypot(b, h)])
            if min(np.diff(sides)) > 6.0:
                break
    elif shape == "isosceles-apex":
        a = b = rng.uniform(15.0, 35.0)
        h = rng.uniform(18.0, 40.0)
    elif shape == "isosceles-w1":  # |w1 w2| = |w1 w3|
        a, h = rng.uniform(10.0, 25.0), rng.uniform(25.0, 40.0)
        b = np.hypot(a, h) - a
    else:
        s = rng.uniform(28.0, 60.0)
        a = b = s / 2.0
        h = s * np.sqrt(3.0) / 2.0
    offsets = {"w1": np.array([0.0, a, 0.0]), "w2": np.array([0.0, -b, 0.0]), "w3": np.array([0.0, 0.0, h])}
    if shape == "near-equilateral":
        offsets = {k: v + rng.uniform(-0.4, 0.4, 3) for k, v in offsets.items()}
    return offsets


def mounted(offsets: dict[str, np.ndarray], rng: np.random.Generator) -> dict[str, np.ndarray]:
    """The fixture turned about X by up to 20 degrees and tilted by up to 15."""
    turn, tilt_y, tilt_z = np.radians([rng.uniform(-20, 20), rng.uniform(-15, 15), rng.uniform(-15, 15)])
    R = rotation_x(turn) @ rotation_y(tilt_y) @ rotation_z(tilt_z)
    return {k: R @ v for k, v in offsets.items()}


def moved(points: list[MarkerPoint], R: np.ndarray, centre: np.ndarray) -> list[MarkerPoint]:
    return [dataclasses.replace(p, position=R @ (p.position - centre) + centre) for p in points]


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def true_wrist(points: list[MarkerPoint], names: list[MarkerName]) -> dict[str, np.ndarray]:
    return {j: p.position for p, (f, j) in zip(points, names, strict=True) if f == WRIST}


@pytest.fixture(scope="module")
def poses():
    return [f.pose for f in motion_frames(Motion.WRIST, 40, seed=3)]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("shape", SHAPES)
def test_any_triangle_and_mount_is_labelled_right_in_every_frame(poses, shape: str, seed: int) -> None:
    rng = np.random.default_rng(100 * SHAPES.index(shape) + seed)
    fixture = mounted(triangle(shape, rng), rng)
    turn = random_rotation(rng)  # the whole hand, any way round in front of the cameras
    reconstructor = HandReconstructor(DIMS, THRESHOLDS)
    labelled = 0
    for index, pose in enumerate(poses):
        points, names, skeleton = glove_points(pose, DIMS, rng, fixture=fixture)
        points = moved(points, turn, skeleton.wrist_centre)
        truth = true_wrist(points, names)
        config = reconstructor.reconstruct(points, frame=index)
        got = {m.name: m.position for m in config.markers if m.finger == WRIST}
        if not got:
            continue
        labelled += 1
        for name in WRIST_MARKERS:
            np.testing.assert_array_equal(got[name], truth[name])
        expected = base_frame_from_fixture(truth, DIMS)
        assert config.base_frame is not None
        np.testing.assert_allclose(config.base_frame.base2ref, expected, atol=1e-9)
        # the hand lies along +X: its fingers are labelled (the frame is the right one)
        assert len(config.markers) > 3 + 15
    assert labelled == len(poses)


@pytest.mark.parametrize("shape", SHAPES)
def test_a_measured_fixture_labels_from_the_first_frame(poses, shape: str) -> None:
    rng = np.random.default_rng(7 + SHAPES.index(shape))
    fixture = mounted(triangle(shape, rng), rng)
    points, names, _ = glove_points(poses[0], DIMS, rng, fixture=fixture)
    truth = true_wrist(points, names)
    frame = base_frame_from_fixture(truth, DIMS)
    base = (truth["w1"] - truth["w2"]) / np.linalg.norm(truth["w1"] - truth["w2"])
    foot = truth["w2"] + base * np.dot(truth["w3"] - truth["w2"], base)
    measured = MeasuredFixture(
        markers={k: tuple(float(v) for v in frame[:3, :3].T @ (truth[k] - foot)) for k in WRIST_MARKERS}  # type: ignore[misc]
    )
    dims = dataclasses.replace(DIMS, fixture=measured)
    fixture_result = HandReconstructor(dims, THRESHOLDS).reconstruct(points, frame=0)
    got = {m.name: m.position for m in fixture_result.markers if m.finger == WRIST}
    assert set(got) == set(WRIST_MARKERS)
    for name in WRIST_MARKERS:
        np.testing.assert_array_equal(got[name], truth[name])


def _wrist_and_cue(points: list[MarkerPoint]) -> tuple[np.ndarray, HandCue | None]:
    from handle_app.core.hand.anatomy import FINGERS

    finger_of = {c.name: c.finger for c in THRESHOLDS.colors if c.finger is not None}
    wrist = np.array([p.position for p in points if p.kind is MarkerKind.WRIST])
    by_finger = {
        f: np.array([p.position for p in points if p.kind is MarkerKind.FINGER and finger_of[p.color] is f])
        for f in FINGERS
    }
    return wrist, hand_cue(by_finger)


def _fixture_frames(
    poses: list, fixture: dict[str, np.ndarray], rng: np.random.Generator
) -> Iterator[tuple[int, np.ndarray, HandCue | None, dict[str, np.ndarray]]]:
    """Per pose: its index, the wrist points, the hand's cue and the true wrist markers."""
    for index, pose in enumerate(poses):
        points, names, _ = glove_points(pose, DIMS, rng, fixture=fixture)
        wrist, cue = _wrist_and_cue(points)
        yield index, wrist, cue, true_wrist(points, names)


def test_an_equilateral_fixture_is_followed_through_frames_without_a_hand(poses) -> None:
    rng = np.random.default_rng(21)
    fixture = triangle("near-equilateral", rng)
    identifier = FixtureIdentifier(DIMS)
    for index, wrist, cue, truth in _fixture_frames(poses[:12], fixture, rng):
        # every third frame set shows no finger: only the last frame set can decide
        result = identifier.identify(wrist, None if index % 3 == 2 else cue, frame=index)
        assert result.ok, result.reason
        if index % 3 == 2:
            assert result.source is LabelSource.FOLLOWED
        for name in WRIST_MARKERS:
            np.testing.assert_array_equal(result.markers[name], truth[name])


def test_without_hand_or_history_an_equilateral_fixture_is_not_guessed(poses) -> None:
    rng = np.random.default_rng(22)
    points, _, _ = glove_points(poses[0], DIMS, rng, fixture=triangle("near-equilateral", rng))
    wrist, _ = _wrist_and_cue(points)
    result = identify_wrist_fixture(wrist, DIMS)
    assert not result.ok
    assert "ways" in result.reason


def test_a_persistent_disagreement_of_the_hand_relabels_a_learned_triangle(poses) -> None:
    rng = np.random.default_rng(23)
    fixture = triangle("scalene", rng)
    points, names, _ = glove_points(poses[0], DIMS, rng, fixture=fixture)
    truth = true_wrist(points, names)
    right = measured_sides(MeasuredFixture(markers={k: tuple(v) for k, v in truth.items()}))
    wrong = (right[1], right[2], right[0])  # the labels turned by one vertex
    identifier = FixtureIdentifier(DIMS, track=FixtureTrack(samples=deque([wrong] * 10)))
    sources = []
    for index, wrist, cue, truth in _fixture_frames(poses[:30], fixture, rng):
        result = identifier.identify(wrist, cue, frame=index)
        sources.append(result.source)
        if index == 29:  # relabelled by then
            for name in WRIST_MARKERS:
                np.testing.assert_array_equal(result.markers[name], truth[name])
    assert LabelSource.HAND in sources


def test_a_spurious_wrist_point_stays_unused_and_fewer_than_three_fail(poses) -> None:
    rng = np.random.default_rng(24)
    fixture = triangle("isosceles-apex", rng)
    identifier = FixtureIdentifier(DIMS)
    for index, wrist, cue, truth in _fixture_frames(poses[:8], fixture, rng):
        # once the triangle is learned, a fourth point is no fixture marker
        spurious = truth["w1"] + np.array([45.0, -20.0, 10.0])
        candidates = wrist if index < 6 else np.vstack([wrist, spurious])
        result = identifier.identify(candidates, cue, frame=index)
        assert result.ok, result.reason
        for name in WRIST_MARKERS:
            np.testing.assert_array_equal(result.markers[name], truth[name])
        if index >= 6:
            assert result.unused == (3,)
    for count in (0, 1, 2):
        result = identifier.identify(wrist[:count], cue, frame=20)
        assert not result and "3" in result.reason
        with pytest.raises(ValueError):
            _ = result.ru_centre


def test_a_triangle_unlike_the_measured_one_is_rejected(poses) -> None:
    rng = np.random.default_rng(25)
    fixture = triangle("scalene", rng)
    points, names, _ = glove_points(poses[0], DIMS, rng, fixture=fixture)
    truth = true_wrist(points, names)
    measured = MeasuredFixture(markers={k: tuple(v) for k, v in truth.items()})
    wrist, cue = _wrist_and_cue(points)
    wrist[2] += np.array([0.0, 0.0, 12.0])
    result = identify_wrist_fixture(wrist, dataclasses.replace(DIMS, fixture=measured), cue=cue)
    assert not result.ok
    assert "measured" in result.reason


def test_the_hand_cue_points_to_the_hand_and_radially(poses) -> None:
    rng = np.random.default_rng(26)
    for pose in poses:
        points, _, skeleton = glove_points(pose, DIMS, rng)
        stray = dataclasses.replace(
            next(p for p in points if p.kind is MarkerKind.FINGER and p.color == THRESHOLDS.wrist_color.name),
            position=skeleton.fixture_point - 400.0 * skeleton.base2ref[:3, 0],
        )
        _, cue = _wrist_and_cue([*points, stray])  # a stray thumb-coloured point far behind the wrist
        assert cue is not None and cue.radial is not None
        x, y = skeleton.base2ref[:3, 0], skeleton.base2ref[:3, 1]
        assert np.dot(np.array(cue.centroid) - skeleton.fixture_point, x) > 50.0
        radial = np.array(cue.radial)
        assert np.dot(radial, y) > np.cos(np.radians(30.0)) * np.linalg.norm(radial)


def test_a_triangle_learned_from_wrong_frame_sets_is_learned_again(poses) -> None:
    rng = np.random.default_rng(27)
    identifier = FixtureIdentifier(DIMS)
    wrong_shape = triangle("scalene", rng)
    fixture = {k: 1.4 * v for k, v in wrong_shape.items()}  # the real one: 40 % larger
    for index, wrist, cue, _ in _fixture_frames(poses[:6], wrong_shape, rng):
        assert identifier.identify(wrist, cue, frame=index).ok
    results = [
        (identifier.identify(wrist, cue, frame=index), truth)
        for index, wrist, cue, truth in _fixture_frames(poses[6:40], fixture, rng)
    ]
    assert not results[0][0].ok and "learned from this session" in results[0][0].reason
    result, truth = results[-1]
    assert result.ok, result.reason
    for name in WRIST_MARKERS:
        np.testing.assert_array_equal(result.markers[name], truth[name])


def test_two_markers_follow_the_fixture_and_the_third_is_not_labelled(poses) -> None:
    """Every third frame set of a wrist motion one fixture marker is not reconstructed:
    the other two follow the last frame set's triangle, which places the third for the
    base frame (off only by the forearm's roll about their side since that frame set);
    the third is never labelled."""
    rng = np.random.default_rng(26)
    fixture = triangle("scalene", rng)
    identifier = FixtureIdentifier(DIMS)
    worst_deg, worst_mm, followed = 0.0, 0.0, 0
    for index, wrist, cue, truth in _fixture_frames(poses[:24], fixture, rng):
        if index % 3 != 2:
            assert identifier.identify(wrist, cue, frame=index).ok
            continue
        hidden = WRIST_MARKERS[index % 9 // 3]
        seen = [name for name in WRIST_MARKERS if name != hidden]
        result = identifier.identify(np.array([truth[name] for name in seen]), cue, frame=index)
        assert result.ok, result.reason
        assert result.predicted == (hidden,) and result.source is LabelSource.FOLLOWED
        assert result.indices == {name: k for k, name in enumerate(seen)}
        assert result.base2ref is not None
        expected = base_frame_from_fixture(truth, DIMS)
        cosines = np.clip(np.sum(result.base2ref[:3, :3] * expected[:3, :3], axis=0), -1.0, 1.0)
        worst_deg = max(worst_deg, float(np.degrees(np.arccos(cosines)).max()))
        worst_mm = max(worst_mm, float(np.linalg.norm(result.base2ref[:3, 3] - expected[:3, 3])))
        followed += 1
    assert followed == 8
    assert worst_deg < 5.0 and worst_mm < 3.0, (worst_deg, worst_mm)


def test_two_markers_that_moved_too_far_or_without_history_give_no_base_frame(poses) -> None:
    rng = np.random.default_rng(27)
    fixture = triangle("isosceles-apex", rng)
    identifier = FixtureIdentifier(DIMS)
    frames = list(_fixture_frames(poses[:2], fixture, rng))
    _, wrist, cue, truth = frames[0]
    assert not identifier.identify(wrist[:2], cue, frame=0).ok  # nothing to follow yet
    assert identifier.identify(wrist, cue, frame=0).ok
    shortest = min(np.linalg.norm(truth[a] - truth[b]) for a in WRIST_MARKERS for b in WRIST_MARKERS if a < b)
    jumped = np.array([truth["w1"], truth["w2"]]) + np.array([0.6 * shortest, 0.0, 0.0])
    result = identifier.identify(jumped, cue, frame=1)
    assert not result.ok and "needs all 3" in result.reason
    config = HandReconstructor(DIMS, THRESHOLDS)
    points, names, _ = glove_points(poses[0], DIMS, rng, fixture=fixture)
    assert config.reconstruct(points, frame=0).base_frame is not None
    w3 = next(p for p, (f, j) in zip(points, names, strict=True) if (f, j) == (WRIST, "w3"))
    labelled = config.reconstruct([p for p in points if p is not w3], frame=1)
    assert labelled.base_frame is not None
    assert {m.name for m in labelled.markers if m.finger == WRIST} == {"w1", "w2"}
