"""Progress with an estimate of the time left."""

from __future__ import annotations

import pytest

from handle_app.core.progress import ProgressEstimate, format_duration


def test_the_estimate_is_the_mean_rate_so_far() -> None:
    estimate = ProgressEstimate(started=100.0)
    assert estimate.remaining(0, 10, now=101.0) is None  # nothing done: no estimate
    assert estimate.remaining(2, 10, now=104.0) == pytest.approx(16.0)  # 2 s per step, 8 to go
    assert estimate.describe(2, 10, now=104.0) == "2 of 10 · about 0:16 left"
    assert estimate.describe(10, 10, now=120.0) == "10 of 10"
    assert estimate.describe(0, 10, now=101.0) == "0 of 10"
    assert estimate.describe(3, 0, now=101.0) == "3"


@pytest.mark.parametrize(
    ("seconds", "text"), [(0.0, "0:00"), (0.2, "0:01"), (59.0, "0:59"), (61.0, "1:01"), (3723.0, "1:02:03")]
)
def test_durations_read_as_a_clock(seconds: float, text: str) -> None:
    assert format_duration(seconds) == text
