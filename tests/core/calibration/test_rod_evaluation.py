"""The 100 mm rod evaluation (tables 6.9-6.11) and its plot (figure 6.4)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.calibration.rod import (
    LengthSource,
    RodFrame,
    evaluate_rod,
    rod_report,
)
from handle_app.core.calibration.rod_plot import COLORS, length_plot, nice_ticks, write_png
from handle_app.core.errors import CalibrationError

PAIR2_OFFSET = np.array([3.0, -1.0, 1.5])


def _frames(n: int = 60, seed: int = 0) -> tuple[list[RodFrame], dict[str, np.ndarray]]:
    """A rod swept in depth; pair 2 offset by PAIR2_OFFSET plus noise. Returns the frames and
    the arrays the expectations are computed from."""
    rng = np.random.default_rng(seed)
    frames = []
    p1s, p2s = [], []
    for k in range(n):
        centre = np.array([10.0 * np.sin(k / 7), 5.0, 400.0 + 450.0 * k / (n - 1)])
        axis = np.array([np.cos(0.2 * np.sin(k / 5)), 0.1, 0.2])
        axis /= np.linalg.norm(axis)
        ends = np.stack([centre - 50.0 * axis, centre + 50.0 * axis])  # sphere a (smaller X) first
        p1 = ends + rng.normal(0.0, 0.2, (2, 3))
        p2 = ends + PAIR2_OFFSET + rng.normal(0.0, 0.2, (2, 3))
        p1s.append(p1)
        p2s.append(p2)
        # pair 1 listed b first on odd frames, pair 2 reversed always: the evaluation orders them
        frames.append(RodFrame(k, {1: p1[::-1] if k % 2 else p1, 2: p2[::-1]}))
    return frames, {"p1": np.array(p1s), "p2": np.array(p2s)}


def test_length_statistics_as_table_6_9() -> None:
    frames, data = _frames()
    evaluation = evaluate_rod(frames)
    rows = {row.source: row for row in evaluation.lengths}
    for source, points in (
        (LengthSource.PAIR_1, data["p1"]),
        (LengthSource.PAIR_2, data["p2"]),
        (LengthSource.MERGED, (data["p1"] + data["p2"]) / 2.0),
    ):
        deviation = np.linalg.norm(points[:, 1] - points[:, 0], axis=1) - 100.0
        assert rows[source].frames == 60
        assert rows[source].mean_deviation == pytest.approx(deviation.mean())
        assert rows[source].std_deviation == pytest.approx(deviation.std(ddof=1))
        assert rows[source].max_abs_deviation == pytest.approx(np.abs(deviation).max())
        np.testing.assert_allclose(evaluation.depth[source], points.mean(axis=1)[:, 2])
    assert evaluation.frames_used == 60


def test_coordinate_differences_as_tables_6_10_and_6_11() -> None:
    frames, data = _frames()
    evaluation = evaluate_rod(frames)
    assert len(evaluation.differences) == 6
    for row in evaluation.differences:
        sphere = 0 if row.sphere == "a" else 1
        axis = "xyz".index(row.axis)
        d = data["p1"][:, sphere, axis] - data["p2"][:, sphere, axis]
        assert row.mean == pytest.approx(d.mean())
        assert row.std == pytest.approx(d.std(ddof=1))
        assert row.mean_abs == pytest.approx(np.abs(d).mean())
        assert row.max_abs == pytest.approx(np.abs(d).max())
        assert row.mean == pytest.approx(-PAIR2_OFFSET[axis], abs=0.15)
    thresholds = evaluation.suggested_merge_thresholds
    assert thresholds is not None
    largest = np.abs(data["p1"] - data["p2"]).max(axis=(0, 1))
    for value, big in zip(thresholds, largest, strict=True):
        assert value >= 1.25 * big and value - 1.25 * big < 0.5 + 1e-9 and value % 0.5 == 0


def test_given_merged_points_are_used() -> None:
    frames, data = _frames(10)
    merged = [RodFrame(f.index, f.pairs, data["p1"][f.index] + 0.5) for f in frames]
    evaluation = evaluate_rod(merged)
    expected = data["p1"] + 0.5
    lengths = np.linalg.norm(expected[:, 1] - expected[:, 0], axis=1)
    np.testing.assert_allclose(evaluation.length[LengthSource.MERGED], lengths)


def test_frames_seen_by_one_pair() -> None:
    frames, _ = _frames(10)
    single = [RodFrame(f.index, {2: f.pairs[2]}) for f in frames[:4]] + [RodFrame(99)]
    evaluation = evaluate_rod(single)
    assert {row.source for row in evaluation.lengths} == {LengthSource.PAIR_2, LengthSource.MERGED}
    assert evaluation.differences == [] and evaluation.suggested_merge_thresholds is None
    assert evaluation.frames == 5 and evaluation.frames_used == 4
    assert "no frame set was measured by both pairs" in rod_report(evaluation)


@pytest.mark.parametrize(
    "frame",
    [
        RodFrame(3, {1: np.zeros((3, 3))}),
        RodFrame(3, {1: np.array([[0, 0, np.nan], [0, 0, 1.0]])}),
        RodFrame(3, {3: np.zeros((2, 3))}),
        RodFrame(3, {1: np.zeros((2, 3))}, merged=np.zeros(6)),
    ],
)
def test_malformed_frames_are_refused(frame: RodFrame) -> None:
    with pytest.raises(CalibrationError, match="frame 3"):
        evaluate_rod([frame])


def test_nothing_to_evaluate() -> None:
    with pytest.raises(CalibrationError, match="none of the 2 frame sets shows both rod spheres"):
        evaluate_rod([RodFrame(0), RodFrame(1)])
    with pytest.raises(CalibrationError, match="must be positive"):
        evaluate_rod(_frames(3)[0], nominal_length=0.0)


def test_report_lists_the_tables() -> None:
    report = rod_report(evaluate_rod(_frames()[0]))
    for text in (
        "table 6.9",
        "first pair",
        "second pair",
        "both pairs",
        "sphere a",
        "sphere b",
        "merge thresholds",
    ):
        assert text in report


# the plot ---------------------------------------------------------------------------------


@pytest.mark.parametrize(("low", "high"), [(400.0, 850.0), (99.2, 100.9), (0.0, 1.0), (5.0, 5.0)])
def test_nice_ticks(low: float, high: float) -> None:
    ticks = nice_ticks(low, high)
    assert ticks[0] <= low and ticks[-1] >= max(high, low)
    steps = np.diff(ticks)
    np.testing.assert_allclose(steps, steps[0])
    mantissa = steps[0] / 10 ** np.floor(np.log10(steps[0]))
    assert min(abs(mantissa - m) for m in (1.0, 2.0, 2.5, 5.0, 10.0)) < 1e-9
    assert 3 <= len(ticks) <= 12


def test_plot_draws_every_series(tmp_path: Path) -> None:
    evaluation = evaluate_rod(_frames()[0])
    image = length_plot(evaluation, size=(800, 500))
    assert image.shape == (500, 800, 3) and image.dtype == np.uint8
    for colour in COLORS.values():
        assert np.any(np.all(image == np.array(colour, np.uint8), axis=-1)), colour
    path = tmp_path / "rod_length.png"
    write_png(path, image)
    back = cv2.imread(str(path))
    np.testing.assert_array_equal(back, image)


def test_plot_too_small() -> None:
    with pytest.raises(CalibrationError, match="too small"):
        length_plot(evaluate_rod(_frames(5)[0]), size=(100, 100))
