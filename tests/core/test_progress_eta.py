"""The time left of a job from its progress counts."""

from __future__ import annotations

import pytest

from handle_app.core.progress_eta import EtaEstimator, format_duration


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


@pytest.mark.parametrize(("seconds", "text"), [(0.2, "0:01"), (7, "0:07"), (205, "3:25"), (3723, "1:02:03")])
def test_format_duration(seconds: float, text: str) -> None:
    assert format_duration(seconds) == text
