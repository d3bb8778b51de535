"""Gap filling on a processed synthetic session against its ground truth (the issue's goal)."""

from __future__ import annotations

import numpy as np

from handle_app.core.export.results import MARKER_KEYS, load_results
from handle_app.core.export.session_export import ExportOptions, prepare
from handle_app.core.session import Session
from handle_app.core.synth.ground_truth import FILE_NAME, read_ground_truth

MAX_GAP = 10


def test_hidden_markers_are_filled_within_a_millimetre_and_longer_gaps_are_not(processed: Session) -> None:
    truth = read_ground_truth(processed.path / FILE_NAME)
    results = load_results(processed, angles=False)
    assert results.samples == len(truth.frames)
    markers = results.markers
    measured = np.isfinite(markers).all(axis=2)
    hidden: list[tuple[int, int, int]] = []  # (marker, start, length)
    rng = np.random.default_rng(3)
    for column in range(len(MARKER_KEYS)):
        length = 1 + column % MAX_GAP  # 1 .. 10 frames
        start = int(rng.integers(5, results.samples - length - 5))
        if measured[start - 1, column] and measured[start + length, column]:
            markers[start : start + length, column] = np.nan
            hidden.append((column, start, length))
    too_long = (0, 20, MAX_GAP + 4)  # a wrist marker hidden longer than N
    markers[20 : 20 + MAX_GAP + 4, 0] = np.nan
    prepare(results, ExportOptions(fill_gaps=MAX_GAP))
    errors = []
    for column, start, length in hidden:
        if column == too_long[0] and start < 20 + MAX_GAP + 4 and start + length > 20:
            continue  # merged with the long gap
        assert results.filled["markers"][start : start + length, column].all()
        for frame in range(start, start + length):
            centre = truth.frames[frame].marker(MARKER_KEYS[column]).centre
            errors.append(float(np.linalg.norm(results.markers[frame, column] - centre)))
    assert len(errors) > 60
    assert np.median(errors) < 1.0
    assert not results.filled["markers"][20 : 20 + MAX_GAP + 4, 0].any()
    assert np.isnan(results.markers[20 : 20 + MAX_GAP + 4, 0]).all()
