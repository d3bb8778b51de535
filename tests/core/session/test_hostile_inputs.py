"""Hostile and careless inputs to the session readers and writers, one row per case.

Each row breaks a valid session one way and says what ``Session.open`` (or
``check``, or a writer) must answer: a typed error whose message names the file (and
element) and says what is wrong, never a hang, a silently wrong value or a file
replaced where it must not be. A new reader or writer adds its rows here.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import HandleError, OutputTargetError, SessionFormatError
from handle_app.core.session import Session, Severity
from handle_app.core.session.xmlio import write_bytes_atomic

Breaker = Callable[[Path], object]


def _replace(file: str, old: str, new: str, count: int = 1) -> Breaker:
    def edit(session: Path) -> None:
        path = session / file
        text = path.read_text()
        assert old in text, f"{old!r} not in {file}"
        path.write_text(text.replace(old, new, count))

    return edit


def _fifo(file: str) -> Breaker:
    def make(session: Path) -> None:
        (session / file).unlink()
        os.mkfifo(session / file)

    return make


def _link(file: str, target: str | Callable[[Path], Path]) -> Breaker:
    def make(session: Path) -> None:
        path = session / file
        goal = Path(target) if isinstance(target, str) else target(session)
        if path.is_dir() and not path.is_symlink():
            os.rename(path, goal)
        elif path.exists():
            goal.write_bytes(path.read_bytes())
            path.unlink()
        path.symlink_to(goal)

    return make


def _outside(session: Path) -> Path:
    return session.parent / f"outside-{session.name}"


def _first_matrix_duplicated(session: Path) -> None:
    path = session / "p1_stereo.xml"
    text = path.read_text()
    block = re.search(r"<K_left.*?</K_left>", text, re.S)
    assert block is not None
    path.write_text(text.replace(block.group(0), block.group(0) + "\n" + block.group(0), 1))


@dataclass(frozen=True)
class OpenCase:
    """``break_`` applied to a valid session makes ``Session.open`` raise a
    SessionFormatError on ``file`` whose message matches ``message``."""

    id: str
    break_: Breaker
    file: str
    message: str


OPEN_CASES = [
    OpenCase(
        "stereo-matrix-of-bytes",
        _replace("p1_stereo.xml", "<dt>d</dt>", "<dt>u</dt>"),
        "p1_stereo.xml",
        r"matrix type 'u' is not a floating-point type",
    ),
    OpenCase(
        "stereo-rms-not-a-number",
        lambda s: (s / "p1_stereo.xml").write_text(
            re.sub(r"<rms>.*?</rms>", "<rms>abc</rms>", (s / "p1_stereo.xml").read_text())
        ),
        "p1_stereo.xml",
        r"<rms>: value 'abc' is not a number \(a finite decimal",
    ),
    OpenCase(
        "stereo-duplicate-matrix",
        _first_matrix_duplicated,
        "p1_stereo.xml",
        r"element <K_left> appears 2 times",
    ),
    OpenCase(
        "stereo-doctype",
        _replace("p2_stereo.xml", "<opencv_storage>", "<!DOCTYPE opencv_storage>\n<opencv_storage>"),
        "p2_stereo.xml",
        r"<!DOCTYPE>",
    ),
    OpenCase(
        "stereo-no-xml-declaration",
        _replace("p2_stereo.xml", '<?xml version="1.0" encoding="UTF-8"?>', ""),
        "p2_stereo.xml",
        r"does not start with the XML declaration",
    ),
    OpenCase(
        "entity-in-unknown-element",
        _replace(
            "root.xml",
            "<session ",
            '<!DOCTYPE session [<!ENTITY e "x">]>\n<session ',
        ),
        "root.xml",
        r"<!DOCTYPE>",
    ),
    OpenCase(
        "length-with-underscore",
        _replace("hand_dimensions.xml", "<length>45.0</length>", "<length>4_5</length>"),
        "hand_dimensions.xml",
        r"'4_5' is not a number \(a finite decimal",
    ),
    OpenCase(
        "timestamp-going-back",
        _replace("cam_2/data.xml", 'timestamp="1765620000.033333"', 'timestamp="1765619999.000000"'),
        "cam_2/data.xml",
        r"before frame 0's .* cannot go back in time",
    ),
    OpenCase(
        "timestamp-negative",
        _replace("cam_1/data.xml", 'timestamp="1765620000.016667"', 'timestamp="-1.0"'),
        "cam_1/data.xml",
        r"timestamp -1.0 is negative",
    ),
    OpenCase(
        "calibration-index-named-by-root-is-broken",
        lambda s: (
            _replace("root.xml", 'file="calibration.xml"', 'file="other_calibration.xml"')(s),
            (s / "other_calibration.xml").write_text('<?xml version="1.0"?>\n<calibration>'),
        ),
        "other_calibration.xml",
        r"not well-formed XML",
    ),
    OpenCase(
        "root-is-a-fifo", _fifo("root.xml"), "root.xml", r"is a FIFO \(named pipe\), not a regular file"
    ),
    OpenCase(
        "data-is-a-fifo",
        _fifo("cam_3/data.xml"),
        "cam_3/data.xml",
        r"is a FIFO \(named pipe\), not a regular file",
    ),
    OpenCase(
        "data-links-to-dev-zero",
        _link("cam_3/data.xml", "/dev/zero"),
        "cam_3/data.xml",
        r"is a link to /dev/zero, outside the session folder",
    ),
    OpenCase(
        "stereo-links-out-of-the-session",
        _link("p1_stereo.xml", _outside),
        "p1_stereo.xml",
        r"outside the session folder \(named by calibration.xml\)",
    ),
    OpenCase(
        "camera-folder-links-out-of-the-session",
        _link("cam_1", _outside),
        "cam_1",
        r"outside the session folder \(named by root.xml\)",
    ),
]


@pytest.mark.parametrize("case", OPEN_CASES, ids=[c.id for c in OPEN_CASES])
def test_open_refuses(case: OpenCase, make_session) -> None:
    session = make_session()
    case.break_(session.path)
    with pytest.raises(SessionFormatError) as info:
        Session.open(session.path)
    assert info.value.file == case.file
    assert re.search(case.message, str(info.value)), str(info.value)


def _jpeg(width: int, height: int, *, grey: bool = False) -> bytes:
    image = np.zeros((height, width) if grey else (height, width, 3), np.uint8)
    ok, data = cv2.imencode(".jpg", image)
    assert ok
    return data.tobytes()


def _png() -> bytes:
    ok, data = cv2.imencode(".png", np.zeros((480, 640, 3), np.uint8))
    assert ok
    return data.tobytes()


IMAGE_CASES = {
    "wrong-size": (
        lambda _p: _jpeg(480, 640),
        r"image of frame 1 is 480x640 but the session records 640x480",
    ),
    "tiny": (lambda _p: _jpeg(1, 1), r"is 1x1 but the session records 640x480"),
    "quarter-size": (lambda _p: _jpeg(320, 240), r"is 320x240"),
    "greyscale": (lambda _p: _jpeg(640, 480, grey=True), r"greyscale JPEG; the cameras record colour"),
    "png": (lambda _p: _png(), r"is a PNG image, not a JPEG"),
    "empty": (lambda _p: b"", r"is empty"),
    "truncated": (lambda p: p.read_bytes()[: len(p.read_bytes()) // 2], r"truncated JPEG"),
}


@pytest.mark.parametrize("name", list(IMAGE_CASES))
def test_check_opens_every_image_header(name: str, make_session) -> None:
    session = make_session(frames=3)
    make, message = IMAGE_CASES[name]
    path = session.path / "cam_2" / "000001.jpg"
    path.write_bytes(make(path))
    issues = Session.open(session.path).check()
    assert [(i.severity, i.file) for i in issues] == [(Severity.ERROR, "cam_2/000001.jpg")]
    assert re.search(message, issues[0].message), issues[0].message


@pytest.mark.parametrize("kind", ["fifo", "folder", "link-out"])
def test_check_names_images_that_are_no_files(kind: str, make_session) -> None:
    session = make_session(frames=2)
    path = session.path / "cam_1" / "000000.jpg"
    path.unlink()
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "folder":
        path.mkdir()
    else:
        path.symlink_to("/dev/zero")
    issues = Session.open(session.path).check()
    assert [i.file for i in issues] == ["cam_1/000000.jpg"]
    expected = {"fifo": "FIFO", "folder": "folder", "link-out": "link out of the session"}[kind]
    assert expected in issues[0].message


# writers ---------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["fifo", "symlink", "folder", "device"])
def test_atomic_write_never_replaces_what_is_not_a_regular_file(kind: str, tmp_path: Path) -> None:
    target = tmp_path / "target"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "symlink":
        (tmp_path / "real").write_bytes(b"kept")
        target.symlink_to(tmp_path / "real")
    elif kind == "folder":
        target.mkdir()
    else:
        target = Path("/dev/null")
    before = os.lstat(target)
    with pytest.raises(OutputTargetError, match="handle-app writes only regular files"):
        write_bytes_atomic(target, b"new")
    after = os.lstat(target)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)
    if kind == "symlink":
        assert (tmp_path / "real").read_bytes() == b"kept"


def test_atomic_write_into_a_missing_folder_says_so(tmp_path: Path) -> None:
    with pytest.raises(OutputTargetError, match="does not exist"):
        write_bytes_atomic(tmp_path / "no" / "such" / "file.csv", b"x")


def test_session_knows_its_own_files(make_session) -> None:
    session = Session.open(make_session().path)
    for own in (
        "root.xml",
        "calibration.xml",
        "p1_stereo.xml",
        "cam_2/data.xml",
        "cam_2/000000.jpg",
        "output/x",
    ):
        assert session.is_own_file(session.path / own), own
    assert not session.is_own_file(session.path / "export" / "joint_angles.csv")
    assert not session.is_own_file(session.path.parent / "elsewhere.csv")


def test_every_case_is_a_handle_error() -> None:
    # the rows above raise typed errors: the CLI prints them as one line with exit 2
    assert issubclass(SessionFormatError, HandleError) and issubclass(OutputTargetError, HandleError)
