"""The recorder with synthetic cameras: matching, drops, sessions, snapshots, faults."""

from __future__ import annotations

import errno
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.capture.encoder import yuyv_to_bgr
from handle_app.core.capture.faults import FaultKind
from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.replay import replay_cameras
from handle_app.core.capture.session_metadata import applied_controls
from handle_app.core.capture.simulate import parse_faults
from handle_app.core.capture.source import Frame
from handle_app.core.capture.synthetic import DropPlan, SyntheticCamera, SyntheticLoop, synthetic_cameras
from handle_app.core.capture.watchdog import WatchdogLimits
from handle_app.core.capture.writer import REPORT_FILE, SessionWriter
from handle_app.core.errors import CaptureError, SessionExistsError
from handle_app.core.session import CalibrationSet, Session
from helpers.sessions import thesis_calibration


@pytest.fixture(scope="module")
def calibration() -> CalibrationSet:
    return thesis_calibration()


def _record(cameras: dict, path: Path, calibration: CalibrationSet, seconds: float, **options: object):
    with Recorder(cameras, options=RecorderOptions(**options)) as recorder:  # type: ignore[arg-type]
        recorder.start_session(path, calibration)
        time.sleep(seconds)
        stats = recorder.stats()
        report = recorder.stop_session()
    return report, stats


def test_a_clean_recording_is_complete_and_valid(tmp_path: Path, calibration: CalibrationSet) -> None:
    loop = SyntheticLoop.solid(4)
    report, live = _record(synthetic_cameras(loop, jitter=0.005), tmp_path / "s", calibration, 1.5)
    assert live.recording and live.fault is None
    assert report.ok and report.frame_sets == report.complete
    assert 80 <= report.frame_sets <= 110
    session = Session.open(tmp_path / "s")
    for camera_id, frames in session.frames.items():
        assert frames.indices() == list(range(report.frame_sets))
        stamps = np.array([f.timestamp for f in frames.frames])
        assert np.median(np.diff(stamps)) == pytest.approx(1 / 60, abs=0.002)
        first = session.image_path(camera_id, frames.frames[0])
        image = cv2.imread(str(first))
        assert image is not None
        # the image is the loop frame of its slot (luma 16 + 20 k + 5 c), through YUYV -> BGR -> JPEG
        expected = [yuyv_to_bgr(loop.frame(camera_id, k))[0, 0].astype(int) for k in range(4)]
        assert min(np.abs(image[5, 5].astype(int) - e).max() for e in expected) <= 3
    for frame_set in session.frame_sets():  # the three frames of a set are of the same loop frame
        images = [cv2.imread(str(session.image_path(c, f))) for c, f in frame_set.frames.items() if f]
        levels = [int(i[5, 5, 1]) for i in images if i is not None]
        assert max(levels) - min(levels) <= 14  # cameras differ by 5 levels of luma, loop frames by 20
        if frame_set.index > 3:
            break
    assert (tmp_path / "s" / REPORT_FILE).is_file()


def test_drops_leave_sets_incomplete_and_are_counted(tmp_path: Path, calibration: CalibrationSet) -> None:
    loop = SyntheticLoop.solid(2)
    drops = {
        1: DropPlan(frozenset({30, 31}), sequence_gap=True),
        3: DropPlan(frozenset({45}), sequence_gap=False),
    }
    report, _ = _record(synthetic_cameras(loop, jitter=0.003, drops=drops), tmp_path / "s", calibration, 1.5)
    cams = report.cameras
    assert (cams[1].dropped_sequence, cams[1].dropped_timestamp) == (2, 0)
    assert (cams[3].dropped_sequence, cams[3].dropped_timestamp) == (0, 1)
    assert cams[2].dropped == 0
    session = Session.open(tmp_path / "s")
    incomplete = [s.index for s in session.frame_sets() if not s.complete]
    missing_1 = set(range(report.frame_sets)) - set(session.frames[1].indices())
    missing_3 = set(range(report.frame_sets)) - set(session.frames[3].indices())
    assert len(missing_1) == 2 and max(missing_1) - min(missing_1) == 1
    assert len(missing_3) == 1 and sorted(incomplete) == sorted(missing_1 | missing_3)
    text = (tmp_path / "s" / REPORT_FILE).read_text()
    assert f'<drop index="{min(missing_1)}" count="2" kind="sequence"/>' in text
    assert f'<drop index="{min(missing_3)}" count="1" kind="timestamp"/>' in text


def test_several_sessions_and_a_snapshot_in_one_run(tmp_path: Path, calibration: CalibrationSet) -> None:
    with Recorder(synthetic_cameras(SyntheticLoop.solid(3))) as recorder:
        for name in ("a", "b"):
            recorder.start_session(tmp_path / name, calibration)
            with pytest.raises(CaptureError, match="already recording"):
                recorder.start_session(tmp_path / "c", calibration)
            time.sleep(0.4)
            assert recorder.stop_session().ok
        snapshot = recorder.snapshot(tmp_path / "snapshots")
        with pytest.raises(SessionExistsError):
            recorder.start_session(tmp_path / "a", calibration)
    assert sorted(snapshot.files) == [1, 2, 3]
    assert all(cv2.imread(str(p)).shape == (480, 640, 3) for p in snapshot.files.values())
    assert all(len(Session.open(tmp_path / n).frames[2].frames) > 10 for n in ("a", "b"))


def test_a_slow_disk_makes_the_recorder_discard_by_policy(
    tmp_path: Path, calibration: CalibrationSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    slow = SessionWriter._write_image

    def crawl(path: Path, data: bytes) -> None:
        time.sleep(0.05)  # 20 images per second for 180 offered
        slow(path, data)

    monkeypatch.setattr(SessionWriter, "_write_image", staticmethod(crawl))
    report, live = _record(
        synthetic_cameras(SyntheticLoop.solid(2)),
        tmp_path / "s",
        calibration,
        1.2,
        encode_queue=12,
        write_queue=6,
    )
    assert live.falling_behind and not report.ok
    assert live.encode_queue.high_water <= 12 and live.write_queue.high_water <= 6
    discarded = sum(c.discarded for c in report.cameras.values())
    written = sum(c.written for c in report.cameras.values())
    recorded = sum(c.recorded for c in report.cameras.values())
    assert discarded > 0 and written + discarded == recorded
    session = Session.open(tmp_path / "s")
    assert sum(len(f.frames) for f in session.frames.values()) == written
    assert "<discard index=" in (tmp_path / "s" / REPORT_FILE).read_text()


def test_a_full_disk_stops_cleanly_and_keeps_what_was_written(
    tmp_path: Path, calibration: CalibrationSet, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = SessionWriter._write_image
    count = {"n": 0}

    def fill(path: Path, data: bytes) -> None:
        count["n"] += 1
        if count["n"] > 60:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(path, data)

    monkeypatch.setattr(SessionWriter, "_write_image", staticmethod(fill))
    with Recorder(synthetic_cameras(SyntheticLoop.solid(2))) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        deadline = time.monotonic() + 3
        while recorder.fault is None and time.monotonic() < deadline:
            recorder.wait(0.1)
        report = recorder.stop_session()
    assert report.fault is not None and "the disk is full" in report.fault
    session = Session.open(tmp_path / "s")
    listed = sum(len(f.frames) for f in session.frames.values())
    assert listed == 60
    assert all(session.image_path(c, f).is_file() for c, fs in session.frames.items() for f in fs.frames)


class Unplugged(SyntheticCamera):
    """A synthetic camera that fails like an unplugged V4L2 camera after ``fail_after`` frames."""

    fail_after = 30
    delivered = 0

    def read(self, timeout: float) -> Frame | None:
        if self.delivered >= self.fail_after:
            raise CaptureError("/dev/video2: the camera was unplugged or stopped responding (No such device)")
        frame = super().read(timeout)
        self.delivered += frame is not None
        return frame


def test_a_camera_unplugged_mid_recording(tmp_path: Path, calibration: CalibrationSet) -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(2))
    broken = Unplugged(cameras[3].loop, 3, cameras[3].clock)
    cameras_with_fault = {1: cameras[1], 2: cameras[2], 3: broken}
    with Recorder(cameras_with_fault) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        deadline = time.monotonic() + 3
        while recorder.fault is None and time.monotonic() < deadline:
            recorder.wait(0.1)
        assert recorder.fault is not None and "/dev/video2" in recorder.fault
        report = recorder.stop_session()
        with pytest.raises(CaptureError, match="/dev/video2"):
            recorder.start_session(tmp_path / "t", calibration)
    assert report.cameras[3].error is not None
    session = Session.open(tmp_path / "s")
    assert 0 < len(session.frames[3].frames) <= 30
    assert len(session.frames[2].frames) >= len(session.frames[3].frames)


def test_fewer_than_three_cameras_is_refused() -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(1))
    with pytest.raises(CaptureError, match="cameras 1, 2 and 3; it was given 1, 2"):
        Recorder({1: cameras[1], 2: cameras[2]})


def test_an_open_recorder_leaves_opencv_one_thread() -> None:
    # the encoders are threads of their own: OpenCV's pool would only spin beside them
    before = cv2.getNumThreads()
    cv2.setNumThreads(2)
    try:
        with Recorder(synthetic_cameras(SyntheticLoop.solid(2))):
            assert cv2.getNumThreads() == 1
    finally:
        cv2.setNumThreads(before)


def test_a_silent_camera_is_named_at_start(tmp_path: Path, calibration: CalibrationSet) -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(1), drops={2: DropPlan(range(100000))})
    with (
        Recorder(cameras, options=RecorderOptions(anchor_timeout=0.5)) as recorder,
        pytest.raises(CaptureError, match=r"camera 2 \(synthetic:solid\) delivered no frame"),
    ):
        recorder.start_session(tmp_path / "s", calibration)
    assert not (tmp_path / "s").exists()


def test_replay_reproduces_a_recording_at_its_pace(tmp_path: Path, calibration: CalibrationSet) -> None:
    drops = {2: DropPlan(frozenset({20}))}
    _record(synthetic_cameras(SyntheticLoop.solid(4), drops=drops), tmp_path / "a", calibration, 0.8)
    original = Session.open(tmp_path / "a")
    cameras = replay_cameras(original)
    with Recorder(cameras) as recorder:
        recorder.start_session(tmp_path / "b", calibration)
        started = time.monotonic()
        while not recorder.sources_ended and time.monotonic() - started < 5:
            recorder.wait(0.2)
        report = recorder.stop_session()
    replayed = Session.open(tmp_path / "b")
    # the frames delivered before the timeline is anchored and the session starts are not
    # recorded: about 0.1 s on a quiet machine, up to ~0.3 s when the CPU is busy
    assert (
        len(original.frames[2].frames) - 20
        <= len(replayed.frames[2].frames)
        <= len(original.frames[2].frames)
    )
    assert report.cameras[2].dropped == 1
    a = np.diff([f.timestamp for f in original.frames[1].frames])
    b = np.diff([f.timestamp for f in replayed.frames[1].frames])
    assert np.median(b) == pytest.approx(np.median(a), abs=0.002)
    assert threading.active_count() < 20


def _until(recorder: Recorder, done: object, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while not done() and time.monotonic() < deadline:  # type: ignore[operator]
        time.sleep(0.05)


def test_a_stall_is_reported_within_half_a_second_and_the_others_keep_every_frame(
    tmp_path: Path, calibration: CalibrationSet
) -> None:
    plan = parse_faults("stall=2@0.8+0.9")
    cameras = synthetic_cameras(SyntheticLoop.solid(2), faults=plan)
    with Recorder(cameras) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        cameras[1].clock.epoch = recorder.session_start
        _until(recorder, lambda: recorder.stats().faults, 2.0)
        live = recorder.stats()
        _until(recorder, lambda: not recorder.stats().faults[0].ongoing, 2.0)
        time.sleep(0.5)
        report = recorder.stop_session()
    (stall,) = live.faults
    assert stall.camera == 2 and stall.kind is FaultKind.STALL and stall.ongoing
    assert stall.offset == pytest.approx(0.8, abs=0.05)
    assert stall.reported is not None and stall.reported - stall.start <= 0.5 + 0.05
    assert live.cameras[2].state == "stalled" and live.cameras[2].measured_fps == 0.0
    (ended,) = report.faults
    assert ended.duration == pytest.approx(0.9, abs=0.05)
    assert not report.ok and report.fault is None  # the recording went on
    assert report.cameras[1].written == report.cameras[3].written == report.frame_sets
    assert report.cameras[2].written == pytest.approx(report.frame_sets - 54, abs=2)
    text = (tmp_path / "s" / REPORT_FILE).read_text()
    assert '<fault camera="2" kind="stall"' in text and 'duration="0.9' in text


def test_a_camera_that_never_recovers_is_given_up_and_recording_stops(
    tmp_path: Path, calibration: CalibrationSet
) -> None:
    plan = parse_faults("stall=3@0.3+60")
    options = RecorderOptions(watchdog=WatchdogLimits(stall=0.3, lost=0.8))
    with Recorder(synthetic_cameras(SyntheticLoop.solid(2), faults=plan), options=options) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        _until(recorder, lambda: recorder.fault is not None, 3.0)
        report = recorder.stop_session()
    assert report.fault is not None and "camera 3" in report.fault and "given up" in report.fault
    assert [f.kind for f in report.faults] == [FaultKind.STALL, FaultKind.LOST]
    assert Session.open(tmp_path / "s").frames[1].frames


def test_a_granted_rate_other_than_asked_is_refused_before_recording() -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(1), faults=parse_faults("fps=2:30"))
    with pytest.raises(
        CaptureError, match=r"camera 2 \(synthetic:solid\) runs at 30 fps, not the 60 fps asked"
    ):
        Recorder(cameras).open()


def test_a_measured_rate_off_the_granted_one_is_a_fault(tmp_path: Path, calibration: CalibrationSet) -> None:
    plan = parse_faults("drift=1:40000")  # 4 % fast: the driver says 60, the camera runs 62.4
    options = RecorderOptions(watchdog=WatchdogLimits(rate_settle=0.6))
    with Recorder(synthetic_cameras(SyntheticLoop.solid(1), faults=plan), options=options) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        _until(recorder, lambda: recorder.stats().faults, 2.5)
        report = recorder.stop_session()
    rate = [f for f in report.faults if f.kind is FaultKind.RATE]
    assert [f.camera for f in rate] == [1] and "62.4" in rate[0].message


def test_counted_drops_are_faults_with_their_frame_sets(tmp_path: Path, calibration: CalibrationSet) -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(1), faults=parse_faults("drop=3@0.5+4"))
    with Recorder(cameras) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        cameras[1].clock.epoch = recorder.session_start
        time.sleep(1.0)
        report = recorder.stop_session()
    (drop,) = report.faults
    assert drop.camera == 3 and drop.kind is FaultKind.DROP and "lost 4 frames" in drop.message
    assert report.cameras[3].dropped_sequence == 4
    assert report.cameras[3].written == report.frame_sets - 4


def test_an_unplugged_camera_leaves_an_intact_session(tmp_path: Path, calibration: CalibrationSet) -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(2), faults=parse_faults("unplug=1@0.6"))
    with Recorder(cameras) as recorder:
        recorder.start_session(tmp_path / "s", calibration)
        cameras[1].clock.epoch = recorder.session_start
        _until(recorder, lambda: recorder.fault is not None, 2.0)
        report = recorder.stop_session()
    assert report.fault is not None and "synthetic camera 1: the camera was unplugged" in report.fault
    (lost,) = report.faults
    assert lost.camera == 1 and lost.kind is FaultKind.LOST and lost.offset == pytest.approx(0.6, abs=0.05)
    session = Session.open(tmp_path / "s")
    assert 30 <= len(session.frames[1].frames) <= 38
    assert all(session.image_path(c, f).is_file() for c, fs in session.frames.items() for f in fs.frames)
    assert all(issue.severity.value != "error" for issue in session.check(images=True))


def test_the_session_stores_each_cameras_applied_controls(
    tmp_path: Path, calibration: CalibrationSet
) -> None:
    cameras = synthetic_cameras(SyntheticLoop.solid(1))
    cameras[2].set_control("gain", 33)
    _record(cameras, tmp_path / "s", calibration, 0.3)
    description = Session.open(tmp_path / "s").description
    assert applied_controls(description.camera(2).extras)["gain"] == 33
    assert applied_controls(description.camera(1).extras)["gain"] == 20
