"""Projection of reference-frame points into the recorded and rectified images, against synthetic truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.errors import CalibrationError
from handle_app.core.session import Session
from handle_app.core.stereo.projection import RectifiedPairView, camera_projections
from handle_app.core.stereo.rectification import Side
from handle_app.core.synth.ground_truth import FILE_NAME, read_ground_truth

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"


@pytest.fixture(scope="module")
def sample() -> tuple[Session, np.ndarray, np.ndarray]:
    """The sample session, (M, 3) marker centres of frame 0 and their (M, 3, 2) true pixels."""
    session = Session.open(SAMPLE)
    truth = read_ground_truth(SAMPLE / FILE_NAME).frames[0]
    centres = np.array([m.centre for m in truth.markers])
    pixels = np.array([m.pixel for m in truth.markers])
    return session, centres, pixels


def test_camera_projection_matches_the_renderer(sample) -> None:
    session, centres, pixels = sample
    projections = camera_projections(session.calibration)
    for camera in (1, 2, 3):
        projected = projections[camera].project(centres)
        assert projected.shape == (len(centres), 2)
        np.testing.assert_allclose(projected, pixels[:, camera - 1], atol=1e-3)


def test_points_behind_a_camera_do_not_project(sample) -> None:
    session, _, _ = sample
    camera2 = camera_projections(session.calibration)[2]
    projected = camera2.project(np.array([[0.0, 0.0, -500.0], [0.0, 0.0, 500.0]]))
    assert np.all(np.isnan(projected[0]))
    np.testing.assert_allclose(projected[1], camera2.K[:2, 2], atol=1e-9)
    assert camera2.project(np.zeros((0, 3))).shape == (0, 2)


@pytest.mark.parametrize("pair", [1, 2])
def test_rectified_projection_agrees_with_rectified_centroids(sample, pair: int) -> None:
    session, centres, pixels = sample
    view = RectifiedPairView.from_calibration(pair, session.calibration.stereo[pair])
    left, right = view.project(Side.LEFT, centres), view.project(Side.RIGHT, centres)
    # oracle: the pipeline's rectification of the renderer's distorted pixels
    for side, projected in ((Side.LEFT, left), (Side.RIGHT, right)):
        expected = view.geometry.rectify(side, pixels[:, view.camera(side) - 1])
        np.testing.assert_allclose(projected, expected, atol=1e-3)
    np.testing.assert_allclose(left[:, 1], right[:, 1], atol=1e-6)  # epipolar lines are rows


def test_rectified_image_keeps_shape(sample) -> None:
    session, _, _ = sample
    view = RectifiedPairView.from_calibration(1, session.calibration.stereo[1])
    image = np.full((480, 640, 3), 200, np.uint8)
    rectified = view.rectify_image(Side.LEFT, image)
    assert rectified.shape == image.shape
    assert rectified[240, 320].tolist() == [200, 200, 200]


def test_unknown_pair_is_a_calibration_error(sample) -> None:
    session, _, _ = sample
    with pytest.raises(CalibrationError, match="no stereo pair 3"):
        RectifiedPairView.from_calibration(3, session.calibration.stereo[1])
