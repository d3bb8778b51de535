"""A recording killed with SIGKILL leaves a valid session missing at most ~1 s of frames."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from handle_app.core.session import Session

SCRIPT = """
import sys, time
sys.path.insert(0, {tests!r})
from handle_app.core.capture.recorder import Recorder
from handle_app.core.capture.synthetic import SyntheticLoop, synthetic_cameras
from helpers.sessions import thesis_calibration
recorder = Recorder(synthetic_cameras(SyntheticLoop.solid(2)))
recorder.open()
recorder.start_session({path!r}, thesis_calibration())
print("recording", flush=True)
time.sleep(60)
"""


def test_sigkill_mid_recording_leaves_an_openable_session(tmp_path: Path) -> None:
    path = tmp_path / "killed"
    tests = str(Path(__file__).parents[2])
    process = subprocess.Popen(
        [sys.executable, "-c", SCRIPT.format(tests=tests, path=str(path))],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": tests},
    )
    try:
        assert process.stdout is not None
        assert process.stdout.readline().strip() == "recording"
        time.sleep(2.0)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(10)
        if process.stdout is not None:
            process.stdout.close()
    session = Session.open(path)
    for camera_id, frames in session.frames.items():
        assert frames.frames, f"camera {camera_id} lists no frame"
        assert all(session.image_path(camera_id, f).is_file() for f in frames.frames)
        on_disk = len(list(session.camera_folder(camera_id).glob("*.jpg")))
        assert on_disk - len(frames.frames) <= 60  # at most a second unlisted
        assert len(frames.frames) >= 60  # ~2 s were recorded, at most ~1 s is lost
