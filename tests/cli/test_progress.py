"""The CLI's progress bar: drawn on a terminal only, with the app's estimate of the time left."""

from __future__ import annotations

import io

from handle_app.cli.progress import ProgressBar
from handle_app.core.progress import EtaEstimator


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _last_draw(stream: io.StringIO) -> str:
    return stream.getvalue().split("\r")[-1]


def test_the_bar_shows_the_time_left_as_the_apps_estimate_says() -> None:
    stream, clock = Terminal(), Clock()
    bar = ProgressBar("processing flex", stream=stream, width=10, clock=clock)
    clock.now = 102.0  # the workers started: the first report starts the estimate's clock
    bar(1, 60)
    assert _last_draw(stream).startswith("processing flex [..........] 1/60  0.5/s")
    assert "ETA" not in _last_draw(stream)  # no rate yet
    clock.now = 112.0
    bar(11, 60)  # 10 frame sets in 10 s: 49 left take 49 s
    expected = EtaEstimator()
    expected.update(1, 60, now=102.0)
    assert expected.update(11, 60, now=112.0) == 49.0
    assert _last_draw(stream).rstrip() == "processing flex [#.........] 11/60  0.9/s  ETA 0:49"
    clock.now = 161.0
    bar(60, 60)
    assert _last_draw(stream).rstrip() == "processing flex [##########] 60/60  1.0/s"  # done: no ETA
    assert bar.close() == 61.0 and stream.getvalue().endswith("\n")


def test_reports_closer_than_a_tenth_of_a_second_draw_once_but_count() -> None:
    stream, clock = Terminal(), Clock()
    bar = ProgressBar("p", stream=stream, width=4, clock=clock)
    bar(0, 10)
    clock.now += 0.05
    bar(5, 10)  # not drawn
    assert stream.getvalue().count("\r") == 1
    clock.now += 0.06
    bar(6, 10)
    assert "6/10" in _last_draw(stream) and "ETA 0:01" in _last_draw(stream)  # 6 in 0.11 s: 4 left


def test_nothing_is_drawn_where_the_stream_is_not_a_terminal() -> None:
    stream = io.StringIO()
    bar = ProgressBar("p", stream=stream)
    bar(1, 2)
    bar(2, 2)
    bar.close()
    assert stream.getvalue() == ""
