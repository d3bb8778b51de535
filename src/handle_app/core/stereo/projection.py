"""Project 3D results (reference frame, mm) into the recorded and the rectified images.

For display: the viewer draws a frame set's output markers over its images by
projecting them with the calibration, so it never computes results of its own.

Frames: ``ref`` is camera 2's OpenCV camera frame. Camera 1 is pair 1's left
camera (``X_ref = R_1 X_cam1 + T_1``), camera 3 is pair 2's right camera
(``X_cam3 = R_2 X_ref + T_2``). Camera 2's intrinsics are taken from pair 1 (its
right camera); ``Session.check()`` warns where pair 2 disagrees.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.session.stereo import StereoCalibration
from handle_app.core.stereo.rectification import PairGeometry, Side
from handle_app.core.transforms import invert_rigid, transform_points

MIN_DEPTH_MM = 1.0
"""Points closer to a camera's image plane than this (or behind it) do not project."""


@dataclass(frozen=True, eq=False)
class CameraProjection:
    """One camera's lens and pose, for projecting reference-frame points into its image.

    Attributes:
        camera: 1, 2 or 3.
        K: (3, 3) camera matrix. D: (5,) distortion ``k1 k2 p1 p2 k3``.
        ref2cam: (4, 4) reference frame to this camera's frame.
        image_size: (width, height) in pixels.
    """

    camera: int
    K: np.ndarray
    D: np.ndarray
    ref2cam: np.ndarray
    image_size: tuple[int, int]

    def project(self, points_ref: np.ndarray) -> np.ndarray:
        """(N, 3) mm reference-frame points to (N, 2) distorted pixel coordinates.

        Points behind the camera (depth below ``MIN_DEPTH_MM``) are NaN.
        """
        points_ref = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        if len(points_ref) == 0:
            return np.zeros((0, 2))
        points_cam = transform_points(self.ref2cam, points_ref)  # (N, 3)
        pixels, _ = cv2.projectPoints(points_cam, np.zeros(3), np.zeros(3), self.K, self.D)
        pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        pixels[points_cam[:, 2] < MIN_DEPTH_MM] = np.nan
        return pixels


def camera_projections(calibration: CalibrationSet) -> dict[int, CameraProjection]:
    """Cameras 1, 2 and 3 of the rig, from the session's two stereo pairs."""
    pair1, pair2 = calibration.stereo[1], calibration.stereo[2]
    cam1_2ref = pair1.left2right  # camera 1 -> camera 2 (ref)
    return {
        1: CameraProjection(1, pair1.K_left, pair1.D_left, invert_rigid(cam1_2ref), pair1.image_size),
        2: CameraProjection(2, pair1.K_right, pair1.D_right, np.eye(4), pair1.image_size),
        3: CameraProjection(3, pair2.K_right, pair2.D_right, pair2.left2right, pair2.image_size),
    }


@dataclass(frozen=True, eq=False)
class RectifiedPairView:
    """One stereo pair rectified for display: image warping maps and point projection.

    The rectification is the pipeline's (:class:`PairGeometry`), so a marker's two
    images lie on one row: the epipolar line is the row through it.

    Attributes:
        geometry: the pair's rectification.
        maps: side -> the two ``cv2.remap`` maps (``CV_16SC2`` and its fraction table).
    """

    geometry: PairGeometry
    maps: dict[Side, tuple[np.ndarray, np.ndarray]]

    @classmethod
    def from_calibration(cls, pair: int, calibration: StereoCalibration) -> RectifiedPairView:
        """Rectify pair ``pair`` (1 or 2).

        Raises:
            CalibrationError: the pair cannot be rectified (see :class:`PairGeometry`).
        """
        geometry = PairGeometry.from_calibration(pair, calibration)
        c = calibration
        maps = {
            Side.LEFT: cv2.initUndistortRectifyMap(
                c.K_left, c.D_left, geometry.R1, geometry.P1, c.image_size, cv2.CV_16SC2
            ),
            Side.RIGHT: cv2.initUndistortRectifyMap(
                c.K_right, c.D_right, geometry.R2, geometry.P2, c.image_size, cv2.CV_16SC2
            ),
        }
        return cls(geometry=geometry, maps={s: (m[0], m[1]) for s, m in maps.items()})

    @property
    def pair(self) -> int:
        """1 or 2."""
        return self.geometry.pair

    def camera(self, side: Side) -> int:
        """The camera number of ``side``."""
        return self.geometry.camera(side)

    def rectify_image(self, side: Side, image: np.ndarray) -> np.ndarray:
        """(H, W[, C]) recorded image of ``side``'s camera to its rectified image (same shape)."""
        map1, map2 = self.maps[side]
        return cv2.remap(image, map1, map2, cv2.INTER_LINEAR)

    def project(self, side: Side, points_ref: np.ndarray) -> np.ndarray:
        """(N, 3) mm reference-frame points to (N, 2) rectified pixels of ``side``'s image.

        Points behind the rectified cameras are NaN.
        """
        points_ref = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        if len(points_ref) == 0:
            return np.zeros((0, 2))
        points_rect = transform_points(invert_rigid(self.geometry.rect_left2ref), points_ref)  # (N, 3)
        P = self.geometry.P1 if side is Side.LEFT else self.geometry.P2  # both act on rect_left
        homogeneous = np.hstack([points_rect, np.ones((len(points_rect), 1))]) @ P.T  # (N, 3)
        with np.errstate(divide="ignore", invalid="ignore"):
            pixels = homogeneous[:, :2] / homogeneous[:, 2:3]
        pixels[points_rect[:, 2] < MIN_DEPTH_MM] = np.nan
        return pixels
