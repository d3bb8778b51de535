"""Correspondences: the epipolar row, the disparity's sign and range, the third view."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import Blob, CameraDetections
from handle_app.core.stereo.correspondence import match_pair
from handle_app.core.stereo.parameters import StereoParameters
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.stereo.working_volume import rig_volume
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.transforms import invert_rigid, transform_points
from helpers.stereo_scenes import ScenePoint, film, synth_stereo_rig

RIG = thesis_rig()


@pytest.fixture(scope="module")
def rig() -> StereoRig:
    return synth_stereo_rig()


def rect_left_to_ref(rig: StereoRig, pair: int, points_rect: np.ndarray) -> np.ndarray:
    return transform_points(rig.pair(pair).rect_left2ref, points_rect)


def same_row_points(rig: StereoRig, pair: int, *, dx: float, dz: float) -> np.ndarray:
    """(2, 3) reference-frame points whose images share one rectified row of ``pair``."""
    a = np.array([-30.0, 20.0, 620.0])
    b = np.array([a[0] + dx, a[1] * (a[2] + dz) / a[2], a[2] + dz])  # same y/z: same row
    return rect_left_to_ref(rig, pair, np.stack([a, b]))


def right_pixel_at_disparity(
    rig: StereoRig, pair: int, point_ref: np.ndarray, disparity: float
) -> np.ndarray:
    """The right camera's distorted pixel on ``point_ref``'s rectified row at ``disparity``."""
    geometry = rig.pair(pair)
    ref2rect_left = invert_rigid(geometry.rect_left2ref)
    x, y, z = transform_points(ref2rect_left, point_ref.reshape(1, 3))[0]
    f = geometry.focal
    x_right = x / z - disparity / f  # rectified right normalised x
    rect_right = np.array([x_right * 600.0, y / z * 600.0, 600.0])
    right = rect_right @ geometry.R2  # R2^T applied: right camera frame
    ref2right = rig.pair_view(pair, geometry.right_camera).ref2cam
    ref = transform_points(invert_rigid(ref2right), right.reshape(1, 3))
    return RIG.camera(geometry.right_camera).project(ref)[0]


def two_camera_detections(
    left_pixel: np.ndarray, right_pixel: np.ndarray, pair: int
) -> dict[int, CameraDetections]:
    cameras = (1, 2) if pair == 1 else (2, 3)
    detections = {c: CameraDetections(c) for c in cameras}
    for camera, pixel in zip(cameras, (left_pixel, right_pixel), strict=True):
        detections[camera].blobs["red"] = [Blob(pixel, 30.0, 1.0, "red")]
    return detections


@pytest.mark.parametrize("pair", [1, 2])
def test_wrong_sign_disparity_is_rejected(rig: StereoRig, pair: int) -> None:
    point = np.array([-200.0, -15.0, 600.0])
    left_camera = rig.pair(pair).left_camera
    left_pixel = RIG.camera(left_camera).project(point.reshape(1, 3))[0]
    right_true = RIG.camera(left_camera + 1).project(point.reshape(1, 3))[0]
    control = reconstruct(two_camera_detections(left_pixel, right_true, pair), rig)
    assert len(control.per_pair[pair]) == 1  # the right partner is found ...
    wrong = right_pixel_at_disparity(rig, pair, point, -20.0)
    result = reconstruct(two_camera_detections(left_pixel, wrong, pair), rig)
    assert result.per_pair[pair] == []  # ... the same row at a negative disparity is not
    assert result.points == []


@pytest.mark.parametrize("stated", [None, (300.0, 1200.0)])
def test_disparity_outside_the_working_volume_is_rejected(
    rig: StereoRig, stated: tuple[float, float] | None
) -> None:
    """The window is the rig's own (derived from where two cameras see) or the stated one."""
    point = np.array([10.0, -15.0, 600.0])
    parameters = StereoParameters(depth_range_mm=stated)
    depths = stated or rig_volume(rig, 3.0).pair_depths[1]
    low, high = rig.pair(1).disparity_bounds(depths)
    left_pixel = RIG.camera(1).project(point.reshape(1, 3))[0]
    for disparity, kept in ((low * 0.8, False), (low * 1.2, True), (high * 0.9, True), (high * 1.1, False)):
        right = right_pixel_at_disparity(rig, 1, point, disparity)
        if not (0 <= right[0] < 640 and 0 <= right[1] < 480):
            continue  # the derived window's near end lies outside camera 2's image
        result = reconstruct(
            two_camera_detections(left_pixel, right, 1),
            rig,
            parameters=parameters,
            marker_radii_mm=(3.0, 7.5),
        )
        assert len(result.per_pair[1]) == int(kept), disparity


def test_row_tolerance_bounds_the_epipolar_residual(rig: StereoRig) -> None:
    point = np.array([10.0, -15.0, 600.0])
    left = RIG.camera(1).project(point.reshape(1, 3))[0]
    right = RIG.camera(2).project(point.reshape(1, 3))[0]
    near = reconstruct(two_camera_detections(left, right + np.array([0.0, 1.5]), 1), rig)
    far = reconstruct(two_camera_detections(left, right + np.array([0.0, 3.0]), 1), rig)
    assert len(near.per_pair[1]) == 1
    assert far.per_pair[1] == []
    wide = reconstruct(
        two_camera_detections(left, right + np.array([0.0, 3.0]), 1),
        rig,
        parameters=StereoParameters(row_tolerance_px=4.0),
    )
    assert len(wide.per_pair[1]) == 1


@pytest.mark.parametrize("pair", [1, 2])
def test_markers_on_one_row_are_told_apart_by_the_third_view(rig: StereoRig, pair: int) -> None:
    # B lies in A's forbidden zone: the ordering constraint alone would choose wrongly
    centres = same_row_points(rig, pair, dx=40.0, dz=-150.0)
    points = [ScenePoint(c, "blue") for c in centres]
    detections, truth = film(points)
    geometry = rig.pair(pair)
    third = detections[rig.third_camera(pair)]
    matches = match_pair(
        rig,
        pair,
        detections[geometry.left_camera],
        detections[geometry.right_camera],
        third,
        parameters=StereoParameters(),
        depth_range=rig_volume(rig, None).pair_depths[pair],
    )
    assert matches.candidates == 4  # each left blob could be either right blob
    assert len(matches.points) == 2
    for point in matches.points:
        marker = {truth[(camera, "blue", index)] for camera, index in point.blobs.items()}
        assert len(marker) == 1
        np.testing.assert_allclose(point.position, centres[marker.pop()], atol=1e-6)


def test_without_the_third_view_the_ordering_decides(rig: StereoRig) -> None:
    centres = same_row_points(rig, 1, dx=70.0, dz=20.0)
    detections, truth = film([ScenePoint(c, "green") for c in centres], cameras=(1, 2))
    result = reconstruct(detections, rig)
    assert len(result.per_pair[1]) == 2
    for point in result.per_pair[1]:
        marker = {truth[(camera, "green", index)] for camera, index in point.blobs.items()}
        assert len(marker) == 1
        np.testing.assert_allclose(point.position, centres[marker.pop()], atol=1e-6)


def test_an_undecidable_match_is_left_out_not_guessed(rig: StereoRig) -> None:
    centres = same_row_points(rig, 1, dx=70.0, dz=20.0)
    # camera 1 sees only A, camera 2 sees both, camera 3 is missing: A_left fits both
    points = [ScenePoint(centres[0], "green", cameras=(1, 2)), ScenePoint(centres[1], "green", cameras=(2,))]
    detections, _ = film(points, cameras=(1, 2))
    result = reconstruct(detections, rig)
    assert result.per_pair[1] == []
    assert result.ambiguous[1] == 1
    # with camera 3 seeing A, the third view decides
    points[0] = ScenePoint(centres[0], "green", cameras=(1, 2, 3))
    detections, _ = film(points)
    result = reconstruct(detections, rig)
    assert result.ambiguous[1] == 0
    (point,) = result.per_pair[1]
    np.testing.assert_allclose(point.position, centres[0], atol=1e-6)


def test_colours_and_decided_kinds_are_matched_separately(rig: StereoRig) -> None:
    centres = same_row_points(rig, 1, dx=70.0, dz=20.0)
    from handle_app.core.imaging.blobs import MarkerKind

    points = [
        ScenePoint(centres[0], "yellow", MarkerKind.FINGER),
        ScenePoint(centres[1], "yellow", MarkerKind.WRIST),
    ]
    detections, _ = film(points, cameras=(1, 2))
    result = reconstruct(detections, rig)
    kinds = sorted(p.kind for p in result.per_pair[1])
    assert kinds == sorted([MarkerKind.FINGER, MarkerKind.WRIST])
    by_kind = {p.kind: p for p in result.per_pair[1]}
    np.testing.assert_allclose(by_kind[MarkerKind.FINGER].position, centres[0], atol=1e-6)
    np.testing.assert_allclose(by_kind[MarkerKind.WRIST].position, centres[1], atol=1e-6)
