"""One camera's intrinsics from checkerboard views: Zhang's method (thesis 3.2.4).

OpenCV's ``calibrateCamera`` estimates the camera matrix and the distortion
``k1 k2 p1 p2 [k3]`` (thesis 3.2.1, 3.2.2); ``k3`` is held at zero unless asked for,
as the Bouguet toolbox does by default: a sixth-order term fitted to views that do
not reach the image corners is what made OpenCV's results unstable for the thesis
(5.2.3). The result is checked for that failure: :func:`distortion_problems` refuses a
radial model that folds back inside the image (a more distorted image after
undistortion).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.errors import CalibrationError

TERM_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)


@dataclass(frozen=True)
class IntrinsicsOptions:
    """How a camera is modelled.

    Attributes:
        estimate_k3: fit the sixth-order radial term (default: k3 = 0).
        fix_aspect_ratio: fx / fy held at 1 (default: both estimated).
        zero_tangential: p1 = p2 = 0 (default: estimated).
    """

    estimate_k3: bool = False
    fix_aspect_ratio: bool = False
    zero_tangential: bool = False

    def flags(self) -> int:
        """OpenCV calibration flags for these options."""
        flags = 0
        if not self.estimate_k3:
            flags |= cv2.CALIB_FIX_K3
        if self.fix_aspect_ratio:
            flags |= cv2.CALIB_FIX_ASPECT_RATIO
        if self.zero_tangential:
            flags |= cv2.CALIB_ZERO_TANGENT_DIST
        return flags


@dataclass(frozen=True, eq=False)
class CameraCalibration:
    """Intrinsics of one camera and its board poses.

    Attributes:
        K: (3, 3) camera matrix.
        D: (5,) distortion ``k1 k2 p1 p2 k3``.
        rms: reprojection RMS over all corners, pixels.
        view_errors: (V,) reprojection RMS of each view, pixels.
        board2cam: (V, 4, 4) each view's board pose in the camera frame (mm).
    """

    K: np.ndarray
    D: np.ndarray
    rms: float
    view_errors: np.ndarray
    board2cam: np.ndarray


def pose_matrix(rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    """(4, 4) rigid transform of a Rodrigues (3,) rotation and a (3,) translation."""
    transform = np.eye(4)
    transform[:3, :3] = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64).reshape(3))[0]
    transform[:3, 3] = np.asarray(tvec, dtype=np.float64).reshape(3)
    return transform


def calibrate_camera(
    object_points: np.ndarray,
    image_points: list[np.ndarray],
    image_size: tuple[int, int],
    *,
    options: IntrinsicsOptions | None = None,
) -> CameraCalibration:
    """Zhang's calibration of one camera.

    Args:
        object_points: (N, 3) board corners in the board frame, mm.
        image_points: V arrays (N, 2) of detected corners, one per view.
        image_size: (width, height) in pixels.

    Raises:
        CalibrationError: fewer than 3 views, or OpenCV fails to converge.
    """
    options = options or IntrinsicsOptions()
    if len(image_points) < 3:
        raise CalibrationError(
            f"a camera needs at least 3 board views to be calibrated, got {len(image_points)}"
        )
    objects = [np.asarray(object_points, np.float32).reshape(-1, 3)] * len(image_points)
    images = [np.asarray(p, np.float32).reshape(-1, 2) for p in image_points]
    try:
        rms, K, D, rvecs, tvecs, _, _, per_view = cv2.calibrateCameraExtended(
            objects, images, image_size, np.eye(3), np.zeros(5), flags=options.flags(), criteria=TERM_CRITERIA
        )
    except cv2.error as exc:
        raise CalibrationError(f"OpenCV could not calibrate the camera: {exc.err}") from None
    board2cam = np.stack([pose_matrix(r, t) for r, t in zip(rvecs, tvecs, strict=True)])
    D = np.asarray(D, dtype=np.float64).ravel()
    D5 = np.zeros(5)
    D5[: min(5, D.size)] = D[:5]
    return CameraCalibration(
        K=np.asarray(K, dtype=np.float64),
        D=D5,
        rms=float(rms),
        view_errors=np.asarray(per_view, dtype=np.float64).ravel(),
        board2cam=board2cam,
    )


def view_errors(
    object_points: np.ndarray, image_points: np.ndarray, board2cam: np.ndarray, K: np.ndarray, D: np.ndarray
) -> np.ndarray:
    """(N,) pixel distances between (N, 2) detected corners and the (N, 3) board corners
    projected with pose (4, 4) ``board2cam`` and intrinsics K, D."""
    rvec = cv2.Rodrigues(board2cam[:3, :3])[0]
    projected, _ = cv2.projectPoints(
        np.asarray(object_points, np.float64).reshape(-1, 3), rvec, board2cam[:3, 3], K, D
    )
    return np.linalg.norm(projected.reshape(-1, 2) - np.asarray(image_points).reshape(-1, 2), axis=1)


def image_corner_radius(K: np.ndarray, image_size: tuple[int, int]) -> float:
    """Largest distorted normalised radius of the four image corners under K."""
    width, height = image_size
    corners = np.array([[0.0, 0.0], [width - 1.0, 0.0], [0.0, height - 1.0], [width - 1.0, height - 1.0]])
    x = (corners[:, 0] - K[0, 2]) / K[0, 0]
    y = (corners[:, 1] - K[1, 2]) / K[1, 1]
    return float(np.sqrt(x * x + y * y).max())


def distortion_problems(K: np.ndarray, D: np.ndarray, image_size: tuple[int, int], label: str) -> list[str]:
    """What makes a lens model unusable over the image; empty when it is fine.

    The radial map ``r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6)`` must rise from the
    centre out to beyond the image corners (where it turns, undistortion folds and
    points near the border land in the wrong place: thesis 5.2.3). The principal point
    must lie inside the image.
    """
    problems = []
    width, height = image_size
    cx, cy = float(K[0, 2]), float(K[1, 2])
    if not (0.0 <= cx < width and 0.0 <= cy < height):
        problems.append(f"{label}: principal point ({cx:.1f}, {cy:.1f}) lies outside the image")
    k1, k2, k3 = float(D[0]), float(D[1]), float(D[4])
    # undistorted radius reaching the image corners: grow until the distorted radius passes them
    reach = 1.25 * image_corner_radius(K, image_size)
    r = np.linspace(0.0, 2.0 * reach, 2000)
    r2 = r * r
    distorted = r * (1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2)
    slope = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2 + 7.0 * k3 * r2 * r2 * r2
    inside = np.nonzero(distorted >= reach)[0]
    end = int(inside[0]) if inside.size else len(r)
    if inside.size == 0 or np.any(slope[:end] <= 0.0):
        problems.append(
            f"{label}: the radial distortion (k1 {k1:.4f}, k2 {k2:.4f}, k3 {k3:.4f}) folds back inside "
            "the image; take views that reach the image corners, or do not estimate k3"
        )
    return problems
