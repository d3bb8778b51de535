"""Rigid transforms as (4, 4) homogeneous matrices, named ``a2b`` (frame a to frame b)."""

from __future__ import annotations

import numpy as np


def rigid(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 4) homogeneous transform from a (3, 3) rotation and a (3,) translation."""
    transform = np.eye(4)
    transform[:3, :3] = R
    transform[:3, 3] = np.asarray(t, dtype=np.float64).reshape(3)
    return transform


def invert_rigid(a2b: np.ndarray) -> np.ndarray:
    """(4, 4) ``b2a`` of a rigid (4, 4) ``a2b``."""
    R = a2b[:3, :3]
    return rigid(R.T, -R.T @ a2b[:3, 3])


def transform_points(a2b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(N, 3) points of frame a to (N, 3) points of frame b with the (4, 4) ``a2b``."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return points @ a2b[:3, :3].T + a2b[:3, 3]
