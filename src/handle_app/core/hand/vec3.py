"""3-vector arithmetic on plain floats, for the hand stage's inner loops.

The hand stage works on a handful of 3-vectors per finger, many times per frame set
(the joint centres' fixed-point iteration, the assignment's hypotheses). A numpy call
on a (3,) array costs 1-10 microseconds of overhead (``np.cross`` and
``np.linalg.norm`` the most), the arithmetic a few nanoseconds; these functions do the
same arithmetic on tuples at a fraction of the cost. Use numpy for anything bigger
than a few vectors.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

Vec3 = tuple[float, float, float]


def vec3(values: np.ndarray | Iterable[float]) -> Vec3:
    """A (3,) array or any three numbers as a tuple of floats."""
    if isinstance(values, np.ndarray):
        values = values.reshape(3).tolist()  # one call, not three numpy scalars
    x, y, z = (float(v) for v in values)
    return (x, y, z)


def rows(points: np.ndarray) -> list[Vec3]:
    """(N, 3) array to N tuples of floats."""
    return [(x, y, z) for x, y, z in np.asarray(points, dtype=np.float64).reshape(-1, 3).tolist()]


def add(a: Vec3, b: Vec3) -> Vec3:
    """``a + b``."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec3, b: Vec3) -> Vec3:
    """``a - b``."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a: Vec3, s: float) -> Vec3:
    """``s * a``."""
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a: Vec3, b: Vec3) -> float:
    """``a . b``."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec3, b: Vec3) -> Vec3:
    """``a x b`` (the component formulas of ``np.cross``)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a: Vec3) -> float:
    """Euclidean length of ``a``."""
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def unit(a: Vec3) -> Vec3:
    """``a / |a|`` (a zero vector gives NaNs, as numpy's division would)."""
    length = norm(a)
    if length == 0.0:
        return (math.nan, math.nan, math.nan)
    return (a[0] / length, a[1] / length, a[2] / length)


__all__ = ["Vec3", "add", "cross", "dot", "norm", "rows", "scale", "sub", "unit", "vec3"]
