"""Display rectification tables at full and reduced size, against the camera model and a resampled image."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import ImageError
from handle_app.core.session import Session
from handle_app.core.stereo.projection import RectifiedPairView
from handle_app.core.stereo.rectification import PairGeometry, Side
from handle_app.core.stereo.rectification_maps import (
    RectificationMaps,
    reduced_size,
    reduction_matrix,
)

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"
FIXED_POINT_PX = 1.0 / 32.0  # CV_16SC2 tables hold 1/32 pixel


@pytest.fixture(scope="module")
def geometries() -> dict[int, PairGeometry]:
    stereo = Session.open(SAMPLE).calibration.stereo
    return {pair: PairGeometry.from_calibration(pair, stereo[pair]) for pair in (1, 2)}


def _float_maps(maps: RectificationMaps) -> np.ndarray:
    map_x, map_y = cv2.convertMaps(maps.map1, maps.map2, cv2.CV_32FC1)
    return np.stack([map_x, map_y], axis=-1).astype(np.float64)  # (H, W, 2)


@pytest.mark.parametrize("reduction", [1, 2, 4])
@pytest.mark.parametrize("side", list(Side))
@pytest.mark.parametrize("pair", [1, 2])
def test_tables_follow_the_camera_model(geometries, pair: int, side: Side, reduction: int) -> None:
    geometry = geometries[pair]
    maps = RectificationMaps.from_geometry(geometry, side, reduction=reduction)
    width, height = geometry.image_size
    assert maps.size == (width // reduction, height // reduction)
    assert maps.map1.shape[:2] == (height // reduction, width // reduction)
    table = _float_maps(maps)
    # oracle: each reduced rectified pixel as a full-size rectified pixel, back-projected
    # through the rectified camera and projected through the lens with OpenCV
    rng = np.random.default_rng(pair * 10 + reduction)
    rows = rng.integers(0, height // reduction, 200)
    cols = rng.integers(0, width // reduction, 200)
    s = float(reduction)
    full_rect = np.stack([s * cols + (s - 1) / 2, s * rows + (s - 1) / 2], axis=-1)  # (N, 2)
    c = geometry.calibration
    K, D, R, P = (
        (c.K_left, c.D_left, geometry.R1, geometry.P1)
        if side is Side.LEFT
        else (c.K_right, c.D_right, geometry.R2, geometry.P2)
    )
    rays_rect = np.linalg.solve(P[:, :3], np.column_stack([full_rect, np.ones(len(full_rect))]).T).T
    rays_cam = rays_rect @ R  # R maps camera -> rectified; rows: R^T x
    pixels, _ = cv2.projectPoints(rays_cam, np.zeros(3), np.zeros(3), K, D)
    expected_full = pixels.reshape(-1, 2)
    expected_reduced = (expected_full - (s - 1) / 2) / s
    inside = np.all((expected_reduced > 0) & (expected_reduced < np.array(maps.size) - 1), axis=1)
    assert inside.sum() > 50
    np.testing.assert_allclose(
        table[rows, cols][inside], expected_reduced[inside], atol=FIXED_POINT_PX + 1e-3
    )


def test_full_size_tables_are_the_display_rectification(geometries) -> None:
    geometry = geometries[1]
    view = RectifiedPairView.from_calibration(1, geometry.calibration)
    rng = np.random.default_rng(3)
    image = rng.integers(0, 255, (480, 640, 3), dtype=np.uint8)
    for side in Side:
        maps = RectificationMaps.from_geometry(geometry, side)
        np.testing.assert_array_equal(maps.apply(image), view.rectify_image(side, image))


@pytest.mark.parametrize("side", list(Side))
def test_reduced_rectified_image_is_the_full_one_resampled(geometries, side: Side) -> None:
    geometry = geometries[2]
    width, height = geometry.image_size
    # a smooth picture whose gradient would show a half-pixel misalignment
    y, x = np.mgrid[0:height, 0:width].astype(np.float64)
    picture = 127 + 60 * np.sin(x / 23.0) * np.cos(y / 31.0) + 0.1 * x
    full = np.clip(picture, 0, 255).astype(np.uint8)
    half = cv2.resize(full, (width // 2, height // 2), interpolation=cv2.INTER_AREA)
    rectified_full = RectificationMaps.from_geometry(geometry, side).apply(full)
    expected = cv2.resize(rectified_full, (width // 2, height // 2), interpolation=cv2.INTER_AREA)
    rectified_half = RectificationMaps.from_geometry(geometry, side, reduction=2).apply(half)
    valid = (expected > 0) & (rectified_half > 0)
    valid[:4], valid[-4:], valid[:, :4], valid[:, -4:] = False, False, False, False
    difference = np.abs(rectified_half.astype(int) - expected.astype(int))[valid]
    assert valid.sum() > 0.5 * valid.size
    assert difference.mean() < 1.0  # a half-pixel shift of this picture averages about 1.4 levels
    shifted = RectificationMaps.from_geometry(geometry, side, reduction=2).apply(np.roll(half, 1, axis=1))
    assert np.abs(shifted.astype(int) - expected.astype(int))[valid].mean() > difference.mean()


def test_reduction_matrix_maps_pixel_centres() -> None:
    A = reduction_matrix(2)
    # full-size pixels 0 and 1 make reduced pixel 0: its centre is full-size 0.5
    np.testing.assert_allclose(A @ np.array([0.5, 0.5, 1.0]), [0.0, 0.0, 1.0])
    np.testing.assert_allclose(reduction_matrix(1), np.eye(3))
    assert reduced_size((640, 480), 2) == (320, 240)
    assert reduced_size((641, 481), 2) == (321, 241)


def test_bad_reduction_is_refused(geometries) -> None:
    with pytest.raises(ValueError, match="reduction 3"):
        RectificationMaps.from_geometry(geometries[1], Side.LEFT, reduction=3)


def test_image_of_another_size_is_refused(geometries) -> None:
    maps = RectificationMaps.from_geometry(geometries[1], Side.RIGHT, reduction=2)
    with pytest.raises(ImageError, match=r"cam_2/000004.jpg: the image is 640x480 .* expects 320x240"):
        maps.apply(np.zeros((480, 640, 3), np.uint8), label="cam_2/000004.jpg")
