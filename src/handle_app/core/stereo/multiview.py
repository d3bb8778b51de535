"""Triangulation from several views: least-squares reprojection refinement (HZ 12.2, 18.1).

A marker all three cameras see is placed where its projections fall closest to its
three blob centroids: Gauss-Newton on the reprojection residuals in undistorted
pixels (each camera's normalised coordinates times its focal length), started from
the pairs' points, for all points at once. The lens distortion is taken out of the
observations once (``cv2.undistortPoints``), so each step is a pinhole projection.
"""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from handle_app.core.stereo.rig import CameraView

ITERATIONS = 2
"""Gauss-Newton steps: the pairs' points start within a fraction of a millimetre, and
each step squares the remaining error."""


def undistorted(view: CameraView, pixels: np.ndarray) -> np.ndarray:
    """(N, 2) distorted pixels of ``view`` to (N, 2) undistorted normalised coordinates."""
    pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if len(pixels) == 0:
        return np.zeros((0, 2))
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
    out = cv2.undistortPoints(pixels.reshape(-1, 1, 2), view.K, view.D, criteria=criteria)
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


def refine_points(
    start: np.ndarray, views: Sequence[CameraView], observations: Sequence[np.ndarray]
) -> np.ndarray:
    """Least-squares points seen by every one of ``views``.

    Args:
        start: (N, 3) mm, reference frame, the starting points.
        views: the cameras (two or more).
        observations: per view, (N, 2) undistorted normalised coordinates of each point
            (:func:`undistorted`).

    Returns:
        (N, 3) mm, reference frame: the points minimising the sum of squared
        undistorted pixel residuals over the views.
    """
    points = np.array(start, dtype=np.float64).reshape(-1, 3)
    if len(points) == 0:
        return points
    # all views at once, (V, N, ...) arrays: each view's numbers are the same products
    # and quotients as one view's arrays would give (the 3x3 products stay 3x3 products)
    rotations = np.stack([view.ref2cam[:3, :3] for view in views])  # (V, 3, 3)
    rotations_t = rotations.transpose(0, 2, 1)
    translations = np.stack([view.ref2cam[:3, 3] for view in views])[:, None, :]  # (V, 1, 3)
    rows_xy, row_z = rotations[:, None, :2, :], rotations[:, None, 2:3, :]  # R[0:2], R[2]
    focals = np.array([view.focal for view in views])[:, None]  # (V, 1)
    observed = np.stack([np.asarray(o, dtype=np.float64).reshape(-1, 2) for o in observations])  # (V, N, 2)
    damping = 1e-9 * np.eye(3)
    for _ in range(ITERATIONS):
        camera = points @ rotations_t + translations  # (V, N, 3)
        z = np.where(np.abs(camera[..., 2]) > 1e-9, camera[..., 2], 1e-9)  # (V, N)
        projected = camera[..., :2] / z[..., None]  # (V, N, 2)
        residual = focals[..., None] * (projected - observed)  # (V, N, 2)
        # d(x, y)/dX = (R[0:2] - (x, y) R[2]) / z, scaled by the focal length: (V, N, 2, 3)
        jacobian = (rows_xy - projected[..., None] * row_z) * (focals / z)[..., None, None]
        jacobian_t = jacobian.transpose(0, 1, 3, 2)
        products = np.matmul(jacobian_t, jacobian)  # (V, N, 3, 3)
        gradients = np.matmul(jacobian_t, residual[..., None])[..., 0]  # (V, N, 3)
        normal = np.zeros((len(points), 3, 3))
        gradient = np.zeros((len(points), 3))
        for v in range(len(views)):  # summed view by view, in order
            normal += products[v]
            gradient += gradients[v]
        points = points - np.linalg.solve(normal + damping, gradient[:, :, None])[:, :, 0]
    return points
    # per view, what the steps share: R^T, t, R's first two rows and its third, the focal length
    constants = [
        (
            view.ref2cam[:3, :3].T,
            view.ref2cam[:3, 3],
            view.ref2cam[None, :2, :3],
            view.ref2cam[None, 2:3, :3],
            view.focal,
            observed,
        )
        for view, observed in zip(views, observations, strict=True)
    ]
    damping = 1e-9 * np.eye(3)
    for _ in range(ITERATIONS):
        normal = np.zeros((len(points), 3, 3))
        gradient = np.zeros((len(points), 3))
        for rotation_t, translation, rows_xy, row_z, focal, observed in constants:
            camera = points @ rotation_t + translation  # (N, 3)
            z = np.where(np.abs(camera[:, 2]) > 1e-9, camera[:, 2], 1e-9)
            projected = camera[:, :2] / z[:, None]  # (N, 2)
            residual = focal * (projected - observed)  # (N, 2)
            # d(x, y)/dX = (R[0:2] - (x, y) R[2]) / z, scaled by the focal length: (N, 2, 3)
            jacobian = (rows_xy - projected[:, :, None] * row_z) * (focal / z)[:, None, None]
            jacobian_t = jacobian.transpose(0, 2, 1)
            normal += np.matmul(jacobian_t, jacobian)
            gradient += np.matmul(jacobian_t, residual[:, :, None])[:, :, 0]
        points = points - np.linalg.solve(normal + damping, gradient[:, :, None])[:, :, 0]
    return points
