"""Rectified pair geometry against the synthetic rig's exact projections."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.errors import CalibrationError
from handle_app.core.session import StereoCalibration
from handle_app.core.stereo.rectification import PairGeometry, Side
from handle_app.core.synth.rig import thesis_rig
from helpers.stereo_scenes import working_volume_points

RIG = thesis_rig()


def visible_in(points: np.ndarray, cameras: tuple[int, ...]) -> np.ndarray:
    """(N,) whether each point projects inside every camera of ``cameras``."""
    keep = np.ones(len(points), dtype=bool)
    for camera in cameras:
        pixels = RIG.camera(camera).project(points)
        z = RIG.camera(camera).to_camera(points)[:, 2]
        keep &= (
            (z > 0)
            & (pixels[:, 0] >= 0)
            & (pixels[:, 0] <= 639)
            & (pixels[:, 1] >= 0)
            & (pixels[:, 1] <= 479)
        )
    return keep


@pytest.fixture(scope="module", params=[1, 2])
def pair(request: pytest.FixtureRequest) -> PairGeometry:
    return PairGeometry.from_calibration(request.param, RIG.stereo_pair(request.param))


@pytest.fixture(scope="module")
def points() -> np.ndarray:
    candidates = working_volume_points(2000, np.random.default_rng(3))
    return candidates[visible_in(candidates, (1, 2, 3))][:400]


def project_pair(pair: PairGeometry, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return RIG.camera(pair.left_camera).project(points), RIG.camera(pair.right_camera).project(points)


def test_rectification_puts_both_projections_on_one_row(pair: PairGeometry, points: np.ndarray) -> None:
    left, right = project_pair(pair, points)
    rect_left, rect_right = pair.rectify(Side.LEFT, left), pair.rectify(Side.RIGHT, right)
    assert len(points) > 200
    assert np.max(np.abs(rect_left[:, 1] - rect_right[:, 1])) < 1e-6
    # and the rows are not trivially equal: they spread over the image
    assert np.ptp(rect_left[:, 1]) > 100


def test_disparity_is_positive_and_gives_the_depth(pair: PairGeometry, points: np.ndarray) -> None:
    left, right = project_pair(pair, points)
    rect_left, rect_right = pair.rectify(Side.LEFT, left), pair.rectify(Side.RIGHT, right)
    disparity = pair.disparity(rect_left, rect_right)
    # depth in the rectified left frame, independently from the transforms
    left2ref = pair.left2ref
    points_left = (points - left2ref[:3, 3]) @ left2ref[:3, :3]
    z_rect = (points_left @ pair.R1.T)[:, 2]
    np.testing.assert_allclose(disparity, -pair.baseline_term / z_rect, rtol=1e-9)
    assert np.all(disparity > 0)
    low, high = pair.disparity_bounds((z_rect.min(), z_rect.max()))
    assert low == pytest.approx(disparity.min(), rel=1e-9)
    assert high == pytest.approx(disparity.max(), rel=1e-9)


def test_exact_projections_triangulate_to_the_point(pair: PairGeometry, points: np.ndarray) -> None:
    left, right = project_pair(pair, points)
    result = pair.triangulate(pair.rectify(Side.LEFT, left), pair.rectify(Side.RIGHT, right))
    assert np.max(np.linalg.norm(result.points_ref - points, axis=1)) < 1e-6
    assert np.max(result.reprojection_error) < 1e-6


def test_hartley_sturm_puts_noisy_points_on_one_row(pair: PairGeometry, points: np.ndarray) -> None:
    rng = np.random.default_rng(5)
    left, right = project_pair(pair, points)
    rect_left = pair.rectify(Side.LEFT, left + rng.normal(0, 0.2, left.shape))
    rect_right = pair.rectify(Side.RIGHT, right + rng.normal(0, 0.2, right.shape))
    result = pair.triangulate(rect_left, rect_right)
    assert np.max(np.abs(result.corrected_left[:, 1] - result.corrected_right[:, 1])) < 1e-6
    # the optimal correction of a rectified pair moves both points to the middle row
    np.testing.assert_allclose(
        result.corrected_left[:, 1], (rect_left[:, 1] + rect_right[:, 1]) / 2, atol=1e-6
    )


def test_noisy_centroids_give_sub_millimetre_points(pair: PairGeometry, points: np.ndarray) -> None:
    """0.1 px centroid noise over 400-850 mm: one pair alone reaches 0.3 mm (median)."""
    rng = np.random.default_rng(11)
    noise = 0.1
    left, right = project_pair(pair, points)
    result = pair.triangulate(
        pair.rectify(Side.LEFT, left + rng.normal(0, noise, left.shape)),
        pair.rectify(Side.RIGHT, right + rng.normal(0, noise, right.shape)),
    )
    errors = np.linalg.norm(result.points_ref - points, axis=1)
    assert np.median(errors) <= 0.3
    assert np.median(errors) > 0.0


def test_pair_1_left_frame_is_camera_1(points: np.ndarray) -> None:
    pair = PairGeometry.from_calibration(1, RIG.stereo_pair(1))
    np.testing.assert_allclose(pair.left2ref, RIG.camera(1).cam2ref, atol=1e-9)
    pair2 = PairGeometry.from_calibration(2, RIG.stereo_pair(2))
    np.testing.assert_allclose(pair2.left2ref, np.eye(4))


def test_empty_input_gives_empty_output(pair: PairGeometry) -> None:
    assert pair.rectify(Side.LEFT, np.zeros((0, 2))).shape == (0, 2)
    result = pair.triangulate(np.zeros((0, 2)), np.zeros((0, 2)))
    assert result.points_ref.shape == (0, 3)


def test_cameras_one_above_the_other_are_refused() -> None:
    c = RIG.stereo_pair(1)
    vertical = StereoCalibration(
        c.image_size, c.K_left, c.D_left, c.K_right, c.D_right, np.eye(3), np.array([0.0, -300.0, 0.0])
    )
    with pytest.raises(CalibrationError, match="one above the other"):
        PairGeometry.from_calibration(1, vertical)


def test_unknown_pair_is_refused() -> None:
    with pytest.raises(CalibrationError, match="no stereo pair 3"):
        PairGeometry.from_calibration(3, RIG.stereo_pair(1))
