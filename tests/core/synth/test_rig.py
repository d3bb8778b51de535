"""The thesis rig (tables 6.5-6.8), its camera model and the exact lens inversion."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import SynthError
from handle_app.core.session.stereo import read_stereo
from handle_app.core.synth.rig import (
    CAMERA_2_INTRINSICS,
    PAIR1_OM,
    PAIR1_T,
    PAIR2_OM,
    PAIR2_T,
    CameraModel,
    Rig,
    subsample_offsets,
    thesis_rig,
    undistort_normalized,
    write_rig,
)


@pytest.fixture(scope="module")
def rig() -> Rig:
    return thesis_rig()


def _closest_point_of_axes(a: CameraModel, b: CameraModel) -> np.ndarray:
    """Midpoint of the shortest segment between two cameras' optical axes (reference frame)."""
    pa, da, pb, db = a.optical_centre, a.optical_axis, b.optical_centre, b.optical_axis
    w = pa - pb
    A = np.array([[da @ da, -da @ db], [da @ db, -db @ db]])
    s, t = np.linalg.solve(A, [-(w @ da), -(w @ db)])
    return 0.5 * ((pa + s * da) + (pb + t * db))


def test_baselines_are_the_thesis_values(rig: Rig) -> None:
    # Thesis 6.2 / figure 5.2: 331.0562 mm and 331.7844 mm. Only true with the
    # rotation vectors read as radians (they are the toolbox's Rodrigues ``om``).
    assert rig.stereo_pair(1).baseline == pytest.approx(331.0562, abs=0.01)
    assert rig.stereo_pair(2).baseline == pytest.approx(331.7844, abs=0.01)


def test_cameras_converge_about_660_mm_in_front_of_camera_2(rig: Rig) -> None:
    point = rig.convergence_point()
    assert point[2] == pytest.approx(660.0, abs=40.0)
    assert np.hypot(point[0], point[1]) < 20.0
    for a, b in ((rig.camera(1), rig.camera(2)), (rig.camera(2), rig.camera(3))):
        assert _closest_point_of_axes(a, b)[2] == pytest.approx(660.0, abs=40.0)


def test_camera_numbering_left_middle_right(rig: Rig) -> None:
    xs = [rig.camera(n).optical_centre[0] for n in (1, 2, 3)]
    assert xs[0] < -300.0 and xs[1] == 0.0 and xs[2] > 300.0
    np.testing.assert_array_equal(rig.camera(2).ref2cam, np.eye(4))
    # Both side cameras look inwards, towards the middle.
    assert rig.camera(1).optical_axis[0] > 0.4
    assert rig.camera(3).optical_axis[0] < -0.4


def test_stereo_pairs_are_the_tables_transforms(rig: Rig) -> None:
    for pair, om, T in ((1, PAIR1_OM, PAIR1_T), (2, PAIR2_OM, PAIR2_T)):
        calibration = rig.stereo_pair(pair)
        R, _ = cv2.Rodrigues(np.array(om))
        np.testing.assert_allclose(calibration.R, R, atol=1e-12)
        np.testing.assert_allclose(calibration.T, T, atol=1e-9)
        assert calibration.image_size == (640, 480)


def test_both_pairs_carry_the_one_camera_2(rig: Rig) -> None:
    p1, p2 = rig.stereo_pair(1), rig.stereo_pair(2)
    np.testing.assert_array_equal(p1.K_right, p2.K_left)
    np.testing.assert_array_equal(p1.D_right, p2.D_left)
    np.testing.assert_array_equal(p1.K_right, CAMERA_2_INTRINSICS.camera_matrix())
    assert p1.K_right[0, 0] == 542.04782  # table 6.7, pair 2's left camera


def test_written_files_describe_the_rendered_cameras(rig: Rig, tmp_path: Path) -> None:
    paths = write_rig(tmp_path / "thesis_rig")
    assert [p.name for p in paths] == ["p1_stereo.xml", "p2_stereo.xml"]
    rng = np.random.default_rng(3)
    points_ref = rng.uniform((-150, -120, 500), (150, 120, 800), size=(50, 3))
    for pair, path in enumerate(paths, start=1):
        calibration = read_stereo(path)
        left, right = rig.camera(pair), rig.camera(pair + 1)
        # Points in the pair's left frame, projected with the file's values only.
        points_left = left.to_camera(points_ref)
        uv_left, _ = cv2.projectPoints(
            points_left, np.zeros(3), np.zeros(3), calibration.K_left, calibration.D_left
        )
        rvec, _ = cv2.Rodrigues(calibration.R)
        uv_right, _ = cv2.projectPoints(
            points_left, rvec, calibration.T, calibration.K_right, calibration.D_right
        )
        np.testing.assert_allclose(uv_left.reshape(-1, 2), left.project(points_ref), atol=1e-9)
        np.testing.assert_allclose(uv_right.reshape(-1, 2), right.project(points_ref), atol=1e-9)


def test_numpy_distortion_matches_opencv(rig: Rig) -> None:
    rng = np.random.default_rng(4)
    points = rng.uniform((-400, -300, 400), (400, 300, 900), size=(200, 3))
    for camera in rig.cameras:
        cam = camera.to_camera(points)
        ours = camera.normalized_to_pixels(cam[:, :2] / cam[:, 2:])
        np.testing.assert_allclose(ours, camera.project(points), atol=1e-9)


def test_pixel_grid_rays_reproject_onto_their_sub_samples(rig: Rig) -> None:
    camera = rig.camera(1)
    rays = camera.subsample_rays(4)  # (H, W, 16, 2) float32
    assert rays.shape == (480, 640, 16, 2)
    assert not rays.flags.writeable
    assert np.shares_memory(camera.subsample_rays(4), rays)  # cached
    grid = np.stack(np.meshgrid(np.arange(640.0), np.arange(480.0)), axis=-1)[:, :, None, :]
    expected = grid + subsample_offsets(4)
    error = np.abs(camera.normalized_to_pixels(rays.astype(np.float64)) - expected)
    assert error.max() < 1e-3
    # The independent oracle: cv2.projectPoints on a sample of the rays.
    rng = np.random.default_rng(5)
    rows, cols, subs = rng.integers(0, 480, 2000), rng.integers(0, 640, 2000), rng.integers(0, 16, 2000)
    xy = rays[rows, cols, subs].astype(np.float64)
    uv, _ = cv2.projectPoints(np.c_[xy, np.ones(len(xy))], np.zeros(3), np.zeros(3), camera.K, camera.D)
    assert np.abs(uv.reshape(-1, 2) - expected[rows, cols, subs]).max() < 1e-3


def test_subsample_offsets_tile_the_pixel() -> None:
    offsets = subsample_offsets(4)
    assert offsets.shape == (16, 2)
    np.testing.assert_allclose(offsets.mean(axis=0), 0.0, atol=1e-15)
    assert offsets.min() == -0.375 and offsets.max() == 0.375
    np.testing.assert_array_equal(subsample_offsets(1), [[0.0, 0.0]])
    with pytest.raises(SynthError):
        subsample_offsets(0)


def test_undistortion_that_cannot_converge_is_an_error() -> None:
    # x (1 - 1.5 r^2) never exceeds 0.314: there is no ray for a distorted 0.5.
    with pytest.raises(SynthError, match="did not converge"):
        undistort_normalized(np.array([[0.5, 0.0]]), np.array([-1.5, 0.0, 0.0, 0.0, 0.0]))


def test_bad_camera_and_pair_numbers(rig: Rig) -> None:
    with pytest.raises(SynthError, match="no camera 4"):
        rig.camera(4)
    with pytest.raises(SynthError, match="no stereo pair 3"):
        rig.stereo_pair(3)
    skew = np.eye(4)
    skew[0, 1] = 0.5
    with pytest.raises(SynthError, match="not a rigid"):
        CameraModel(1, np.eye(3), np.zeros(5), (640, 480), skew)
