"""The command line under hostile and careless use, one row per case: exit 2 with one
line naming the file for bad input or environment (never 70), nothing written where it
must not be, half-made sessions removed, closed pipes and SIGTERM ended cleanly."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from handle_app.cli.main import main
from handle_app.core.errors import SynthError
from handle_app.core.session import Session
from helpers.samples import copy_sample

HANDLE_APP = str(Path(sys.executable).parent / "handle-app")


@pytest.fixture
def processed(make_session) -> Session:
    session = make_session(frames=2)
    assert main(["process", "--workers", "1", str(session.path)]) == 1  # black frames: no hand
    return Session.open(session.path)


def _last_line(capsys: pytest.CaptureFixture[str]) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    return lines[-1] if lines else ""


def _under_a_file(_session: Path, tmp: Path) -> Path:
    (tmp / "plain").write_text("x")
    return tmp / "plain" / "x.csv"


def _linked_export_folder(session: Path, tmp: Path) -> Path:
    (tmp / "elsewhere").mkdir()
    (session / "export").symlink_to(tmp / "elsewhere")
    return session / "export" / "joint_angles.csv"


EXPORT_TARGETS: dict[str, tuple[Callable[[Path, Path], Path], str]] = {
    # name: the --output to give (from session and tmp folder), what the error says
    "a-folder": (lambda _s, t: t, "is a folder; handle-app writes only regular files"),
    "a-parent-that-is-a-file": (_under_a_file, "plain is a file, not a folder"),
    "a-device": (lambda _s, _t: Path("/dev/null"), "is a device"),
    "root-xml": (lambda s, _t: s / "root.xml", "is one of the session's own files"),
    "an-output-file": (lambda s, _t: s / "output" / "000000.xml", "is one of the session's own files"),
    "an-image": (lambda s, _t: s / "cam_1" / "000000.jpg", "is one of the session's own files"),
    "a-link-out-of-the-session": (_linked_export_folder, "its folder is a link out of the session"),
}


@pytest.mark.parametrize("name", list(EXPORT_TARGETS))
def test_export_refuses(name: str, processed: Session, tmp_path: Path, capsys) -> None:
    make, message = EXPORT_TARGETS[name]
    target = make(processed.path, tmp_path)
    before = target.read_bytes() if target.is_file() else None
    assert main(["export", str(processed.path), "--output", str(target)]) == 2
    line = _last_line(capsys)
    assert str(target) in line and message in line, line
    if before is not None:
        assert target.read_bytes() == before


def test_process_tells_what_it_did_with_a_killed_runs_leftovers(processed: Session, capsys) -> None:
    capsys.readouterr()
    aside = processed.path / ".output-old-killed"
    aside.mkdir()
    processed.output_folder.rename(aside / "output")
    assert main(["process", "--workers", "1", str(processed.path)]) == 2  # restored: results exist again
    err = capsys.readouterr().err
    assert "already holds 2 results; pass --overwrite" in err
    assert f"handle-app: note: {aside.name}: left by a processing run that was killed; this run moved" in err
    partial = processed.path / ".output-partial-killed"
    partial.mkdir()
    assert main(["process", "--workers", "1", "--overwrite", str(processed.path)]) == 1
    told = f"{partial.name}: left by a processing run that was killed; this run removed it"
    assert told in capsys.readouterr().out and not partial.exists()


def test_output_that_is_a_file_is_exit_2(make_session, capsys) -> None:
    session = make_session(frames=1)
    (session.path / "output").write_text("x")
    assert main(["process", "--workers", "1", str(session.path)]) == 2
    assert "is a file, not a folder" in _last_line(capsys)


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_session_is_exit_2(make_session, capsys) -> None:
    session = make_session(frames=1)
    session.path.chmod(0o555)
    try:
        assert main(["process", "--workers", "1", str(session.path)]) == 2
    finally:
        session.path.chmod(0o755)
    assert str(session.path) in _last_line(capsys)


def test_an_environment_error_is_exit_2_not_70(monkeypatch: pytest.MonkeyPatch, make_session, capsys) -> None:
    session = make_session(frames=1)

    def full_disk(*_args: object, **_kwargs: object) -> None:
        raise OSError(28, "No space left on device", str(session.path / "output"))

    monkeypatch.setattr("handle_app.core.pipeline.runner.process_session", full_disk)
    assert main(["process", str(session.path)]) == 2
    assert _last_line(capsys) == f"handle-app: error: {session.path / 'output'}: No space left on device"


def test_evaluate_rod_plot_into_a_missing_folder(processed: Session, tmp_path: Path, capsys) -> None:
    plot = tmp_path / "no" / "plot.png"
    assert main(["evaluate-rod", str(processed.path), "--plot", str(plot)]) == 2
    assert "does not exist" in _last_line(capsys)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--jpeg-quality", "500"], "--jpeg-quality: 500 is not from 1 to 100"),
        (["--fps", "inf"], "--fps: 'inf' is not a finite number"),
        (["--frames", "0"], "--frames: must be positive, is 0"),
        (["--noise", "nan"], "--noise: 'nan' is not a finite number"),
    ],
)
def test_synth_refuses_options_no_run_could_use(
    args: list[str], message: str, tmp_path: Path, capsys
) -> None:
    code = main(["synth", "--motion", "wrist", "--frames", "2", *args, str(tmp_path / "s")])
    assert code == 2
    assert message in _last_line(capsys)
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("error", [SynthError("the renderer failed"), KeyboardInterrupt()])
def test_a_failed_synth_leaves_no_half_made_session(
    error: BaseException, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    target = tmp_path / "s"

    def half_made(path: Path, *_args: object, **_kwargs: object) -> None:
        (Path(path) / "cam_1").mkdir(parents=True)
        (Path(path) / "root.xml").write_text("<session/>")
        raise error

    monkeypatch.setattr("handle_app.core.synth.synthesize.synthesize_session", half_made)
    code = main(["synth", "--motion", "wrist", "--frames", "2", str(target)])
    assert code == (2 if isinstance(error, SynthError) else 130)
    assert not target.exists()


def test_a_failed_synth_into_an_empty_folder_empties_it_again(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    target = tmp_path / "s"
    target.mkdir()

    def half_made(path: Path, *_args: object, **_kwargs: object) -> None:
        (Path(path) / "root.xml").write_text("<session/>")
        raise SynthError("the renderer failed")

    monkeypatch.setattr("handle_app.core.synth.synthesize.synthesize_session", half_made)
    assert main(["synth", "--motion", "wrist", "--frames", "2", str(target)]) == 2
    assert target.is_dir() and not any(target.iterdir())


def test_a_closed_pipe_ends_quietly(processed: Session) -> None:
    reader, writer = os.pipe()
    os.close(reader)  # the reader is gone before anything is written: `| head -0`
    result = subprocess.run(
        [HANDLE_APP, "check", str(processed.path)],
        check=False,
        stdout=writer,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
    )
    os.close(writer)
    assert result.returncode == 141, result.stderr
    assert "Traceback" not in result.stderr and "internal error" not in result.stderr


def _descendants(pid: int) -> set[int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            parent = int(stat.rsplit(")", 1)[1].split()[1])
            children.setdefault(parent, []).append(int(entry))
    found, todo = set(), [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in found:
                found.add(child)
                todo.append(child)
    return found


def _alive(pids: set[int]) -> set[int]:
    alive = set()
    for pid in pids:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            alive.add(pid)
    return alive


def _start_processing(session: Path) -> tuple[subprocess.Popen[str], set[int]]:
    process = subprocess.Popen(
        [HANDLE_APP, "process", "--workers", "2", str(session)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    workers: set[int] = set()
    while time.monotonic() < deadline and len(workers) < 3:  # the forkserver and two workers
        time.sleep(0.2)
        workers = _descendants(process.pid)
        assert process.poll() is None, process.stderr.read() if process.stderr else ""
    assert len(workers) >= 3, "the pool did not start"
    return process, workers


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGKILL], ids=["sigterm", "sigkill"])
def test_a_killed_run_leaves_no_workers_and_the_next_run_cleans_up(how: int, tmp_path: Path) -> None:
    session = copy_sample("tip-to-tip", tmp_path / "s")
    process, workers = _start_processing(session)
    process.send_signal(how)
    code = process.wait(timeout=60)
    stderr = process.stderr.read() if process.stderr else ""
    if process.stderr:
        process.stderr.close()
    deadline = time.monotonic() + 20
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _alive(workers), "worker processes outlived the run"
    if how == signal.SIGTERM:
        assert code == 130 and "interrupted" in stderr, stderr
        assert not list(session.glob(".output-*"))  # cleaned up like Ctrl-C
    else:
        assert code == -signal.SIGKILL
    assert main(["process", "--workers", "1", "--frames", "0:1", str(session)]) in (0, 1)
    assert not list(session.glob(".output-*"))


def test_calibrate_pair_output_is_checked_before_the_work(tmp_path: Path, capsys) -> None:
    board = ["--board", "9x6", "--square", "25"]
    code = main(["calibrate-pair", str(tmp_path), str(tmp_path), *board, "--output", str(tmp_path)])
    assert code == 2
    assert "is a folder; handle-app writes only regular files" in _last_line(capsys)


def test_a_failed_recording_leaves_no_half_made_session(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    from handle_app.core.capture.recorder import Recorder
    from handle_app.core.errors import CaptureError

    target = tmp_path / "rec"

    def half_made(_self: object, path: Path, *_args: object, **_kwargs: object) -> None:
        (Path(path) / "cam_1").mkdir(parents=True)
        raise CaptureError("camera 2 stopped delivering frames")

    monkeypatch.setattr(Recorder, "start_session", half_made)
    assert main(["record", "--source", "synthetic", "--seconds", "1", "--output", str(target)]) == 2
    assert not target.exists()


def test_synth_of_a_motion_without_glove_does_not_count_glove_markers(tmp_path: Path, capsys) -> None:
    assert main(["synth", "--motion", "rod", "--frames", "1", "--workers", "1", str(tmp_path / "rod")]) == 0
    out = capsys.readouterr().out
    assert "no glove in this motion" in out and "camera 1: 0" not in out


def test_check_lists_what_the_images_are(make_session, capsys) -> None:
    session = make_session(frames=3)
    (session.path / "cam_2" / "000001.jpg").write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(40))
    assert main(["check", str(session.path)]) == 1
    captured = capsys.readouterr()
    assert "camera 1: 3 images: 3 640x480 colour JPEG" in captured.out
    assert "camera 2: 3 images: 2 640x480 colour JPEG; 1 not usable" in captured.out
    assert "cam_2/000001.jpg: image of frame 1 is a PNG image, not a JPEG" in captured.err


def test_a_session_that_cannot_be_locked_is_exit_2(make_session, capsys) -> None:
    session = make_session(frames=1)
    (session.path / ".handle-app.lock").mkdir()  # stands in for a folder handle-app cannot write
    assert main(["process", "--workers", "1", str(session.path)]) == 2
    assert "cannot lock the session for writing" in _last_line(capsys)
    assert not (session.path / "output").exists()
