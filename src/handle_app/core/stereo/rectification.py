"""One stereo pair's rectified geometry: rectify blob centroids, not images (thesis 3.4).

:class:`PairGeometry` is built once per pair from its :class:`StereoCalibration` with
``cv2.stereoRectify`` (Bouguet's method, thesis 3.4). The thesis warped whole images
(21 ms a frame set, table 6.2); here only the centroids the image stage found are
rectified, with ``cv2.undistortPoints(points, K, D, R=R1, P=P1)``.

Frames:

- ``left``/``right``: the pair's OpenCV camera frames (mm); ``X_right = R X_left + T``.
- ``rect_left``/``rect_right``: the rectified frames, ``X_rect_left = R1 X_left``.
  Both share the rectified camera matrix; a point's two images lie on the same row.
- ``ref``: the reference frame, camera 2's camera frame. Pair 1's left camera is
  camera 1 (``X_ref = R X_left + T``: its right camera is camera 2); pair 2's left
  camera is camera 2 itself.

Rectified pixel coordinates of a point ``X = (x, y, z)`` in the ``rect_left`` frame:
``u_l = f x / z + cx_l``, ``u_r = f (x + b) / z + cx_r``, ``v = f_y y / z + cy`` where
``b = P2[0, 3] / f`` (negative for a right camera on the right). The disparity
``d = (u_l - cx_l) - (u_r - cx_r) = -f b / z`` is positive in front of the pair.

Triangulation of a rectified pair is closed-form: its epipolar lines are the image
rows, so the Hartley-Sturm correction (the least squared image displacement putting
both points on one epipolar line) moves both to the mean of their two rows and keeps
their columns, and the corrected pair's point is ``z = -f b / d``, ``x = (u_l - cx_l)
z / f``, ``y = (v - cy) z / f_y``. This is what ``cv2.correctMatches`` and
``cv2.triangulatePoints`` compute for these matrices (to ~1e-12 px and mm), without
their per-call cost. A pair whose rectified matrices do not have that form (never
after ``cv2.stereoRectify`` with ``CALIB_ZERO_DISPARITY``) is triangulated by OpenCV.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import cv2
import numpy as np

from handle_app.core.errors import CalibrationError
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.session.stereo import StereoCalibration
from handle_app.core.transforms import rigid, transform_points

HORIZONTAL_BASELINE_RATIO = 0.5
"""A pair is rectified horizontally; its baseline's vertical part must be below this share."""


class Side(IntEnum):
    """One camera of a stereo pair."""

    LEFT = 0
    RIGHT = 1


def fundamental_from_projections(P1: np.ndarray, P2: np.ndarray) -> np.ndarray:
    """(3, 3) F with ``x2^T F x1 = 0`` for two (3, 4) projection matrices (HZ eq. 9.1).

    ``F = [e2]_x P2 P1^+`` with ``e2 = P2 C1``, ``C1`` the first camera's centre.
    """
    _, _, vt = np.linalg.svd(P1)
    C1 = vt[-1]  # (4,) null vector of P1
    e2 = P2 @ C1
    e2_cross = np.array([[0.0, -e2[2], e2[1]], [e2[2], 0.0, -e2[0]], [-e2[1], e2[0], 0.0]])
    F = e2_cross @ P2 @ np.linalg.pinv(P1)
    return F / np.linalg.norm(F)


def rectified_pair_is_row_aligned(P1: np.ndarray, P2: np.ndarray) -> bool:
    """Whether (3, 4) ``P1``, ``P2`` are a row-aligned rectified pair, as
    ``cv2.stereoRectify`` makes them: ``P1 = [[f, 0, cx1, 0], [0, fy, cy, 0], [0, 0, 1, 0]]``
    and ``P2`` the same but ``cx2`` and ``P2[0, 3] = f b != 0``: a point's two images
    lie on one row, and the closed-form triangulation applies (module doc)."""
    P1 = np.asarray(P1, dtype=np.float64)
    P2 = np.asarray(P2, dtype=np.float64)
    if P1.shape != (3, 4) or P2.shape != (3, 4) or not (np.all(np.isfinite(P1)) and np.all(np.isfinite(P2))):
        return False
    shared = [(0, 0), (0, 1), (1, 0), (1, 1), (1, 2), (1, 3), (2, 0), (2, 1), (2, 2), (2, 3)]
    same_rows = all(P1[i, j] == P2[i, j] for i, j in shared)
    zeros = all(P1[i, j] == 0.0 for i, j in ((0, 1), (0, 3), (1, 0), (1, 3), (2, 0), (2, 1), (2, 3)))
    return bool(
        same_rows and zeros and P1[2, 2] == 1.0 and P1[0, 0] != 0.0 and P1[1, 1] != 0.0 and P2[0, 3] != 0.0
    )


@dataclass(frozen=True, eq=False)
class PairGeometry:
    """A stereo pair's rectification and the transforms around it.

    Attributes:
        pair: 1 or 2.
        left_camera, right_camera: camera numbers (pair 1: 1 and 2; pair 2: 2 and 3).
        calibration: the pair's calibration.
        R1, R2: (3, 3) ``left -> rect_left`` and ``right -> rect_right`` rotations.
        P1, P2: (3, 4) projection matrices of the rectified cameras, in ``rect_left``.
        F: (3, 3) fundamental matrix of the rectified pair, ``x_r^T F x_l = 0``.
        left2ref: (4, 4) the pair's left camera frame to the reference frame.
        rect_left2ref: (4, 4) the rectified left frame to the reference frame.
    """

    pair: int
    left_camera: int
    right_camera: int
    calibration: StereoCalibration
    R1: np.ndarray
    R2: np.ndarray
    P1: np.ndarray
    P2: np.ndarray
    F: np.ndarray
    left2ref: np.ndarray
    rect_left2ref: np.ndarray
    _row_aligned: bool = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_row_aligned", rectified_pair_is_row_aligned(self.P1, self.P2))

    @classmethod
    def from_calibration(
        cls,
        pair: int,
        calibration: StereoCalibration,
        *,
        cameras: tuple[int, int] | None = None,
        left2ref: np.ndarray | None = None,
    ) -> PairGeometry:
        """Rectify pair ``pair`` with ``cv2.stereoRectify``.

        Args:
            pair: 1 or 2 (a calibrated pair), or another id with ``cameras`` and
                ``left2ref`` given (pair 3 = cameras 1 and 3, composed by the rig).
            calibration: the pair's calibration.
            cameras: (left, right) camera numbers; None: the calibrated pair's.
            left2ref: (4, 4) the left camera frame to the reference frame; None: the
                calibrated pair's (pair 1: its own transform; pair 2: identity).

        Raises:
            CalibrationError: ``pair`` is not 1 or 2 and ``cameras`` is not given, or
                the baseline is not mainly horizontal (the rig's cameras stand side by side).
        """
        if cameras is None or left2ref is None:
            if pair not in PAIR_CAMERAS:
                raise CalibrationError(f"there is no stereo pair {pair}; pairs are 1 and 2")
            cameras = PAIR_CAMERAS[pair]
            # Pair 1: camera 1 -> camera 2 is the pair's own transform; pair 2's left is camera 2.
            left2ref = calibration.left2right if pair == 1 else np.eye(4)
        left_camera, right_camera = cameras
        c = calibration
        try:
            R1, R2, P1, P2, _Q, _roi1, _roi2 = cv2.stereoRectify(
                c.K_left,
                c.D_left,
                c.K_right,
                c.D_right,
                c.image_size,
                c.R,
                c.T.reshape(3, 1),
                flags=cv2.CALIB_ZERO_DISPARITY,
                alpha=-1,
            )
        except cv2.error as exc:
            raise CalibrationError(f"stereo pair {pair}: OpenCV cannot rectify it ({exc})") from None
        R1, R2, P1, P2 = (np.asarray(m, dtype=np.float64) for m in (R1, R2, P1, P2))
        if not (np.all(np.isfinite(P1)) and np.all(np.isfinite(P2))):
            raise CalibrationError(f"stereo pair {pair}: rectification is degenerate; recalibrate the pair")
        if abs(P2[1, 3]) > HORIZONTAL_BASELINE_RATIO * abs(P2[0, 3]):
            raise CalibrationError(
                f"stereo pair {pair}: the cameras stand one above the other "
                f"(T = {c.T.round(1).tolist()} mm); "
                "handle-app needs side-by-side pairs, left camera first"
            )
        rect_left2left = rigid(R1.T, np.zeros(3))
        return cls(
            pair=pair,
            left_camera=left_camera,
            right_camera=right_camera,
            calibration=c,
            R1=R1,
            R2=R2,
            P1=P1,
            P2=P2,
            F=fundamental_from_projections(P1, P2),
            left2ref=left2ref,
            rect_left2ref=left2ref @ rect_left2left,
        )

    @property
    def focal(self) -> float:
        """Rectified focal length in pixels (x)."""
        return float(self.P1[0, 0])

    @property
    def baseline_term(self) -> float:
        """``P2[0, 3] = f b`` (pixels times mm; negative for a right camera on the right)."""
        return float(self.P2[0, 3])

    @property
    def image_size(self) -> tuple[int, int]:
        """(width, height) of the images the calibration belongs to."""
        return self.calibration.image_size

    def camera(self, side: Side) -> int:
        """The camera number of ``side``."""
        return self.left_camera if side is Side.LEFT else self.right_camera

    def rectify(self, side: Side, pixels: np.ndarray) -> np.ndarray:
        """Distorted pixel coordinates of one camera to rectified pixel coordinates.

        Args:
            side: which camera of the pair the pixels belong to.
            pixels: (N, 2) distorted image coordinates (as recorded).

        Returns:
            (N, 2) rectified pixel coordinates (``P1``/``P2`` images).
        """
        pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        if len(pixels) == 0:
            return np.zeros((0, 2))
        c = self.calibration
        if side is Side.LEFT:
            K, D, R, P = c.K_left, c.D_left, self.R1, self.P1
        else:
            K, D, R, P = c.K_right, c.D_right, self.R2, self.P2
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
        out = cv2.undistortPoints(pixels.reshape(-1, 1, 2), K, D, R=R, P=P, criteria=criteria)
        return np.asarray(out, dtype=np.float64).reshape(-1, 2)

    def disparity(self, rect_left: np.ndarray, rect_right: np.ndarray) -> np.ndarray:
        """(N,) disparities ``(u_l - cx_l) - (u_r - cx_r)`` of (N, 2) rectified point pairs."""
        return (rect_left[..., 0] - self.P1[0, 2]) - (rect_right[..., 0] - self.P2[0, 2])

    def disparity_bounds(self, depth_range: tuple[float, float]) -> tuple[float, float]:
        """The disparities (px) of points with rectified depth ``z`` in ``depth_range`` (mm).

        ``d = -f b / z`` (``b = P2[0, 3] / f``): the far end gives the smaller bound.
        """
        near, far = depth_range
        fb = -self.baseline_term
        return (fb / far, fb / near) if fb > 0 else (fb / near, fb / far)

    def triangulate(self, rect_left: np.ndarray, rect_right: np.ndarray) -> Triangulation:
        """Hartley-Sturm correction, then linear triangulation (thesis 3.5, 3.6).

        Args:
            rect_left, rect_right: (N, 2) corresponding rectified pixel coordinates.

        Returns:
            The corrected points, the 3D points in ``rect_left`` and ``ref`` and each
            point's rectified reprojection error.
        """
        rect_left = np.asarray(rect_left, dtype=np.float64).reshape(-1, 2)
        rect_right = np.asarray(rect_right, dtype=np.float64).reshape(-1, 2)
        n = len(rect_left)
        if n == 0:
            empty = np.zeros((0, 3))
            return Triangulation(np.zeros((0, 2)), np.zeros((0, 2)), empty, empty, np.zeros(0))
        if self._row_aligned:
            disparity = self.disparity(rect_left, rect_right)
            if np.all(np.isfinite(disparity) & (disparity != 0.0)):
                return self._triangulate_rows(rect_left, rect_right, disparity)
        return self._triangulate_general(rect_left, rect_right)

    def _triangulate_rows(
        self, rect_left: np.ndarray, rect_right: np.ndarray, disparity: np.ndarray
    ) -> Triangulation:
        """Closed-form :meth:`triangulate` of a row-aligned pair (module doc); (N, 2)
        rectified points and their (N,) non-zero disparities."""
        rows = 0.5 * (rect_left[:, 1] + rect_right[:, 1])  # (N,) the optimal common row
        corrected_left = rect_left.copy()
        corrected_left[:, 1] = rows
        corrected_right = rect_right.copy()
        corrected_right[:, 1] = rows
        P1 = self.P1
        z = -self.P2[0, 3] / disparity
        points_rect = np.empty((len(rows), 3))
        points_rect[:, 0] = (rect_left[:, 0] - P1[0, 2]) * z / P1[0, 0]
        points_rect[:, 1] = (rows - P1[1, 2]) * z / P1[1, 1]
        points_rect[:, 2] = z
        return Triangulation(
            corrected_left=corrected_left,
            corrected_right=corrected_right,
            points_rect_left=points_rect,
            points_ref=transform_points(self.rect_left2ref, points_rect),
            # both points moved half their row difference; the columns are kept
            reprojection_error=0.5 * np.abs(rect_left[:, 1] - rect_right[:, 1]),
        )

    def _triangulate_general(self, rect_left: np.ndarray, rect_right: np.ndarray) -> Triangulation:
        """:meth:`triangulate` with ``cv2.correctMatches`` and ``cv2.triangulatePoints``."""
        n = len(rect_left)
        corrected_left, corrected_right = cv2.correctMatches(
            self.F, rect_left.reshape(1, -1, 2), rect_right.reshape(1, -1, 2)
        )
        corrected_left = np.asarray(corrected_left, dtype=np.float64).reshape(-1, 2)
        corrected_right = np.asarray(corrected_right, dtype=np.float64).reshape(-1, 2)
        homogeneous = cv2.triangulatePoints(self.P1, self.P2, corrected_left.T, corrected_right.T)  # (4, N)
        homogeneous = np.asarray(homogeneous, dtype=np.float64)
        points_rect = (homogeneous[:3] / homogeneous[3]).T  # (N, 3)
        errors = np.zeros(n)
        for P, observed in ((self.P1, rect_left), (self.P2, rect_right)):
            projected = homogeneous.T @ P.T  # (N, 3)
            projected = projected[:, :2] / projected[:, 2:3]
            errors += np.sum((projected - observed) ** 2, axis=1)
        return Triangulation(
            corrected_left=corrected_left,
            corrected_right=corrected_right,
            points_rect_left=points_rect,
            points_ref=transform_points(self.rect_left2ref, points_rect),
            reprojection_error=np.sqrt(errors / 2.0),
        )


@dataclass(frozen=True, eq=False)
class Triangulation:
    """Triangulated correspondences of one pair.

    Attributes:
        corrected_left, corrected_right: (N, 2) rectified points after the
            Hartley-Sturm correction (exactly on one row each).
        points_rect_left: (N, 3) mm in the rectified left frame.
        points_ref: (N, 3) mm in the reference frame (camera 2).
        reprojection_error: (N,) RMS over both rectified images of the distance (px)
            between the observed points and the 3D point's projections.
    """

    corrected_left: np.ndarray
    corrected_right: np.ndarray
    points_rect_left: np.ndarray
    points_ref: np.ndarray
    reprojection_error: np.ndarray
