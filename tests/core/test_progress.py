"""Progress with an estimate of the time left."""

from __future__ import annotations

import pytest

from handle_app.core.errors import CancelledError
from handle_app.core.progress import ProgressEstimate, Steps, format_duration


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


def test_steps_plan_at_the_outermost_part_and_count_skipped_steps_as_done() -> None:
    counts: list[tuple[int, int]] = []
    steps = Steps(progress=lambda done, total: counts.append((done, total)))
    with steps.part(10):
        with steps.part(4):  # planned by the enclosing part already
            steps.advance(1)
        assert (steps.done, steps.total) == (4, 10)  # the inner part ended: its 4 are done
        steps.advance(3)
    assert counts[0] == (0, 10) and counts[-1] == (10, 10)
    assert [done for done, _total in counts] == sorted(done for done, _total in counts)


def test_steps_stop_where_asked_and_name_each_step() -> None:
    named: list[str] = []
    stop = False
    steps = Steps("the export", stop_requested=lambda: stop, step=named.append)
    steps.begin("reading")
    stop = True
    with pytest.raises(CancelledError, match="the export was cancelled; nothing was written"):
        steps.begin("writing")
    assert named == ["reading"]
