"""Plain-float 3-vectors against numpy's results."""

from __future__ import annotations

import math

import numpy as np
import pytest

from handle_app.core.hand import vec3 as v


@pytest.fixture(scope="module")
def pairs() -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(3)
    return [
        (rng.normal(scale=s, size=3), rng.normal(scale=s, size=3))
        for s in (1e-3, 1.0, 50.0)
        for _ in range(20)
    ]


def test_operations_match_numpy(pairs) -> None:
    for a, b in pairs:
        ta, tb = v.vec3(a), v.vec3(b)
        np.testing.assert_allclose(v.add(ta, tb), a + b, rtol=1e-15, atol=0)
        np.testing.assert_allclose(v.sub(ta, tb), a - b, rtol=1e-15, atol=0)
        np.testing.assert_allclose(v.scale(ta, 2.5), 2.5 * a, rtol=1e-15, atol=0)
        assert v.dot(ta, tb) == pytest.approx(float(np.dot(a, b)), rel=1e-13, abs=1e-300)
        np.testing.assert_allclose(
            v.cross(ta, tb), np.cross(a, b), rtol=1e-12, atol=1e-12 * np.abs(a).max() ** 2
        )
        assert v.norm(ta) == pytest.approx(float(np.linalg.norm(a)), rel=1e-15)
        np.testing.assert_allclose(v.unit(ta), a / np.linalg.norm(a), rtol=1e-15, atol=1e-16)


def test_conversions() -> None:
    points = np.arange(12, dtype=np.float64).reshape(4, 3)
    rows = v.rows(points)
    assert rows == [tuple(p) for p in points.tolist()]
    assert all(type(c) is float for r in rows for c in r)
    assert v.vec3(points[1]) == (3.0, 4.0, 5.0)
    assert v.vec3([1, 2, 3]) == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError):
        v.vec3(np.zeros(4))


def test_unit_of_zero_is_nan_as_numpy_division_would_be() -> None:
    assert all(math.isnan(c) for c in v.unit((0.0, 0.0, 0.0)))
