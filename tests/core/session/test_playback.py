"""Real-time playback: the frame set due at a moment, skipping what a slow viewer missed."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.session.playback import PlaybackClock

TIMES = np.arange(60) / 60.0  # a 60 fps recording, 1 s long


def test_follows_wall_time_and_skips_when_asked_late() -> None:
    clock = PlaybackClock(TIMES)
    clock.start(0, now=100.0)
    assert clock.position(100.0) == 0
    assert clock.position(100.0 + 10.5 / 60) == 10
    assert clock.position(100.5) == 30  # asked only now: the 19 frame sets between are skipped
    assert clock.position(101.2) is None  # past the end: playback ends


@pytest.mark.parametrize("speed", [0.25, 0.5, 2.0])
def test_speed_scales_session_time(speed: float) -> None:
    clock = PlaybackClock(TIMES, speed=speed)
    clock.start(6, now=0.0)
    assert clock.position(0.2) == 6 + int(0.2 * speed * 60 + 1e-9)


def test_speed_is_clamped_and_changes_without_a_jump() -> None:
    assert PlaybackClock(TIMES, speed=5.0).speed == 2.0
    assert PlaybackClock(TIMES, speed=0.1).speed == 0.25
    clock = PlaybackClock(TIMES)
    clock.start(0, now=0.0)
    before = clock.position(0.25)
    assert before is not None
    clock.set_speed(2.0, now=0.25)
    assert clock.position(0.25) == before
    assert clock.position(0.25 + 0.1) == pytest.approx(before + 12, abs=1)


def test_loop_starts_again_at_the_first_frame_set() -> None:
    clock = PlaybackClock(TIMES, loop=True)
    clock.start(50, now=0.0)
    assert clock.position(0.5) == 20  # 50 + 30 frame sets, wrapped over 60
    assert clock.position(10.0) is not None


def test_uneven_timestamps_pick_the_last_frame_set_recorded_by_then() -> None:
    times = np.array([0.0, 0.1, 0.15, 0.4])
    clock = PlaybackClock(times)
    clock.start(0, now=0.0)
    assert [clock.position(t) for t in (0.05, 0.12, 0.2, 0.39, 0.4)] == [0, 1, 2, 2, 3]
