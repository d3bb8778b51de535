"""The live hand: the newest frame set through the pipeline in a worker process, latest-wins."""

from __future__ import annotations

import dataclasses
import threading
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.source import Frame
from handle_app.core.capture.synthetic import SyntheticLoop, synthetic_cameras
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.decode import read_image, yuyv_to_bgr
from handle_app.core.imaging.segmentation import DEFAULT_PARAMETERS
from handle_app.core.pipeline.image_stage import FrameStage
from handle_app.core.pipeline.live_hand import LiveHand, LiveHandResult
from handle_app.core.session import Session
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.synth.sensor import bgr_to_yuyv

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"
N_SETS = 12


@pytest.fixture(scope="module")
def sample() -> Session:
    return Session.open(SAMPLE)


@pytest.fixture(scope="module")
def yuyv_sets(sample: Session) -> list[dict[int, np.ndarray]]:
    """The sample's first frame sets as the cameras would send them (YUYV)."""
    sets = []
    for frame_set in list(sample.frame_sets())[:N_SETS]:
        sets.append(
            {
                c: bgr_to_yuyv(read_image(sample.image_path(c, r), label=f"cam {c}"))
                for c, r in frame_set.frames.items()
                if r is not None
            }
        )
    return sets


class ListSource:
    """Frame sets offered one slot after the other, each ``interval`` s after the previous."""

    def __init__(self, sets: list[dict[int, np.ndarray]], interval: float) -> None:
        self.sets, self.interval = sets, interval
        self.started: float | None = None  # the clock starts at the first question

    def newest(self) -> int:
        if self.started is None:
            self.started = time.monotonic()
        return min(int((time.monotonic() - self.started) / self.interval), len(self.sets) - 1)

    def __call__(self, after: int, timeout: float) -> tuple[int, Mapping[int, Frame]] | None:
        deadline = time.monotonic() + timeout
        while self.newest() <= after:
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.002)
        slot = self.newest()
        return slot, {c: Frame(data, time.time(), slot) for c, data in self.sets[slot].items()}


def _results_until(live: LiveHand, done: object, seconds: float = 60.0) -> list[LiveHandResult]:
    results: list[LiveHandResult] = []
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        latest = live.latest()
        if latest is not None and (not results or results[-1] is not latest):
            results.append(latest)
        if callable(done) and done(results):
            break
        if live.stats().error:
            break
        time.sleep(0.005)
    return results


class StepSource:
    """Frame sets offered one slot after the other, the next one only once the last one's hand
    came back (``advance``): every frame set is taken, in order, however slow the machine."""

    def __init__(self, sets: list[dict[int, np.ndarray]]) -> None:
        self.sets = sets
        self.offered = 0
        self.changed = threading.Condition()

    def advance(self, result: LiveHandResult) -> None:
        with self.changed:
            self.offered = min(result.slot + 1, len(self.sets) - 1)
            self.changed.notify_all()

    def __call__(self, after: int, timeout: float) -> tuple[int, Mapping[int, Frame]] | None:
        with self.changed:
            if not self.changed.wait_for(lambda: self.offered > after, timeout):
                return None
            slot = self.offered
        return slot, {c: Frame(data, time.time(), slot) for c, data in self.sets[slot].items()}


@pytest.mark.parametrize("workers", [1, 2])
def test_the_live_hand_equals_the_offline_pipeline_on_the_same_frames(
    sample: Session, yuyv_sets: list[dict[int, np.ndarray]], workers: int
) -> None:
    source = StepSource(yuyv_sets)
    results: list[LiveHandResult] = []

    def arrived(result: LiveHandResult) -> None:
        results.append(result)
        source.advance(result)

    with LiveHand(sample.calibration, source, on_result=arrived, workers=workers) as live:
        deadline = time.monotonic() + 120
        while len(results) < len(yuyv_sets) and time.monotonic() < deadline and not live.stats().error:
            time.sleep(0.01)
        stats = live.stats()
    assert stats.error is None
    assert [r.slot for r in results] == list(range(len(yuyv_sets)))
    assert stats.skipped == 0 and stats.stale == 0
    stage = FrameStage.create(sample.calibration, DEFAULT_PARAMETERS)
    hand = HandReconstructor(sample.calibration.hand_dimensions, sample.calibration.color_thresholds)
    for result, frames in zip(results, yuyv_sets, strict=True):
        images = {c: yuyv_to_bgr(f) for c, f in frames.items()}
        offline = hand.reconstruct(stage.run_images(result.slot, images).stereo.points, frame=result.slot)
        assert result.configuration.model_complete == offline.model_complete
        live_centres = np.array([p.position for p in result.configuration.joint_centres])
        offline_centres = np.array([p.position for p in offline.joint_centres])
        np.testing.assert_allclose(live_centres, offline_centres, atol=1e-9)
    assert sum(r.configuration.model_complete for r in results) >= len(results) - 1


def test_newer_frame_sets_win_over_older_ones(
    sample: Session, yuyv_sets: list[dict[int, np.ndarray]]
) -> None:
    # frames far faster than the pipeline: older frame sets are skipped, never queued
    source = ListSource(yuyv_sets * 20, interval=0.001)
    with LiveHand(sample.calibration, source) as live:
        results = _results_until(live, lambda r: bool(r) and r[-1].slot == len(source.sets) - 1)
        stats = live.stats()
    slots = [r.slot for r in results]
    assert slots == sorted(set(slots))
    assert stats.skipped > 0
    assert stats.processed + stats.skipped + stats.failed >= slots[-1] - slots[0]


def test_each_result_is_handed_on_as_it_arrives_with_the_workers_time(
    sample: Session, yuyv_sets: list[dict[int, np.ndarray]]
) -> None:
    source = ListSource(yuyv_sets, interval=0.2)
    arrived: list[LiveHandResult] = []
    with LiveHand(sample.calibration, source, on_result=arrived.append) as live:
        results = _results_until(live, lambda r: bool(r) and r[-1].slot == len(yuyv_sets) - 1)
        stats = live.stats()
    assert stats.error is None and results
    assert [r.slot for r in arrived] == sorted({r.slot for r in arrived})  # each once, in order
    assert {r.slot for r in results} <= {r.slot for r in arrived}  # every result polled was handed on
    assert all(0.0 < r.cpu_seconds <= r.seconds + 0.05 for r in arrived)  # CPU within the wall time
    assert stats.work > 0.0 and 0.0 < stats.cpu <= stats.work + 0.05


def test_a_recording_loses_no_frame_to_the_live_hand(sample: Session, tmp_path: Path) -> None:
    loop = SyntheticLoop.solid(4)
    # 3 s of frames may wait for the encoders (a machine busy with other work stalls them for a
    # moment); the live hand holds once a tenth of that waits, as with the default queue
    options = RecorderOptions(encode_queue=540)
    with Recorder(synthetic_cameras(loop), options=options) as recorder:
        recorder.start_session(tmp_path / "rec", sample.calibration)

        with LiveHand.for_recorder(sample.calibration, recorder) as live:
            deadline = time.monotonic() + 30
            while live.stats().processed < 10 and time.monotonic() < deadline and not live.stats().error:
                time.sleep(0.05)
            stats = live.stats()
        report = recorder.stop_session()
    assert stats.error is None and stats.processed >= 10
    latest = live.latest()
    assert latest is not None and not latest.configuration.model_complete  # grey frames: no hand
    assert all(c.discarded == 0 and c.dropped == 0 for c in report.cameras.values())


def test_a_calibration_the_hand_stage_cannot_use_is_reported_not_raised(sample: Session) -> None:
    broken = dataclasses.replace(sample.calibration, hand_dimensions=HandDimensions({}, 0.0, 0.0, None))
    with LiveHand(broken, lambda _after, _timeout: None) as live:
        deadline = time.monotonic() + 30
        while live.stats().error is None and time.monotonic() < deadline:
            time.sleep(0.05)
        stats = live.stats()
    assert stats.error is not None and "hand_dimensions.xml" in stats.error
    assert not stats.running


def test_frames_bigger_than_the_shared_memory_stop_it_with_the_reason(
    sample: Session, yuyv_sets: list[dict[int, np.ndarray]]
) -> None:
    source = ListSource(yuyv_sets, interval=0.05)
    with LiveHand(sample.calibration, source, max_frame_bytes=1000) as live:
        deadline = time.monotonic() + 30
        while live.stats().error is None and time.monotonic() < deadline:
            time.sleep(0.05)
        stats = live.stats()
    assert stats.error is not None and "camera 1" in stats.error and "640 x 480" in stats.error


def test_nothing_is_sent_while_the_recording_holds_it_back(
    sample: Session, yuyv_sets: list[dict[int, np.ndarray]]
) -> None:
    holding = threading.Event()
    holding.set()
    source = ListSource(yuyv_sets, interval=0.05)
    with LiveHand(sample.calibration, source, hold=holding.is_set) as live:
        deadline = time.monotonic() + 30
        while live.stats().held < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert live.stats().processed == 0 and live.stats().held >= 5
        holding.clear()
        while live.stats().processed < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert live.stats().processed >= 3


def test_frame_sets_of_any_size_are_taken(sample: Session, yuyv_sets: list[dict[int, np.ndarray]]) -> None:
    # a small frame set first, then VGA ones: the shared memory grows
    small = [{c: np.ascontiguousarray(f[:240, :640]) for c, f in yuyv_sets[0].items()}]
    source = ListSource(small + yuyv_sets[1:4], interval=0.3)
    with LiveHand(sample.calibration, source) as live:
        results = _results_until(live, lambda r: bool(r) and r[-1].slot == 3)
        stats = live.stats()
    assert stats.error is None and results[-1].configuration.model_complete


def test_a_hand_that_comes_after_a_newer_one_is_left_out(sample: Session) -> None:
    # two workers: the one given the older frame set may answer last
    arrived: list[LiveHandResult] = []
    live = LiveHand(sample.calibration, lambda _after, _timeout: None, on_result=arrived.append)
    config = HandReconstructor(
        sample.calibration.hand_dimensions, sample.calibration.color_thresholds
    ).reconstruct([], frame=0)
    for slot in (7, 5, 9):
        live._take(("result", (slot, config, {1: 0, 2: 0, 3: 0}, 0.03, 0.02)), time.time(), 0.04)
    stats = live.stats()
    assert [r.slot for r in arrived] == [7, 9]
    latest = live.latest()
    assert latest is not None and latest.slot == 9
    assert stats.processed == 3 and stats.stale == 1
