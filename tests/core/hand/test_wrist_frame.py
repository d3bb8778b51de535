"""Wrist fixture identification and the base frame against the synthetic skeleton."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.hand.anatomy import WRIST_MARKERS
from handle_app.core.hand.skeleton import hand_skeleton
from handle_app.core.hand.wrist import fixture_sides, identify_wrist_fixture
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.glove import wrist_marker_positions
from handle_app.core.synth.motions import Motion, motion_frames

DIMS = HandDimensions.thesis()


@pytest.fixture(scope="module")
def skeletons():
    return [
        hand_skeleton(f.pose, DIMS) for f in motion_frames(Motion.WRIST, 20, seed=2) if f.pose is not None
    ]


def test_sides_are_scalene() -> None:
    sides = sorted(fixture_sides().values())
    assert sides[1] - sides[0] > 10.0 and sides[2] - sides[1] > 10.0


def test_labels_and_base_frame_from_noisy_shuffled_markers(skeletons) -> None:
    rng = np.random.default_rng(0)
    for skeleton in skeletons:
        truth = wrist_marker_positions(skeleton)
        order = rng.permutation(3)
        names = [WRIST_MARKERS[i] for i in order]
        points = np.array([truth[n] + rng.normal(0.0, 0.3, 3) for n in names])
        fixture = identify_wrist_fixture(points, DIMS)
        assert fixture.ok, fixture.reason
        assert {n: names[i] for n, i in fixture.indices.items()} == {n: n for n in WRIST_MARKERS}
        assert fixture.base2ref is not None
        np.testing.assert_allclose(fixture.ru_centre, skeleton.wrist_centre, atol=3.0)
        axes_error = np.degrees(
            np.arccos(np.clip(np.sum(fixture.base2ref[:3, :3] * skeleton.base2ref[:3, :3], axis=0), -1, 1))
        )
        assert axes_error.max() < 3.0
        assert fixture.reference_point is not None
        np.testing.assert_allclose(fixture.reference_point, skeleton.fixture_point, atol=1.5)


def test_exact_markers_give_the_exact_frame(skeletons) -> None:
    truth = wrist_marker_positions(skeletons[3])
    fixture = identify_wrist_fixture(np.array([truth[n] for n in WRIST_MARKERS]), DIMS)
    assert fixture.base2ref is not None
    np.testing.assert_allclose(fixture.base2ref, skeletons[3].base2ref, atol=1e-9)


@pytest.mark.parametrize("count", [0, 1, 2])
def test_fewer_than_three_points_is_a_failure_value(skeletons, count: int) -> None:
    truth = wrist_marker_positions(skeletons[0])
    points = np.array([truth[n] for n in WRIST_MARKERS[:count]]).reshape(-1, 3)
    fixture = identify_wrist_fixture(points, DIMS)
    assert not fixture
    assert "3" in fixture.reason
    with pytest.raises(ValueError):
        _ = fixture.ru_centre


def test_spurious_wrist_point_stays_unused(skeletons) -> None:
    truth = wrist_marker_positions(skeletons[1])
    spurious = truth["w1"] + np.array([70.0, -30.0, 10.0])
    points = np.array([spurious, truth["w3"], truth["w1"], truth["w2"]])
    fixture = identify_wrist_fixture(points, DIMS)
    assert fixture.ok
    assert fixture.unused == (0,)
    assert fixture.indices == {"w1": 2, "w2": 3, "w3": 1}


def test_a_triangle_of_other_shape_is_rejected(skeletons) -> None:
    truth = wrist_marker_positions(skeletons[0])
    points = np.array([truth["w1"], truth["w2"], truth["w3"] + np.array([0.0, 0.0, 12.0])])
    fixture = identify_wrist_fixture(points, DIMS)
    assert not fixture.ok
    assert "fixture triangle" in fixture.reason
