"""Single-camera calibration on exact projections, and the lens-model check."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.camera import (
    IntrinsicsOptions,
    calibrate_camera,
    distortion_problems,
    view_errors,
)
from handle_app.core.calibration.checkerboard import BoardSpec
from handle_app.core.errors import CalibrationError
from handle_app.core.synth.rig import thesis_rig

BOARD = BoardSpec(9, 6, 25.0)


def _views(n: int, noise: float, seed: int = 0) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Board corners projected by camera 2 of the thesis rig from ``n`` random poses."""
    camera = thesis_rig().camera(2)
    rng = np.random.default_rng(seed)
    views: list[np.ndarray] = []
    obj = BOARD.object_points().astype(np.float64)
    while len(views) < n:
        rvec = np.radians(rng.uniform(-30, 30, 3))
        tvec = np.array([rng.uniform(-150, 50), rng.uniform(-100, 20), rng.uniform(450, 800)])
        pixels, _ = cv2.projectPoints(obj, rvec, tvec, camera.K, camera.D)
        pixels = pixels.reshape(-1, 2)
        if np.all((pixels > 10) & (pixels < np.array([630, 470]))):
            views.append((pixels + rng.normal(0.0, noise, pixels.shape)).astype(np.float32))
    return views, camera.K, camera.D


def test_exact_projections_give_the_camera_back() -> None:
    views, K, D = _views(12, noise=0.0)
    result = calibrate_camera(BOARD.object_points(), views, (640, 480))
    np.testing.assert_allclose(result.K, K, atol=0.05)
    np.testing.assert_allclose(result.D, D, atol=1e-3)
    assert result.rms < 0.01
    assert result.view_errors.shape == (12,) and result.board2cam.shape == (12, 4, 4)
    errors = view_errors(BOARD.object_points(), views[0], result.board2cam[0], result.K, result.D)
    assert errors.shape == (54,) and errors.max() < 0.05


def test_noisy_projections_meet_the_targets() -> None:
    views, K, _ = _views(20, noise=0.1)
    result = calibrate_camera(BOARD.object_points(), views, (640, 480))
    np.testing.assert_array_less(np.abs(np.diag(result.K)[:2] / np.diag(K)[:2] - 1.0), 0.005)
    np.testing.assert_array_less(np.abs(result.K[:2, 2] - K[:2, 2]), 2.0)
    assert result.D[4] == 0.0  # k3 held at zero by default
    with_k3 = calibrate_camera(
        BOARD.object_points(), views, (640, 480), options=IntrinsicsOptions(estimate_k3=True)
    )
    assert with_k3.D[4] != 0.0


def test_too_few_views() -> None:
    views, _, _ = _views(2, noise=0.0)
    with pytest.raises(CalibrationError, match="at least 3 board views"):
        calibrate_camera(BOARD.object_points(), views, (640, 480))


def test_thesis_lenses_pass_the_lens_check() -> None:
    rig = thesis_rig()
    for number in (1, 2, 3):
        camera = rig.camera(number)
        assert distortion_problems(camera.K, camera.D, (640, 480), f"camera {number}") == []


def test_a_folding_lens_model_is_refused() -> None:
    K = thesis_rig().camera(2).K
    problems = distortion_problems(K, np.array([-0.9, 0.0, 0.0, 0.0, 0.0]), (640, 480), "left camera")
    assert len(problems) == 1 and "folds back inside the image" in problems[0]
    wild_k3 = distortion_problems(K, np.array([-0.1, 0.15, 0.0, 0.0, -3.0]), (640, 480), "left camera")
    assert wild_k3


def test_principal_point_outside_the_image() -> None:
    K = thesis_rig().camera(2).K.copy()
    K[0, 2] = 700.0
    problems = distortion_problems(K, np.zeros(5), (640, 480), "right camera")
    assert any("principal point (700.0" in p for p in problems)
