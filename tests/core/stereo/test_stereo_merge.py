"""Merging: per-axis thresholds at their boundaries, one-to-one, nearest first."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.merge import merge_points
from handle_app.core.stereo.points import MarkerPoint

THRESHOLDS = (6.0, 3.0, 7.0)
BASE = np.array([16.0, -32.0, 640.0])


def point(
    position: np.ndarray, pair: int, color: str = "red", *, blobs: dict[int, int] | None = None
) -> MarkerPoint:
    return MarkerPoint(
        np.asarray(position, dtype=np.float64), color, MarkerKind.FINGER, frozenset({pair}), blobs=blobs or {}
    )


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_thresholds_hold_exactly_at_their_boundaries(axis: int) -> None:
    limit = THRESHOLDS[axis]
    for offset, merged in ((limit, True), (-limit, True), (limit + 1e-9, False), (-limit - 1e-9, False)):
        shifted = BASE.copy()
        shifted[axis] += offset
        assert abs(shifted[axis] - BASE[axis]) == pytest.approx(limit)  # exactly representable values
        result = merge_points([point(BASE, 1)], [point(shifted, 2)], thresholds=THRESHOLDS)
        assert len(result) == (1 if merged else 2), (axis, offset)
        if merged:
            assert result[0].pairs == frozenset({1, 2})
            np.testing.assert_allclose(result[0].position, (BASE + shifted) / 2)


def test_all_three_axes_at_their_limits_merge() -> None:
    shifted = BASE + np.array(THRESHOLDS)
    assert len(merge_points([point(BASE, 1)], [point(shifted, 2)], thresholds=THRESHOLDS)) == 1
    # the per-axis box is not a sphere: 4 mm in y alone is too far although 4 < 6
    assert (
        len(merge_points([point(BASE, 1)], [point(BASE + np.array([0, 4.0, 0]), 2)], thresholds=THRESHOLDS))
        == 2
    )


def test_merging_is_one_to_one_nearest_first() -> None:
    first = [point(BASE, 1)]
    second = [point(BASE + np.array([2.0, 0, 0]), 2), point(BASE + np.array([1.0, 0, 0]), 2)]
    result = merge_points(first, second, thresholds=THRESHOLDS)
    assert len(result) == 2
    merged = [p for p in result if len(p.pairs) == 2]
    assert len(merged) == 1
    np.testing.assert_allclose(merged[0].position, BASE + np.array([0.5, 0, 0]))
    alone = [p for p in result if len(p.pairs) == 1]
    np.testing.assert_allclose(alone[0].position, BASE + np.array([2.0, 0, 0]))


def test_points_of_one_pair_are_kept() -> None:
    only_first = merge_points([point(BASE, 1)], [], thresholds=THRESHOLDS)
    only_second = merge_points([], [point(BASE, 2)], thresholds=THRESHOLDS)
    assert [p.pairs for p in only_first] == [frozenset({1})]
    assert [p.pairs for p in only_second] == [frozenset({2})]
    np.testing.assert_array_equal(only_second[0].position, BASE)


def test_other_colour_kind_or_camera_2_blob_is_not_merged() -> None:
    assert len(merge_points([point(BASE, 1)], [point(BASE, 2, "blue")], thresholds=THRESHOLDS)) == 2
    wrist = MarkerPoint(BASE.copy(), "red", MarkerKind.WRIST, frozenset({2}))
    assert len(merge_points([point(BASE, 1)], [wrist], thresholds=THRESHOLDS)) == 2
    a = point(BASE, 1, blobs={1: 0, 2: 0})
    assert len(merge_points([a], [point(BASE, 2, blobs={2: 1, 3: 0})], thresholds=THRESHOLDS)) == 2
    merged = merge_points([a], [point(BASE, 2, blobs={2: 0, 3: 4})], thresholds=THRESHOLDS)
    assert len(merged) == 1
    assert merged[0].blobs == {1: 0, 2: 0, 3: 4}
