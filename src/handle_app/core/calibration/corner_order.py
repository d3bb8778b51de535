"""Agreeing corner order between the two images of a stereo view.

A detector can list the same board's corners from another start corner in one camera
than in the other (the grid is symmetric under a half turn). ``stereoCalibrate`` then
pairs different physical corners, reports an RMS of tens of pixels and no error.

The check: every view gives, from its two board poses (``board2left`` and
``board2right``, solved with each camera's intrinsics), an estimate of the pair's
transform ``left2right = board2right @ inv(board2left)``. Views with the corners in
the same order agree on it; a view listed from another start corner gives a transform
turned by about the board's symmetry. The consensus is the estimate most other views
agree with; a disagreeing view is re-listed in each symmetric order of the board and
kept if one agrees, else dropped with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from handle_app.core.calibration.camera import pose_matrix

ROTATION_TOLERANCE_DEG = 10.0
TRANSLATION_TOLERANCE = 0.25
"""Agreement of two views' translations, as a fraction of the consensus baseline."""


def rotation_angle_deg(R: np.ndarray) -> float:
    """Angle in degrees of the (3, 3) rotation ``R``."""
    cos = (float(np.trace(R)) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def relative_transform(board2left: np.ndarray, board2right: np.ndarray) -> np.ndarray:
    """(4, 4) ``left2right`` of one view's (4, 4) board poses in both cameras."""
    left2board = np.eye(4)
    left2board[:3, :3] = board2left[:3, :3].T
    left2board[:3, 3] = -board2left[:3, :3].T @ board2left[:3, 3]
    return board2right @ left2board


def agrees(a2b: np.ndarray, reference: np.ndarray, *, rotation_deg: float, translation: float) -> bool:
    """Whether two (4, 4) transforms agree within the tolerances (translation a fraction
    of the reference's)."""
    angle = rotation_angle_deg(a2b[:3, :3].T @ reference[:3, :3])
    scale = max(float(np.linalg.norm(reference[:3, 3])), 1e-9)
    return (
        angle <= rotation_deg and float(np.linalg.norm(a2b[:3, 3] - reference[:3, 3])) <= translation * scale
    )


@dataclass(frozen=True)
class OrderDecision:
    """What the check decided for one view.

    Attributes:
        view: position of the view in the input lists.
        order: None to keep it as listed, else the (N,) permutation to apply to the
            right image's corners.
        order_name: the permutation's name ("reversed" ...), "" when kept.
        keep: False when no order makes the view agree (drop it).
    """

    view: int
    order: np.ndarray | None
    order_name: str
    keep: bool


def consensus(
    estimates: list[np.ndarray], *, rotation_deg: float, translation: float
) -> tuple[int, list[int]]:
    """The estimate most others agree with: (its index, indices agreeing with it)."""
    best, support = 0, [0]
    for i, candidate in enumerate(estimates):
        agreeing = [
            j
            for j, other in enumerate(estimates)
            if agrees(other, candidate, rotation_deg=rotation_deg, translation=translation)
        ]
        if len(agreeing) > len(support):
            best, support = i, agreeing
    return best, support


def check_corner_order(
    object_points: np.ndarray,
    right_corners: list[np.ndarray],
    *,
    board2left: np.ndarray,
    board2right: np.ndarray,
    K_right: np.ndarray,
    D_right: np.ndarray,
    orders: list[tuple[str, np.ndarray]],
    rotation_deg: float = ROTATION_TOLERANCE_DEG,
    translation: float = TRANSLATION_TOLERANCE,
) -> tuple[list[OrderDecision], np.ndarray]:
    """Decide, per view, whether the right image's corners must be re-listed.

    Args:
        object_points: (N, 3) board corners, board frame.
        right_corners: V arrays (N, 2) of the right camera's detected corners.
        board2left, board2right: (V, 4, 4) board poses from each camera's calibration.
        K_right, D_right: the right camera's intrinsics, to re-solve re-listed views.
        orders: the board's symmetric re-orderings (``BoardSpec.symmetric_orders``).

    Returns:
        One decision per view and the (4, 4) consensus ``left2right``.
    """
    estimates = [relative_transform(bl, br) for bl, br in zip(board2left, board2right, strict=True)]
    _, support = consensus(estimates, rotation_deg=rotation_deg, translation=translation)
    reference = np.mean([estimates[j][:3, 3] for j in support], axis=0)
    rotations = np.mean([estimates[j][:3, :3] for j in support], axis=0)
    u, _, vt = np.linalg.svd(rotations)
    left2right = np.eye(4)
    left2right[:3, :3] = u @ vt
    left2right[:3, 3] = reference
    decisions = []
    for k, estimate in enumerate(estimates):
        if agrees(estimate, left2right, rotation_deg=rotation_deg, translation=translation):
            decisions.append(OrderDecision(k, None, "", True))
            continue
        decision = OrderDecision(k, None, "", False)
        for name, order in orders:
            ok, rvec, tvec = cv2.solvePnP(
                np.asarray(object_points, np.float64),
                np.asarray(right_corners[k], np.float64)[order],
                K_right,
                D_right,
                flags=cv2.SOLVEPNP_ITERATIVE,
            )
            if not ok:
                continue
            turned = relative_transform(board2left[k], pose_matrix(rvec, tvec))
            if agrees(turned, left2right, rotation_deg=rotation_deg, translation=translation):
                decision = OrderDecision(k, order, name, True)
                break
        decisions.append(decision)
    return decisions, left2right
