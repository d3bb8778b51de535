"""Hostile and careless inputs to processing, one row per case: one bad frame stops
nothing, results are replaced only by a complete run with ``overwrite``, files handle-app
did not write are never deleted, one writer per session, a killed run's leftovers."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import SessionBusyError, SessionError, SessionExistsError
from handle_app.core.pipeline.runner import FrameRange, ProcessingOptions, process_session
from handle_app.core.session import Session, Severity
from handle_app.core.session.lock import LOCK_FILE, session_lock
from handle_app.core.session.output import read_hand_configuration
from handle_app.core.session.stereo import write_stereo


def _jpeg(width: int, height: int, *, grey: bool = False) -> bytes:
    ok, data = cv2.imencode(".jpg", np.zeros((height, width) if grey else (height, width, 3), np.uint8))
    assert ok
    return data.tobytes()


def _fifo(path: Path) -> None:
    path.unlink()
    os.mkfifo(path)


def _link_out(path: Path) -> None:
    outside = path.parents[2] / f"outside-{path.name}"
    outside.write_bytes(path.read_bytes())
    path.unlink()
    path.symlink_to(outside)


BAD_FRAMES: dict[str, tuple[int, int, Callable[[Path], object], str]] = {
    # name: frame set, camera, how the image is broken, what its problem says
    "wrong-size": (
        0,
        1,
        lambda p: p.write_bytes(_jpeg(480, 640)),
        "is 480x640 but the session records 640x480",
    ),
    "greyscale": (1, 2, lambda p: p.write_bytes(_jpeg(640, 480, grey=True)), "greyscale JPEG"),
    "png": (
        2,
        3,
        lambda p: p.write_bytes(cv2.imencode(".png", np.zeros((4, 4, 3), np.uint8))[1].tobytes()),
        "PNG",
    ),
    "fifo": (3, 1, _fifo, "FIFO"),
    "empty": (4, 2, lambda p: p.write_bytes(b""), "is empty"),
    "truncated": (5, 3, lambda p: p.write_bytes(p.read_bytes()[:100]), "truncated JPEG"),
    "link-out": (6, 2, _link_out, "out of the session"),
}


@pytest.mark.parametrize("workers", [1, 2])
def test_one_bad_frame_stops_nothing(workers: int, make_session) -> None:
    session = make_session(frames=len(BAD_FRAMES) + 1)
    for frame, camera, breaker, _message in BAD_FRAMES.values():
        breaker(session.camera_folder(camera) / f"{frame:06d}.jpg")
    session = Session.open(session.path)
    summary = process_session(session, ProcessingOptions(workers=workers))
    assert summary.frame_sets == len(BAD_FRAMES) + 1  # every frame set, the good one too
    for name, (frame, camera, _breaker, message) in BAD_FRAMES.items():
        problems = read_hand_configuration(session.output_path(frame)).problems
        named = [p for p in problems if p.stage == "image" and p.camera == camera]
        assert named and named[0].file == f"cam_{camera}/{frame:06d}.jpg", name
        assert message in named[0].message, (name, named[0].message)


def test_an_image_linked_inside_the_session_is_read(make_session) -> None:
    session = make_session(frames=2)
    image = session.camera_folder(1) / "000001.jpg"
    image.unlink()
    image.symlink_to(session.camera_folder(1) / "000000.jpg")
    session = Session.open(session.path)
    assert not session.check()
    process_session(session, ProcessingOptions(workers=1))
    problems = read_hand_configuration(session.output_path(1)).problems
    assert not [p for p in problems if p.stage == "image"]


@pytest.fixture
def processed(make_session) -> Session:
    session = Session.open(make_session(frames=3).path)
    process_session(session, ProcessingOptions(workers=1))
    return session


def _results(session: Session) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(session.output_folder.iterdir()) if p.is_file()}


def test_files_handle_app_did_not_write_are_never_deleted(processed: Session) -> None:
    (processed.output_folder / "notes.txt").write_text("mine")
    (processed.output_folder / "plots").mkdir()
    (processed.output_folder / "plots" / "fig.png").write_bytes(b"png")
    before = _results(processed)
    with pytest.raises(SessionExistsError, match="pass --overwrite"):
        process_session(processed, ProcessingOptions(workers=1))
    with pytest.raises(SessionExistsError, match=r"did not write \(notes.txt, plots/\)"):
        process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    assert _results(processed) == before
    # a range run replaces its results one by one and keeps the rest
    process_session(processed, ProcessingOptions(workers=1, frames=FrameRange(1, 1), overwrite=True))
    assert (processed.output_folder / "notes.txt").read_text() == "mine"
    assert (processed.output_folder / "plots" / "fig.png").read_bytes() == b"png"


def test_foreign_files_alone_also_block_a_whole_run(make_session) -> None:
    session = Session.open(make_session(frames=2).path)
    session.output_folder.mkdir()
    (session.output_folder / "notes.txt").write_text("mine")
    with pytest.raises(SessionExistsError, match=r"notes\.txt"):
        process_session(session, ProcessingOptions(workers=1))
    assert (session.output_folder / "notes.txt").read_text() == "mine"


def test_a_cancelled_rerun_keeps_the_old_results(processed: Session) -> None:
    before = _results(processed)
    summary = process_session(
        processed, ProcessingOptions(workers=1, overwrite=True), stop_requested=lambda: True
    )
    assert summary.cancelled and summary.kept_previous and summary.frame_sets == 1
    assert "earlier results were kept" in summary.report()
    assert _results(processed) == before
    assert not list(processed.path.glob(".output-*"))


def test_a_cancelled_first_run_keeps_what_it_made(make_session) -> None:
    session = Session.open(make_session(frames=3).path)
    summary = process_session(session, ProcessingOptions(workers=1), stop_requested=lambda: True)
    assert summary.cancelled and not summary.kept_previous
    assert sorted(p.name for p in session.output_folder.glob("*.xml")) == ["000000.xml"]


@pytest.mark.parametrize("kind", ["link", "file"])
def test_output_must_be_a_folder_of_the_session(kind: str, make_session, tmp_path: Path) -> None:
    session = Session.open(make_session(frames=2).path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    if kind == "link":
        session.output_folder.symlink_to(elsewhere)
    else:
        session.output_folder.write_text("not a folder")
    with pytest.raises(SessionError, match="symbolic link" if kind == "link" else "is a file"):
        process_session(session, ProcessingOptions(workers=1))
    assert not any(elsewhere.iterdir())
    assert any(i.file == "output" and i.severity is Severity.ERROR for i in session.check())


def test_one_writer_per_session(processed: Session) -> None:
    before = _results(processed)
    busy = rf"being written by pid {os.getpid()} on host .*; try again when it ends"
    with session_lock(processed.path), pytest.raises(SessionBusyError, match=busy):
        process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    assert _results(processed) == before
    assert not (processed.path / LOCK_FILE).exists()


def test_a_killed_writer_leaves_no_live_lock(processed: Session) -> None:
    holder = textwrap.dedent(
        f"""
        import sys, time
        from handle_app.core.session.lock import session_lock
        with session_lock({str(processed.path)!r}):
            print("locked", flush=True)
            time.sleep(60)
        """
    )
    process = subprocess.Popen([sys.executable, "-c", holder], stdout=subprocess.PIPE, text=True)
    try:
        assert process.stdout is not None and process.stdout.readline().strip() == "locked"
        with pytest.raises(SessionBusyError, match=f"pid {process.pid} "):
            process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
        if process.stdout is not None:
            process.stdout.close()
    assert (processed.path / LOCK_FILE).exists()  # the file stays, the lock does not
    process_session(processed, ProcessingOptions(workers=1, overwrite=True))


def _told(session: Session, name: str) -> str:
    """What ``handle-app check`` says of the leftover ``name``."""
    (issue,) = [i for i in session.check() if i.file == name]
    return issue.message


def test_leftovers_of_a_killed_run_are_reported_and_removed(processed: Session) -> None:
    partial = processed.path / ".output-partial-killed"
    partial.mkdir()
    (partial / "000000.xml").write_bytes(b"half")
    assert "the next run removes it" in _told(processed, partial.name)
    summary = process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    assert not partial.exists()
    assert not any(i.file.startswith(".output-") for i in processed.check())
    assert summary.leftovers == [
        f"{partial.name}: left by a processing run that was killed; this run removed it"
    ]
    assert summary.leftovers[0] in summary.report()  # the user is told what check foretold


def test_a_leftover_holding_the_users_files_is_kept_and_the_run_says_so(processed: Session) -> None:
    partial = processed.path / ".output-partial-killed"
    partial.mkdir()
    (partial / "000000.xml").write_bytes(b"half")
    (partial / "notes.txt").write_text("mine")
    assert "the next run keeps the folder" in _told(processed, partial.name)
    assert "(notes.txt)" in _told(processed, partial.name)
    summary = process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    assert (partial / "notes.txt").read_text() == "mine"
    (told,) = summary.leftovers
    assert told.startswith(f"{partial.name}: ") and "this run kept the folder" in told and "notes.txt" in told
    assert told in summary.report()


def test_an_old_output_moved_aside_by_a_killed_run_is_restored(processed: Session) -> None:
    before = _results(processed)
    aside = processed.path / ".output-old-killed"
    aside.mkdir()
    processed.output_folder.rename(aside / "output")
    assert "the next run moves the old output/ it held back into place and removes it" in _told(
        processed, aside.name
    )
    with pytest.raises(SessionExistsError) as refused:  # restored, so there are results again
        process_session(processed, ProcessingOptions(workers=1))
    assert _results(processed) == before and not aside.exists()
    assert refused.value.__notes__ == [  # the run stopped, and still says what it did
        f"{aside.name}: left by a processing run that was killed; this run moved the old output/ "
        "it held back into place and removed it"
    ]


def test_results_of_another_calibration_are_stale(processed: Session) -> None:
    assert not [i for i in processed.check() if "stale" in i.message]
    stereo = processed.calibration.stereo[1]
    stereo.rms = 0.5
    write_stereo(processed.path / "p1_stereo.xml", stereo)
    stale = processed.stale_results()
    assert stale is not None and stale.frames == [0, 1, 2] and stale.changed_files == ["p1_stereo.xml"]
    warnings = [i.message for i in Session.open(processed.path).check() if "stale" in i.message]
    assert warnings and "p1_stereo.xml changed" in warnings[0]
    process_session(processed, ProcessingOptions(workers=1, frames=FrameRange(0, 0), overwrite=True))
    stale = processed.stale_results()
    assert stale is not None and stale.frames == [1, 2]
    process_session(processed, ProcessingOptions(workers=1, overwrite=True))
    assert processed.stale_results() is None
