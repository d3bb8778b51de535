"""The corner-order check on exact projections: half and quarter turns are found and undone."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.camera import pose_matrix
from handle_app.core.calibration.checkerboard import BoardSpec
from handle_app.core.calibration.corner_order import check_corner_order, relative_transform
from handle_app.core.synth.rig import thesis_rig


def _views(board: BoardSpec, n: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Right-camera corners of ``n`` board poses seen by pair 1, and both cameras' poses (n, 4, 4)."""
    rig = thesis_rig()
    left, right = rig.camera(1), rig.camera(2)
    left2right = right.ref2cam @ left.cam2ref
    rng = np.random.default_rng(3)
    obj = board.object_points().astype(np.float64)
    corners, board2left, board2right = [], [], []
    for _ in range(n):
        pose = pose_matrix(
            np.radians(rng.uniform(-20, 20, 3)), np.array([150.0, 0.0, 600.0]) + rng.uniform(-40, 40, 3)
        )
        board2left.append(pose)
        board2right.append(left2right @ pose)
        rvec = cv2.Rodrigues(board2right[-1][:3, :3])[0]
        pixels, _ = cv2.projectPoints(obj, rvec, board2right[-1][:3, 3], right.K, right.D)
        corners.append(pixels.reshape(-1, 2))
    return corners, np.array(board2left), np.array(board2right)


@pytest.mark.parametrize(
    ("columns", "rows", "turned"),
    [
        (9, 6, {2: "reversed", 5: "reversed"}),
        (5, 5, {1: "quarter turn", 4: "three-quarter turn", 6: "reversed"}),
    ],
)
def test_turned_views_are_found_and_undone(columns: int, rows: int, turned: dict[int, str]) -> None:
    board = BoardSpec(columns, rows, 30.0)
    corners, board2left, board2right = _views(board, 10)
    camera = thesis_rig().camera(2)
    orders = dict(board.symmetric_orders())
    for k, name in turned.items():
        inverse = np.argsort(orders[name])
        corners[k] = corners[k][inverse]  # listed as if the detector started elsewhere
        ok, rvec, tvec = cv2.solvePnP(board.object_points(), corners[k], camera.K, camera.D)
        assert ok
        board2right[k] = pose_matrix(rvec, tvec)
    decisions, left2right = check_corner_order(
        board.object_points(), corners, board2left=board2left, board2right=board2right, K_right=camera.K,
        D_right=camera.D, orders=board.symmetric_orders(),
    )  # fmt: skip
    truth = relative_transform(board2left[0], _views(board, 1)[2][0])
    np.testing.assert_allclose(left2right[:3, 3], truth[:3, 3], atol=1e-3)
    for decision in decisions:
        assert decision.keep
        if decision.view in turned:
            assert decision.order is not None
            restored = corners[decision.view][decision.order]
            ok, rvec, tvec = cv2.solvePnP(board.object_points(), restored, camera.K, camera.D)
            np.testing.assert_allclose(
                pose_matrix(rvec, tvec), _views(board, 10)[2][decision.view], atol=1e-3
            )
        else:
            assert decision.order is None and decision.order_name == ""


def test_a_view_no_order_explains_is_dropped() -> None:
    board = BoardSpec(9, 6, 30.0)
    corners, board2left, board2right = _views(board, 8)
    camera = thesis_rig().camera(2)
    board2right[3] = pose_matrix(
        np.array([0.0, 0.4, 0.0]), np.array([0.0, 0.0, 900.0])
    )  # another board position
    decisions, _ = check_corner_order(
        board.object_points(), corners, board2left=board2left, board2right=board2right, K_right=camera.K,
        D_right=camera.D, orders=board.symmetric_orders(),
    )  # fmt: skip
    assert [d.keep for d in decisions] == [True] * 3 + [False] + [True] * 4
