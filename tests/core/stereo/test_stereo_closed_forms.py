"""The stereo stage's closed forms and batched paths against OpenCV and the general code.

- a rectified pair's Hartley-Sturm correction and triangulation in closed form against
  ``cv2.correctMatches`` and ``cv2.triangulatePoints``;
- the reprojection errors :func:`reconstruct` takes camera by camera for all points at
  once against :func:`reprojection_rms` point by point;
- the compact pickling of :class:`StereoResult`.
"""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.correspondence import match_pair, reprojection_rms
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.points import MarkerPoint, StereoResult, marker_point
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rectification import PairGeometry, rectified_pair_is_row_aligned
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.stereo.working_volume import rig_volume
from helpers.stereo_scenes import ScenePoint, film, synth_stereo_rig

COLORS = ("red", "blue", "green", "orange", "yellow")


@pytest.fixture(scope="module")
def rig() -> StereoRig:
    return synth_stereo_rig()


def _rectified_pairs(pair: PairGeometry, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) rectified left and right points: random pixels, a disparity of the working
    volume and up to 3 px of row difference."""
    rng = np.random.default_rng(seed)
    left = np.column_stack([rng.uniform(0.0, 640.0, n), rng.uniform(0.0, 480.0, n)])
    d_low, d_high = pair.disparity_bounds((300.0, 1200.0))
    right = left.copy()
    right[:, 0] = (left[:, 0] - pair.P1[0, 2]) - rng.uniform(d_low, d_high, n) + pair.P2[0, 2]
    right[:, 1] += rng.uniform(-3.0, 3.0, n)
    return left, right


@pytest.mark.parametrize("pair_id", [1, 2])
def test_rectified_correction_and_triangulation_equal_opencv(rig: StereoRig, pair_id: int) -> None:
    pair = rig.pair(pair_id)
    assert rectified_pair_is_row_aligned(pair.P1, pair.P2)
    left, right = _rectified_pairs(pair, 500, pair_id)
    fast = pair.triangulate(left, right)
    opencv = pair._triangulate_general(left, right)
    np.testing.assert_allclose(fast.corrected_left, opencv.corrected_left, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.corrected_right, opencv.corrected_right, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.points_rect_left, opencv.points_rect_left, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.points_ref, opencv.points_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.reprojection_error, opencv.reprojection_error, rtol=0, atol=1e-9)
    # the optimal correction of a rectified pair: the mean row, the columns kept
    np.testing.assert_array_equal(fast.corrected_left[:, 0], left[:, 0])
    np.testing.assert_array_equal(fast.corrected_right[:, 0], right[:, 0])
    np.testing.assert_allclose(fast.corrected_left[:, 1], (left[:, 1] + right[:, 1]) / 2, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("row", "col", "value"),
    [(1, 3, 5.0), (0, 1, 0.1), (2, 3, 1.0)],  # a vertical baseline part, skew, a moved centre
)
def test_other_projection_matrices_are_triangulated_by_opencv(
    rig: StereoRig, row: int, col: int, value: float
) -> None:
    pair = rig.pair(1)
    P2 = pair.P2.copy()
    P2[row, col] += value
    general = dataclasses.replace(pair, P2=P2)
    assert not rectified_pair_is_row_aligned(general.P1, general.P2)
    left, right = _rectified_pairs(pair, 20, 7)
    result = general.triangulate(left, right)
    expected = general._triangulate_general(left, right)
    np.testing.assert_array_equal(result.points_ref, expected.points_ref)


def test_a_zero_disparity_is_triangulated_by_opencv(rig: StereoRig) -> None:
    pair = rig.pair(2)
    left, right = _rectified_pairs(pair, 5, 3)
    right[2, 0] = left[2, 0] - pair.P1[0, 2] + pair.P2[0, 2]  # at infinity
    assert pair.disparity(left, right)[2] == 0.0
    result = pair.triangulate(left, right)
    expected = pair._triangulate_general(left, right)
    np.testing.assert_array_equal(result.points_ref, expected.points_ref)  # NaNs in the same places


def _scene(seed: int) -> list[ScenePoint]:
    """Five colours of four markers and three wrist markers, some seen by two cameras only."""
    rng = np.random.default_rng(seed)
    points = []
    for c, color in enumerate(COLORS):
        for k in range(4):
            centre = np.array([-90.0 + 40.0 * c, -60.0 + 35.0 * k, 640.0]) + rng.normal(0.0, 4.0, 3)
            cameras = (1, 2) if (c + k) % 7 == 0 else (2, 3) if (c + k) % 7 == 1 else (1, 2, 3)
            points.append(ScenePoint(centre, color, cameras=cameras))
    for k in range(3):
        points.append(ScenePoint(np.array([-40.0 + 45.0 * k, 110.0, 700.0]), "yellow", MarkerKind.WRIST))
    return points


def test_batched_reprojection_errors_are_reprojection_rms(rig: StereoRig) -> None:
    detections, _ = film(_scene(1), noise_px=0.2, rng=np.random.default_rng(1))
    result = reconstruct(detections, rig, parameters=StereoParameters(scheme=PairScheme.THESIS_PAIRS))
    merged = [p for p in result.points if len(p.pairs) == 2]
    assert len(merged) > 10 and any(len(p.pairs) == 1 for p in result.points)

    def observed(point: MarkerPoint) -> dict[int, np.ndarray]:
        return {
            camera: np.asarray(detections[camera].blobs[point.color][index].centroid, dtype=np.float64)
            for camera, index in point.blobs.items()
        }

    for pair_id, points in result.per_pair.items():
        expected = reprojection_rms(
            rig, np.array([p.position for p in points]), [observed(p) for p in points], pair=pair_id
        )
        np.testing.assert_array_equal([p.reprojection_error for p in points], expected)
    expected = reprojection_rms(rig, np.array([p.position for p in merged]), [observed(p) for p in merged])
    np.testing.assert_array_equal([p.reprojection_error for p in merged], expected)


@pytest.mark.parametrize("pair_id", [1, 2])
def test_match_pair_makes_the_points_reconstruct_keeps(rig: StereoRig, pair_id: int) -> None:
    detections, _ = film(_scene(2), noise_px=0.2, rng=np.random.default_rng(2))
    left, right = (1, 2) if pair_id == 1 else (2, 3)
    third = detections[rig.third_camera(pair_id)]
    alone = match_pair(
        rig,
        pair_id,
        detections[left],
        detections[right],
        third,
        parameters=StereoParameters(),
        depth_range=rig_volume(rig, None).pair_depths[pair_id],
    )
    kept = reconstruct(detections, rig).per_pair[pair_id]
    assert len(alone.points) == len(kept) > 0
    for a, b in zip(alone.points, kept, strict=True):
        np.testing.assert_array_equal(a.position, b.position)
        assert (a.color, a.kind, a.pairs, a.blobs, a.reprojection_error) == (
            b.color,
            b.kind,
            b.pairs,
            b.blobs,
            b.reprojection_error,
        )


def _same_point(a: MarkerPoint, b: MarkerPoint) -> None:
    np.testing.assert_array_equal(a.position, b.position)
    for f in dataclasses.fields(MarkerPoint):
        if f.name != "position":
            assert getattr(a, f.name) == getattr(b, f.name), f.name


def test_marker_point_builds_the_dataclass() -> None:
    args = dict(
        position=np.array([1.0, 2.0, 3.0]),
        color="red",
        kind=MarkerKind.WRIST,
        pairs=frozenset({1, 2}),
        reprojection_error=0.25,
        blobs={1: 0, 2: 3},
    )
    assert {f.name for f in dataclasses.fields(MarkerPoint)} == set(args)  # a new field needs marker_point
    _same_point(marker_point(**args), MarkerPoint(**args))  # type: ignore[arg-type]


def test_stereo_results_pickle_as_one_table(rig: StereoRig) -> None:
    detections, _ = film(_scene(3), noise_px=0.2, rng=np.random.default_rng(3))
    result = reconstruct(detections, rig)
    result.ambiguous[1] = 2
    restored = pickle.loads(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
    assert isinstance(restored, StereoResult)
    assert restored.ambiguous == result.ambiguous
    assert len(restored.points) == len(result.points)
    for a, b in zip(restored.points, result.points, strict=True):
        _same_point(a, b)
    assert restored.per_pair.keys() == result.per_pair.keys()
    for pair_id, points in result.per_pair.items():
        assert len(restored.per_pair[pair_id]) == len(points)
        for a, b in zip(restored.per_pair[pair_id], points, strict=True):
            _same_point(a, b)
    # a point of one pair kept unmerged is the same object in both lists, as before
    ids = {id(p) for points in result.per_pair.values() for p in points}
    shared = [n for n, p in enumerate(result.points) if id(p) in ids]
    restored_ids = {id(p) for points in restored.per_pair.values() for p in points}
    assert shared and all(id(restored.points[n]) in restored_ids for n in shared)
    restored.points[0].position[0] += 1.0  # positions are writable arrays
    plain = pickle.dumps((result.points, result.per_pair, result.ambiguous), protocol=pickle.HIGHEST_PROTOCOL)
    assert len(pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)) < 0.7 * len(plain)


def test_an_empty_result_pickles() -> None:
    restored = pickle.loads(pickle.dumps(StereoResult()))
    assert restored.points == [] and restored.per_pair == {} and restored.ambiguous == {}
