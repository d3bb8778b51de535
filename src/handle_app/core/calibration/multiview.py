"""Three-camera joint refinement with OpenCV 5's ``cv2.calibrateMultiview``.

Input: the kept board views of both pairs (pair 1 views seen by cameras 1 and 2,
pair 2 views by cameras 2 and 3) and start intrinsics per camera; camera 2 gets one
set of intrinsics, calibrated from all its views of both pairs. ``calibrateMultiview``
(``CALIB_USE_INTRINSIC_GUESS``) keeps those intrinsics and refines every camera's pose
relative to camera 1 over all views at once; the pair transforms follow from the
poses, so the two pairs agree on camera 2 by construction.

Two quirks of OpenCV 5.1 are handled here:

- it normalises the board points by their *squared* largest distance, so a board in
  millimetres shrinks below its collinearity guard ("Pattern points are collinear!");
  the points are passed in metres and translations scaled back to millimetres;
- it raises ``cv2.error`` on input it dislikes; that is a failed result, not a crash.

The result is a value (:class:`MultiviewResult`) saying whether it succeeded; the rig
calibration keeps the pairwise result when it did not.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from handle_app.core.calibration.camera import IntrinsicsOptions, calibrate_camera
from handle_app.core.errors import CalibrationError
from handle_app.core.session.stereo import StereoCalibration

MM_PER_METRE = 1000.0


@dataclass(eq=False)
class MultiviewResult:
    """What the three-camera refinement gave.

    Attributes:
        pairs: pair id (1, 2) -> the refined pair, empty when it failed.
        rms: overall reprojection RMS reported by OpenCV, pixels.
        problem: why it failed ("" when it succeeded).
    """

    pairs: dict[int, StereoCalibration] = field(default_factory=dict)
    rms: float = float("nan")
    problem: str = ""

    @property
    def ok(self) -> bool:
        """True when both pairs were refined."""
        return not self.problem and set(self.pairs) == {1, 2}


def _invert(a2b: np.ndarray) -> np.ndarray:
    b2a = np.eye(4)
    b2a[:3, :3] = a2b[:3, :3].T
    b2a[:3, 3] = -a2b[:3, :3].T @ a2b[:3, 3]
    return b2a


def refine_rig(
    object_points: np.ndarray,
    pair_views: dict[int, tuple[list[np.ndarray], list[np.ndarray]]],
    start: dict[int, tuple[np.ndarray, np.ndarray]],
    image_size: tuple[int, int],
    *,
    options: IntrinsicsOptions | None = None,
) -> MultiviewResult:
    """Refine the three cameras' poses jointly.

    Args:
        object_points: (N, 3) board corners, board frame, mm.
        pair_views: pair id -> (left corners, right corners), V arrays (N, 2) each,
            the kept views of that pair in agreeing corner order.
        start: camera 1 and 3 -> (K (3, 3), D (5,)) start intrinsics; camera 2 is
            calibrated here from the views of both pairs.
        image_size: (width, height) of every camera.
    """
    options = options or IntrinsicsOptions()
    views_1 = pair_views[1]
    views_2 = pair_views[2]
    n1, n2 = len(views_1[0]), len(views_2[0])
    frames = n1 + n2
    n = len(object_points)
    blank = np.full((n, 2), -1.0, np.float32)
    image_points: list[list[np.ndarray]] = [[blank] * frames for _ in range(3)]
    mask = np.zeros((3, frames), np.uint8)
    for k in range(n1):
        image_points[0][k], image_points[1][k] = (
            np.asarray(p, np.float32) for p in (views_1[0][k], views_1[1][k])
        )
        mask[0, k] = mask[1, k] = 1
    for k in range(n2):
        image_points[1][n1 + k], image_points[2][n1 + k] = (
            np.asarray(p, np.float32) for p in (views_2[0][k], views_2[1][k])
        )
        mask[1, n1 + k] = mask[2, n1 + k] = 1
    try:
        middle = calibrate_camera(object_points, [*views_1[1], *views_2[0]], image_size, options=options)
    except CalibrationError as error:
        return MultiviewResult(problem=f"camera 2 could not be calibrated from both pairs' views: {error}")
    Ks = [np.array(start[1][0], np.float64), middle.K.copy(), np.array(start[3][0], np.float64)]
    Ds = [np.asarray(d, np.float64).reshape(1, 5).copy() for d in (start[1][1], middle.D, start[3][1])]
    objects = [np.asarray(object_points, np.float32) / MM_PER_METRE] * frames
    flags_intrinsics = np.full((3, 1), options.flags(), np.int32)
    try:
        rms, Ks_out, Ds_out, Rs, Ts = cv2.calibrateMultiview(
            objects,
            image_points,
            [image_size] * 3,
            mask,
            np.zeros((3, 1), np.uint8),  # CALIB_MODEL_PINHOLE for all three
            Ks,
            Ds,
            [],  # Rs, Ts: outputs (relative to camera 1)
            [],
            flagsForIntrinsics=flags_intrinsics,
            flags=cv2.CALIB_USE_INTRINSIC_GUESS,
        )
    except cv2.error as exc:
        return MultiviewResult(problem=f"cv2.calibrateMultiview failed: {exc.err}")
    if not np.isfinite(rms):
        return MultiviewResult(problem="cv2.calibrateMultiview returned a non-finite RMS")
    cam1_to: list[np.ndarray] = []
    for R_out, T_out in zip(Rs, Ts, strict=True):
        R = np.asarray(R_out, np.float64)
        rotation = cv2.Rodrigues(R.reshape(3))[0] if R.size == 3 else R.reshape(3, 3)
        transform = np.eye(4)
        transform[:3, :3] = rotation
        transform[:3, 3] = np.asarray(T_out, np.float64).reshape(3) * MM_PER_METRE
        cam1_to.append(transform)
    K_out = [np.asarray(k, np.float64).reshape(3, 3) for k in Ks_out]
    D_out = [np.asarray(d, np.float64).ravel()[:5] for d in Ds_out]
    left2right = {1: cam1_to[1] @ _invert(cam1_to[0]), 2: cam1_to[2] @ _invert(cam1_to[1])}
    pairs = {}
    for pair, (a, b) in ((1, (0, 1)), (2, (1, 2))):
        transform = left2right[pair]
        try:
            pairs[pair] = StereoCalibration(
                image_size=image_size,
                K_left=K_out[a],
                D_left=D_out[a],
                K_right=K_out[b],
                D_right=D_out[b],
                R=transform[:3, :3],
                T=transform[:3, 3],
                rms=float(rms),
            )
        except (ValueError, TypeError) as exc:  # pragma: no cover - shapes are checked above
            return MultiviewResult(problem=f"cv2.calibrateMultiview returned unusable matrices: {exc}")
    return MultiviewResult(pairs=pairs, rms=float(rms))
