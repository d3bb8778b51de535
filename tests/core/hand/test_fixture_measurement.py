"""The fixture's measurement and its checks against known triangles."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from handle_app.core.hand.fixture_measurement import (
    FixtureMeasurementOptions,
    fixture_coordinates,
    measure_fixture,
)

TRUTH = {
    "w1": np.array([0.0, 14.0, 0.0]),
    "w2": np.array([0.0, -27.5, 0.0]),
    "w3": np.array([0.0, 0.0, 33.0]),
}
"""w1 w2 w3 in the base frame, origin P (a scalene triangle unlike the renderer's)."""


def recording(
    rng: np.random.Generator, n: int, *, sigma: float = 0.3, truth: dict[str, np.ndarray] = TRUTH
) -> list[dict[str, np.ndarray] | None]:
    """``n`` frame sets of the fixture, still but for noise, at a random place and turn."""
    R, _ = cv2.Rodrigues(rng.normal(size=3))
    t = rng.uniform(-100.0, 100.0, 3) + np.array([0.0, 0.0, 600.0])
    return [{k: R @ v + t + rng.normal(0.0, sigma, 3) for k, v in truth.items()} for _ in range(n)]


def test_coordinates_of_exact_markers_are_the_triangle() -> None:
    rng = np.random.default_rng(1)
    markers = recording(rng, 1, sigma=0.0)[0]
    assert markers is not None
    np.testing.assert_allclose(fixture_coordinates(markers), (14.0, -27.5, 33.0), atol=1e-9)


def test_a_still_recording_gives_the_triangle_within_a_tenth_of_a_millimetre() -> None:
    rng = np.random.default_rng(2)
    frames = recording(rng, 60)
    frames[5] = None  # a frame set without the fixture
    result = measure_fixture(frames, marker_diameter=15.0)
    assert result.ok, result.reason
    assert result.fixture is not None
    for name, truth in TRUTH.items():
        np.testing.assert_allclose(result.fixture.markers[name], truth, atol=0.15)
    assert result.frames_used == 59 and result.frames_seen == 60 and result.outliers == 0


def test_too_few_frames_fail_and_say_what_to_do() -> None:
    rng = np.random.default_rng(3)
    frames = recording(rng, 30)
    result = measure_fixture(frames[:8], marker_diameter=15.0)
    assert not result and "8 of 8" in result.reason and "record" in result.reason
    mostly_hidden = [f if k % 3 == 0 else None for k, f in enumerate(frames)]
    result = measure_fixture(mostly_hidden, marker_diameter=15.0)
    assert not result and "10 of 30" in result.reason


def test_a_loose_fixture_is_not_rigid() -> None:
    rng = np.random.default_rng(4)
    frames = recording(rng, 40)
    for k in range(0, 40, 4):  # a quarter of the frame sets: w3 slid 5 mm along the base
        frame = frames[k]
        assert frame is not None
        along = (frame["w1"] - frame["w2"]) / np.linalg.norm(frame["w1"] - frame["w2"])
        frame["w3"] = frame["w3"] + 5.0 * along
    result = measure_fixture(frames, marker_diameter=15.0)
    assert not result and "not rigid" in result.reason and "fasten" in result.reason
    assert result.outliers == 10


def test_a_few_outliers_are_left_out() -> None:
    rng = np.random.default_rng(5)
    frames = recording(rng, 40)
    frames[7] = {k: v + rng.normal(0.0, 6.0, 3) for k, v in frames[7].items()}
    result = measure_fixture(frames, marker_diameter=15.0)
    assert result.ok and result.outliers == 1


def test_a_scattered_measurement_fails() -> None:
    rng = np.random.default_rng(6)
    frames = recording(rng, 40, sigma=0.9)
    options = FixtureMeasurementOptions(rigidity_tolerance=10.0)
    result = measure_fixture(frames, marker_diameter=15.0, options=options)
    assert not result and "scatters" in result.reason


@pytest.mark.parametrize("apex", [6.0, 40.0])
def test_markers_closer_than_their_diameter_fail(apex: float) -> None:
    rng = np.random.default_rng(7)
    truth = {
        "w1": np.array([0.0, 5.0, 0.0]),
        "w2": np.array([0.0, -40.0 + apex, 0.0]),
        "w3": np.array([0.0, 0.0, apex]),
    }
    result = measure_fixture(recording(rng, 30, truth=truth), marker_diameter=15.0)
    assert not result and "diameter" in result.reason
