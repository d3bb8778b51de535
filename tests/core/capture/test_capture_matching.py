"""The timeline of frame sets and the drop detector, against constructed timestamps."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.capture.drops import DropDetector, DropKind
from handle_app.core.capture.matching import SlotMatcher

PERIOD = 1 / 60


def test_frames_within_half_a_period_share_a_slot_even_with_whole_frame_start_offsets() -> None:
    rng = np.random.default_rng(1)
    matcher = SlotMatcher((1, 2, 3), fps=60)
    start = 1000.0
    # camera 3 starts two frames late; cameras deviate by up to 6 ms (thesis)
    offsets = {1: 0.0, 2: 0.002, 3: -0.006}
    firsts = {1: 0, 2: 0, 3: 2}
    slots: dict[int, list[int]] = {1: [], 2: [], 3: []}
    for k in range(300):
        for camera in (1, 2, 3):
            if k < firsts[camera]:
                continue
            t = start + k * PERIOD + offsets[camera] + rng.uniform(-0.0005, 0.0005)
            assignment = matcher.assign(camera, t)
            if assignment is not None:
                slots[camera].append(assignment.slot)
                assert abs(assignment.deviation) < PERIOD / 2
    base = slots[3][0] - 2
    for camera in (1, 2, 3):
        ks = [s - base for s in slots[camera]]
        assert ks == sorted(set(ks))
        assert ks[-1] == 299


def test_the_timeline_follows_a_slow_clock_drift() -> None:
    matcher = SlotMatcher((1, 2, 3), fps=60)
    rate = 60 * (1 + 5e-4)  # cameras 0.05 % fast: 18 ms drift over a minute
    assigned = []
    for k in range(3600):
        for camera in (1, 2, 3):
            result = matcher.assign(camera, 50.0 + k / rate)
            if result is not None and camera == 2:
                assigned.append((k, result.slot, result.deviation))
    first_k, first_slot, _ = assigned[0]
    assert all(slot - first_slot == k - first_k for k, slot, _ in assigned)
    assert max(abs(d) for _, _, d in assigned[-600:]) < 0.002


def test_drops_from_sequence_gaps_and_silent_timestamp_gaps() -> None:
    detector = DropDetector(fps=60)
    assert detector.observe(0, 0.0) is None
    assert detector.observe(1, PERIOD) is None
    gap = detector.observe(4, 4 * PERIOD)  # the driver counted two lost frames
    assert gap is not None and gap.kind is DropKind.SEQUENCE and gap.count == 2
    silent = detector.observe(5, 7 * PERIOD)  # no sequence gap, two intervals missing
    assert silent is not None and silent.kind is DropKind.TIMESTAMP and silent.count == 2
    assert detector.observe(6, 8.4 * PERIOD) is None  # 1.4 intervals: late, not lost
    assert (detector.sequence_drops, detector.timestamp_drops, detector.total) == (2, 2, 4)


@pytest.mark.parametrize("restart", [0, 3])
def test_a_restarting_sequence_counter_counts_no_drop(restart: int) -> None:
    detector = DropDetector(fps=60)
    detector.observe(100, 0.0)
    assert detector.observe(restart, PERIOD) is None
