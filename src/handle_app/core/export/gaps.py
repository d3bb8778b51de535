"""Gap filling and low-pass filtering of trajectories on a uniform time grid.

**Gap filling** (:func:`fill_gaps`): a series missing for at most ``max_gap``
consecutive samples, with measured samples on both sides, is filled from its
neighbours by a cubic smoothing spline (``scipy.interpolate.make_smoothing_spline``,
its smoothing chosen by generalised cross-validation) fitted to the measured samples
within ``context`` samples either side of the gap. The coordinates of one point
(x, y, z) are filled together, from the same samples. Nothing is filled across a
longer gap, nor before the first or after the last measured sample (that would be
extrapolation). Every filled value is reported in the returned mask.

**Low-pass filtering** (:func:`lowpass`): a zero-phase Butterworth filter
(``scipy.signal.butter`` as second-order sections, run forwards and backwards by
``sosfiltfilt``), as biomechanics tools offer. It runs over each stretch of
consecutive finite samples separately (a filter cannot run across a gap); a stretch
too short for the filter's padding is left as it is and counted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_CONTEXT = 10
"""Measured samples used either side of a gap (at least the gap's length)."""
MIN_SPLINE_SAMPLES = 5
"""Fewer measured neighbours than this: the gap is filled linearly between its ends."""
LOWPASS_ORDER = 4
"""Order of the Butterworth filter (run twice: an effective eighth order, zero phase)."""


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of every run of True in the (n,) ``mask``."""
    padded = np.concatenate([[False], mask, [False]])
    edges = np.flatnonzero(padded[1:] != padded[:-1])
    return list(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))


def fill_gaps(
    values: np.ndarray, max_gap: int, *, context: int = DEFAULT_CONTEXT
) -> tuple[np.ndarray, np.ndarray]:
    """Fill interior gaps of at most ``max_gap`` samples (module doc).

    Args:
        values: (n, k) or (n, k, d) series over n samples; a point (the last axis, if
            any) is missing where any of its d values is not finite.

    Returns:
        (filled values, the same shape; (n, k) mask of the points filled).
    """
    if max_gap < 0:
        raise ValueError(f"max_gap must be >= 0, is {max_gap}")
    data = np.array(values, dtype=np.float64)  # a copy
    points = data if data.ndim == 3 else data[:, :, None]  # (n, k, d), a view
    n, k, _d = points.shape
    filled = np.zeros((n, k), dtype=bool)
    if max_gap == 0 or n < 3:
        return data, filled
    valid = np.asarray(np.isfinite(points).all(axis=2))  # (n, k)
    t = np.arange(n, dtype=np.float64)
    for column in range(k):
        measured = valid[:, column]
        if measured.all() or not measured.any():
            continue
        for start, stop in _runs(~measured):
            if start == 0 or stop == n or stop - start > max_gap:
                continue  # at an end, or longer than allowed: left missing
            reach = max(context, stop - start)
            near = np.flatnonzero(measured[max(0, start - reach) : min(n, stop + reach)])
            near += max(0, start - reach)
            y = points[near, column]  # (m, d)
            gap = t[start:stop]
            if len(near) >= MIN_SPLINE_SAMPLES:
                from scipy.interpolate import make_smoothing_spline  # noqa: PLC0415  (an export without gaps needs no scipy)

                spline = make_smoothing_spline(t[near], y, axis=0)
                points[start:stop, column] = spline(gap)
            else:
                for axis in range(y.shape[1]):
                    points[start:stop, column, axis] = np.interp(gap, t[near], y[:, axis])
            filled[start:stop, column] = True
    return data, filled


@dataclass(frozen=True)
class LowpassResult:
    """A filtered series and how many stretches were too short to filter."""

    values: np.ndarray
    short_stretches: int


def lowpass(values: np.ndarray, rate: float, cutoff: float, *, order: int = LOWPASS_ORDER) -> LowpassResult:
    """Zero-phase Butterworth low-pass of (n, ...) ``values`` along the first axis (module doc).

    Raises:
        ValueError: ``cutoff`` is not between 0 and the Nyquist frequency ``rate / 2``.
    """
    if not 0.0 < cutoff < rate / 2.0:
        raise ValueError(f"the low-pass cut-off must lie between 0 and {rate / 2.0:g} Hz (half the rate)")
    from scipy.signal import butter, sosfiltfilt  # noqa: PLC0415  (an export without a low-pass needs no scipy)

    sos = butter(order, cutoff, btype="low", fs=rate, output="sos")
    padlen = 3 * (2 * len(sos) + 1 - min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum()))
    data = np.array(values, dtype=np.float64)
    flat = data.reshape(len(data), -1)  # (n, c), a view
    short = 0
    for column in range(flat.shape[1]):
        for start, stop in _runs(np.isfinite(flat[:, column])):
            if stop - start <= padlen:
                short += 1
                continue
            flat[start:stop, column] = sosfiltfilt(sos, flat[start:stop, column])
    return LowpassResult(data, short)
