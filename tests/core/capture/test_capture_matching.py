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


def _match(
    seconds: float, ppm: dict[int, float], jitter: float, phase: dict[int, float], seed: int = 0
) -> dict[int, list[int]]:
    """Slots of three free-running cameras (their own crystal errors, gaussian jitter)."""
    rng = np.random.default_rng(seed)
    matcher = SlotMatcher((1, 2, 3), fps=60)
    periods = {c: PERIOD / (1 + ppm.get(c, 0.0) * 1e-6) for c in (1, 2, 3)}
    frames = []
    for camera in (1, 2, 3):
        n = int(seconds / periods[camera])
        times = 100.0 + phase[camera] + np.arange(n) * periods[camera] + rng.normal(0, jitter, n)
        frames += [(t, camera, k) for k, t in enumerate(times)]
    slots: dict[int, list[int]] = {1: [], 2: [], 3: []}
    for t, camera, k in sorted(frames):  # delivered in time order, as capture threads would
        result = matcher.assign(camera, t, k)
        if result is not None:
            slots[camera].append(result.slot)
    return slots


def test_drift_of_200_ppm_and_1_ms_jitter_for_a_minute_leave_every_set_complete_none_doubled() -> None:
    # started together, as --simulate's cameras are: camera 3 ends 0.72 frames ahead of
    # the others, 0.48 of a period off the grid (the cameras' mean), inside the hysteresis
    slots = _match(60.0, {3: 200.0}, 0.001, {1: 0.0, 2: 0.001, 3: -0.001})
    first = max(s[0] for s in slots.values())
    last = min(s[-1] for s in slots.values())
    for camera, camera_slots in slots.items():
        inside = [s for s in camera_slots if first <= s <= last]
        assert len(inside) == len(set(inside)), f"camera {camera} has a doubled frame set"
        assert inside == list(range(first, last + 1)), f"camera {camera} misses frame sets"
    assert last - first > 3550


def test_long_drift_moves_a_camera_one_slot_at_a_time_never_back_and_forth() -> None:
    # +-50 ppm and 0.5 ms for five minutes: cameras 1 and 3 drift 1.8 frames apart, which
    # must cost each of them at most the one or two slot changes the physics demands
    slots = _match(300.0, {1: 50.0, 3: -50.0}, 0.0005, {1: 0.0, 2: 0.004, 3: -0.003}, seed=3)
    for camera, camera_slots in slots.items():
        steps = np.diff(camera_slots)
        doubled = int(np.sum(steps == 0))
        holes = int(np.sum(steps[steps > 1] - 1))
        assert doubled + holes <= 2, (camera, doubled, holes)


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
