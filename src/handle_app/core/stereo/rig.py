"""The calibrated three-camera rig as the stereo stage uses it: three rectified pairs.

:class:`StereoRig` holds the pairs' :class:`PairGeometry` and a :class:`CameraView`
of every camera in the reference frame (camera 2) for projecting 3D points with the
full lens model: the third-view check and reprojection errors. Besides the two
calibrated pairs (1: cameras 1 and 2, 2: cameras 2 and 3) it rectifies the outer
pair 3 (cameras 1 and 3), whose transform is the two pairs' composed
(:func:`outer_pair`): ``X_3 = R_2 (R_1 X_1 + T_1) + T_2``, so a marker camera 2 does
not see is still reconstructed from the other two.

Camera 2 is calibrated twice, as pair 1's right and pair 2's left camera, with
slightly different intrinsics. A pair's own points are projected with that pair's
values (:meth:`StereoRig.pair_view`); where one camera 2 is needed for the whole rig
(merged points) it is pair 2's left camera (:meth:`StereoRig.view`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from handle_app.core.errors import CalibrationError
from handle_app.core.session.calibration_index import PAIR_CAMERAS
from handle_app.core.session.calibration_set import CalibrationSet
from handle_app.core.session.session import Session
from handle_app.core.session.stereo import StereoCalibration
from handle_app.core.stereo.rectification import PairGeometry
from handle_app.core.transforms import invert_rigid, transform_points

CAMERAS = (1, 2, 3)
OUTER_PAIR = 3
"""The pair of cameras 1 and 3, composed from the calibrated pairs 1 and 2."""
RIG_PAIRS: dict[int, tuple[int, int]] = {**PAIR_CAMERAS, OUTER_PAIR: (1, 3)}
"""Every pair of the rig: id -> (left camera, right camera)."""


def outer_pair(first: StereoCalibration, second: StereoCalibration) -> StereoCalibration:
    """Cameras 1 and 3 as one stereo pair: pair 1's camera 1, pair 2's camera 3 and the
    two transforms composed (``X_3 = R_2 (R_1 X_1 + T_1) + T_2``).

    Its RMS, where both pairs have one, is the two added in quadrature (the errors of
    both calibrations enter it). The image size is pair 1's (a session checks that its
    cameras record the size their pairs were calibrated for: ``Session.open``).
    """
    rms = None
    if first.rms is not None and second.rms is not None:
        rms = float(np.hypot(first.rms, second.rms))
    return StereoCalibration(
        image_size=first.image_size,
        K_left=first.K_left,
        D_left=first.D_left,
        K_right=second.K_right,
        D_right=second.D_right,
        R=second.R @ first.R,
        T=second.R @ first.T + second.T,
        rms=rms,
    )


@dataclass(frozen=True, eq=False)
class CameraView:
    """One calibrated camera placed in the reference frame.

    Attributes:
        camera: 1, 2 or 3.
        K: (3, 3) camera matrix.
        D: (5,) distortion ``k1 k2 p1 p2 k3``.
        ref2cam: (4, 4) reference frame to this camera's frame.
        image_size: (width, height) in pixels.
        normalized_bounds: ``(x_min, x_max, y_min, y_max)`` of the undistorted
            normalised coordinates of the image border (the field of view).
        focal: ``0.5 (fx + fy)`` px, the focal length a marker's image size scales with.
        depth_row, depth_offset: (3,) the third row of ``ref2cam``'s rotation and its
            translation's z: a reference-frame point's depth in this camera is
            ``depth_row @ p + depth_offset`` (:meth:`depth`); ``depth_coefficients``
            is ``depth_row`` as plain floats.
    """

    camera: int
    K: np.ndarray
    D: np.ndarray
    ref2cam: np.ndarray
    image_size: tuple[int, int]
    normalized_bounds: tuple[float, float, float, float] = field(init=False)
    focal: float = field(init=False, repr=False)
    depth_row: np.ndarray = field(init=False, repr=False)
    depth_offset: float = field(init=False, repr=False)
    depth_coefficients: tuple[float, float, float] = field(init=False, repr=False)
    _rvec: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        width, height = self.image_size
        us = np.linspace(-0.5, width - 0.5, 64)
        vs = np.linspace(-0.5, height - 0.5, 48)
        border = np.concatenate(
            [
                np.stack([us, np.full_like(us, vs[0])], axis=-1),
                np.stack([us, np.full_like(us, vs[-1])], axis=-1),
                np.stack([np.full_like(vs, us[0]), vs], axis=-1),
                np.stack([np.full_like(vs, us[-1]), vs], axis=-1),
            ]
        )
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
        xy = cv2.undistortPoints(border.reshape(-1, 1, 2), self.K, self.D, criteria=criteria).reshape(-1, 2)
        bounds = (float(xy[:, 0].min()), float(xy[:, 0].max()), float(xy[:, 1].min()), float(xy[:, 1].max()))
        object.__setattr__(self, "normalized_bounds", bounds)
        rvec, _ = cv2.Rodrigues(self.ref2cam[:3, :3])
        object.__setattr__(self, "_rvec", rvec)
        # per-point constants of the stereo stage, read once (numpy scalars cost a call each)
        object.__setattr__(self, "focal", float(0.5 * (self.K[0, 0] + self.K[1, 1])))
        object.__setattr__(self, "depth_row", np.array(self.ref2cam[2, :3], dtype=np.float64))
        object.__setattr__(self, "depth_offset", float(self.ref2cam[2, 3]))
        a, b, c = self.depth_row.tolist()
        object.__setattr__(self, "depth_coefficients", (a, b, c))

    def depth(self, position: np.ndarray) -> float:
        """The depth (mm) of a (3,) reference-frame point in this camera's frame:
        ``depth_row @ position + depth_offset`` on plain floats (the same products and
        sums in the same order as numpy's dot of two 3-vectors, without its call)."""
        x, y, z = position.tolist()
        a, b, c = self.depth_coefficients
        return a * x + b * y + c * z + self.depth_offset

    def image_radius(self, position: np.ndarray, radius_mm: float) -> float:
        """The image radius (px) of a sphere of ``radius_mm`` at the (3,) reference-frame
        ``position``: ``f R / Z`` (:attr:`focal`, :meth:`depth`)."""
        return self.focal * radius_mm / max(self.depth(position), 1e-6)

    def project(self, points_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project reference-frame points with the full lens model (``cv2.projectPoints``).

        Args:
            points_ref: (N, 3) mm in the reference frame.

        Returns:
            ``(pixels, in_view)``: (N, 2) distorted pixel coordinates and (N,) whether
            the point lies in front of the camera and inside its field of view (the
            lens polynomial folds far-off points back into the image; those are
            ``False``).
        """
        points_ref = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        if len(points_ref) == 0:
            return np.zeros((0, 2)), np.zeros(0, dtype=bool)
        points_cam = transform_points(self.ref2cam, points_ref)
        z = points_cam[:, 2]
        in_front = z > 1e-6
        safe_z = np.where(in_front, z, 1.0)
        x, y = points_cam[:, 0] / safe_z, points_cam[:, 1] / safe_z
        x_min, x_max, y_min, y_max = self.normalized_bounds
        in_view = in_front & (x >= x_min) & (x <= x_max) & (y >= y_min) & (y <= y_max)
        pixels, _ = cv2.projectPoints(
            points_ref.reshape(-1, 1, 3), self._rvec, self.ref2cam[:3, 3], self.K, self.D
        )
        return np.asarray(pixels, dtype=np.float64).reshape(-1, 2), in_view

    def pixels(self, points_ref: np.ndarray) -> np.ndarray:
        """(N, 2) distorted pixel coordinates of (N, 3) mm reference-frame points: the
        pixels of :meth:`project` without its field-of-view test."""
        points_ref = np.asarray(points_ref, dtype=np.float64).reshape(-1, 3)
        if len(points_ref) == 0:
            return np.zeros((0, 2))
        pixels, _ = cv2.projectPoints(
            points_ref.reshape(-1, 1, 3), self._rvec, self.ref2cam[:3, 3], self.K, self.D
        )
        return np.asarray(pixels, dtype=np.float64).reshape(-1, 2)

    def inside_image(self, pixels: np.ndarray, *, margin: float = 0.0) -> np.ndarray:
        """(N,) whether (N, 2) pixel coordinates lie ``margin`` pixels or more inside the image."""
        width, height = self.image_size
        u, v = pixels[:, 0], pixels[:, 1]
        return (
            (u >= -0.5 + margin)
            & (u <= width - 0.5 - margin)
            & (v >= -0.5 + margin)
            & (v <= height - 0.5 - margin)
        )


@dataclass(frozen=True, eq=False)
class StereoRig:
    """The rig's stereo pairs, rectified, and every camera in the reference frame.

    Attributes:
        pairs: pair id (1, 2 and, where composed, 3) -> its geometry.
        merge_thresholds: (x, y, z) mm per-axis merge thresholds (thesis 3.6).
    """

    pairs: dict[int, PairGeometry]
    merge_thresholds: tuple[float, float, float]
    _views: dict[tuple[int, int], CameraView] = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if not {1, 2} <= set(self.pairs) <= set(RIG_PAIRS):
            raise CalibrationError(
                f"the rig needs stereo pairs 1 and 2; it has {sorted(self.pairs) or 'none'}"
            )
        if any(not t > 0 for t in self.merge_thresholds):
            raise CalibrationError(f"merge thresholds {self.merge_thresholds} must be positive millimetres")
        for pair_id, geometry in self.pairs.items():
            c = geometry.calibration
            ref2left = invert_rigid(geometry.left2ref)
            ref2right = c.left2right @ ref2left
            self._views[(pair_id, geometry.left_camera)] = CameraView(
                geometry.left_camera, c.K_left, c.D_left, ref2left, c.image_size
            )
            self._views[(pair_id, geometry.right_camera)] = CameraView(
                geometry.right_camera, c.K_right, c.D_right, ref2right, c.image_size
            )

    @classmethod
    def from_calibration(cls, calibration: CalibrationSet) -> StereoRig:
        """Rectify both pairs of a session's calibration (a session's own calibration is
        checked against its cameras' image sizes when it is opened: :meth:`Session.open`).

        Args:
            calibration: the calibration set (``p1_stereo.xml``, ``p2_stereo.xml`` and
                calibration.xml's merge thresholds).

        Raises:
            CalibrationError: a pair is missing or cannot be rectified.
        """
        pairs: dict[int, StereoCalibration] = {}
        for pair_id in PAIR_CAMERAS:
            if pair_id not in calibration.stereo:
                raise CalibrationError(f"the calibration has no stereo pair {pair_id}; calibrate it first")
            pairs[pair_id] = calibration.stereo[pair_id]
        return cls.from_pairs(pairs, merge_thresholds=calibration.index.merge_thresholds)

    @classmethod
    def from_session(cls, session: Session) -> StereoRig:
        """The rig of an opened session (whose pairs were calibrated for its cameras' size)."""
        return cls.from_calibration(session.calibration)

    @classmethod
    def from_pairs(
        cls, pairs: dict[int, StereoCalibration], *, merge_thresholds: tuple[float, float, float]
    ) -> StereoRig:
        """Rectify the two pairs' calibrations; pair 3 is composed from them (:func:`outer_pair`).

        Args:
            pairs: pair id (1, 2) -> its calibration.
            merge_thresholds: (x, y, z) mm (calibration.xml's, thesis 3.6).
        """
        geometries = {
            pair_id: PairGeometry.from_calibration(pair_id, stereo) for pair_id, stereo in pairs.items()
        }
        if 1 in pairs and 2 in pairs:
            geometries[OUTER_PAIR] = PairGeometry.from_calibration(
                OUTER_PAIR,
                outer_pair(pairs[1], pairs[2]),
                cameras=RIG_PAIRS[OUTER_PAIR],
                left2ref=geometries[1].left2ref,
            )
        x, y, z = (float(t) for t in merge_thresholds)
        return cls(geometries, (x, y, z))

    def pair(self, pair_id: int) -> PairGeometry:
        """Pair 1, 2 or 3."""
        return self.pairs[pair_id]

    def pair_view(self, pair_id: int, camera: int) -> CameraView:
        """Camera ``camera`` of pair ``pair_id`` with that pair's calibration."""
        return self._views[(pair_id, camera)]

    def view(self, camera: int) -> CameraView:
        """Camera 1 (pair 1), 2 (pair 2's left) or 3 (pair 2)."""
        return self._views[(1, 1)] if camera == 1 else self._views[(2, camera)]

    def third_camera(self, pair_id: int) -> int:
        """The camera that is not in pair ``pair_id``: 3 for pair 1, 1 for pair 2, 2 for pair 3."""
        (camera,) = set(CAMERAS) - set(RIG_PAIRS[pair_id])
        return camera
