"""Progress with an estimate of the time left."""

from __future__ import annotations

import pytest

from handle_app.core.errors import CancelledError
from handle_app.core.progress import EtaEstimator, Steps, format_duration, seconds_left


def test_the_estimate_is_the_mean_rate_so_far() -> None:
    estimate = EtaEstimator(started=100.0)
    assert estimate.update(0, 10, now=101.0) is None  # nothing done: no estimate
    assert estimate.update(2, 10, now=104.0) == pytest.approx(16.0)  # 2 s per step, 8 to go
    assert estimate.describe(2, 10, now=104.0) == "2 of 10 · about 0:16 left"
    assert estimate.describe(10, 10, now=120.0) == "10 of 10"
    assert estimate.describe(0, 10, now=101.0) == "0 of 10"
    assert estimate.describe(3, 0, now=101.0) == "3"


def test_rate_since_the_first_report_projects_the_rest() -> None:
    eta = EtaEstimator()
    assert eta.update(0, 100, now=10.0) is None  # start-up before the first count is not counted
    assert eta.update(10, 100, now=12.0) == pytest.approx(18.0)  # 5 per second, 90 to go
    assert eta.update(50, 100, now=20.0) == pytest.approx(10.0)
    assert eta.update(100, 100, now=30.0) == 0.0


def test_a_restart_begins_a_new_estimate() -> None:
    eta = EtaEstimator()
    eta.update(50, 100, now=0.0)
    eta.update(60, 100, now=1.0)
    assert eta.update(5, 100, now=2.0) is None  # fewer done than before: a new job


def test_the_batch_rate_is_the_same_estimate() -> None:
    assert seconds_left(0, 10, 5.0) is None and seconds_left(5, 0, 5.0) is None
    assert seconds_left(5, 20, 10.0) == pytest.approx(30.0)  # 0.5 per second, 15 to go
    assert seconds_left(25, 20, 10.0) == 0.0


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (0.0, "0:00"),
        (0.2, "0:01"),
        (7, "0:07"),
        (59.0, "0:59"),
        (61.0, "1:01"),
        (205, "3:25"),
        (3723.0, "1:02:03"),
    ],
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
