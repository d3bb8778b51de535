"""Gap filling and the zero-phase low-pass against signals whose truth is known."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.export.gaps import fill_gaps, lowpass

RATE = 60.0


def _trajectory(n: int = 200) -> np.ndarray:
    """(n, 1, 3) a smooth 3D path (mm) sampled at RATE."""
    t = np.arange(n) / RATE
    return np.stack([40 * np.sin(2.0 * t), 25 * np.cos(1.3 * t), 600 + 10 * t], axis=1)[:, None, :]


@pytest.mark.parametrize("length", [1, 3, 6, 10])
def test_a_short_gap_is_filled_close_to_the_truth(length: int) -> None:
    truth = _trajectory()
    hidden = truth.copy()
    hidden[80 : 80 + length] = np.nan
    filled, mask = fill_gaps(hidden, 10)
    assert mask[80 : 80 + length, 0].all() and mask.sum() == length
    error = np.linalg.norm(filled[80 : 80 + length] - truth[80 : 80 + length], axis=2)
    assert error.max() < 0.05
    np.testing.assert_array_equal(filled[~mask], truth[~mask])  # measured values untouched


def test_longer_gaps_and_the_ends_stay_missing() -> None:
    hidden = _trajectory()
    hidden[:4] = np.nan  # before the first measured sample
    hidden[50:61] = np.nan  # 11 > 10
    hidden[-3:] = np.nan  # after the last
    filled, mask = fill_gaps(hidden, 10)
    assert not mask.any()
    assert np.isnan(filled[:4]).all() and np.isnan(filled[50:61]).all() and np.isnan(filled[-3:]).all()


def test_noisy_neighbours_are_smoothed_not_followed() -> None:
    truth = _trajectory()
    noisy = truth + np.random.default_rng(1).normal(0.0, 0.3, truth.shape)
    noisy[100:108] = np.nan
    filled, _ = fill_gaps(noisy, 10)
    error = np.linalg.norm(filled[100:108] - truth[100:108], axis=2)
    assert np.median(error) < 0.5


def test_a_point_missing_one_coordinate_is_filled_whole() -> None:
    hidden = _trajectory()
    hidden[30, 0, 1] = np.nan
    filled, mask = fill_gaps(hidden, 2)
    assert mask[30, 0] and np.isfinite(filled[30]).all()


def test_two_dimensional_series_and_zero_fill_nothing() -> None:
    angles = np.sin(np.arange(100) / 10.0)[:, None].repeat(2, axis=1)
    angles[40:43, 1] = np.nan
    filled, mask = fill_gaps(angles, 3)
    assert mask[:, 1].sum() == 3 and not mask[:, 0].any()
    assert np.abs(filled[40:43, 1] - np.sin(np.arange(40, 43) / 10.0)).max() < 1e-3
    unchanged, none = fill_gaps(angles, 0)
    assert not none.any() and np.isnan(unchanged[40:43, 1]).all()
    with pytest.raises(ValueError, match="max_gap"):
        fill_gaps(angles, -1)


def test_lowpass_keeps_slow_motion_removes_fast_and_has_no_lag() -> None:
    t = np.arange(600) / RATE
    slow = 10 * np.sin(2 * np.pi * 1.0 * t)
    fast = 2 * np.sin(2 * np.pi * 20.0 * t)
    result = lowpass((slow + fast)[:, None], RATE, 6.0)
    inner = slice(60, -60)  # away from the edges
    assert np.abs(result.values[inner, 0] - slow[inner]).max() < 0.1  # zero phase: no lag
    assert result.short_stretches == 0


def test_lowpass_runs_between_gaps_and_rejects_a_cutoff_above_nyquist() -> None:
    values = np.ones((100, 1))
    values[50] = np.nan
    values[52:60] = 5.0  # a stretch too short to filter
    values[60] = np.nan
    result = lowpass(values, RATE, 5.0)
    assert np.isnan(result.values[50, 0]) and np.isnan(result.values[60, 0])
    assert result.short_stretches == 1
    np.testing.assert_allclose(result.values[:50, 0], 1.0, atol=1e-9)
    with pytest.raises(ValueError, match="30 Hz"):
        lowpass(values, RATE, 30.0)
