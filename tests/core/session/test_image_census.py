"""The image census remembers each usable image's header, and trusts it only for the same file."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import cv2
import numpy as np

from handle_app.core.session import Session
from handle_app.core.session.image_census import headers_cache_file


def _cut_end_marker_in_place(path: Path) -> None:
    """Make ``path`` a truncated JPEG of the same size and modification time."""
    info = path.stat()
    data = path.read_bytes()
    assert data.endswith(b"\xff\xd9")
    path.write_bytes(data[:-2] + b"AB")
    os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns))
    assert path.stat().st_size == info.st_size and path.stat().st_mtime_ns == info.st_mtime_ns


def _files_under(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_a_second_census_reads_only_the_images_that_changed(make_session) -> None:
    session = Session.open(make_session(frames=3).path)
    before = _files_under(session.path)
    first = session.image_census(2)
    assert (first.read, first.unusable, first.kinds) == (3, [], {"640x480 colour JPEG": 3})
    assert headers_cache_file(session.camera_folder(2)).is_file()
    assert _files_under(session.path) == before, "the census writes nothing into the session"
    again = session.image_census(2)
    assert (again.read, again.unusable, again.kinds) == (0, [], first.kinds)
    _cut_end_marker_in_place(session.camera_folder(2) / "000001.jpg")
    changed = session.image_census(2)
    assert changed.read == 1
    assert [(f.index, "truncated" in why) for f, why in changed.unusable] == [(1, True)]
    assert session.image_census(2).read == 1, "an unusable image is read again by every census"
    assert [i.file for i in session.check()] == ["cam_2/000001.jpg"]


def test_remembered_images_are_still_checked_against_the_session(make_session) -> None:
    session = Session.open(make_session(frames=2).path)
    session.image_census(1)
    ok, small = cv2.imencode(".jpg", np.zeros((48, 64, 3), np.uint8))
    assert ok
    (session.camera_folder(1) / "000001.jpg").write_bytes(small.tobytes())
    census = session.image_census(1)
    assert census.read == 1 and census.kinds == {"640x480 colour JPEG": 1, "64x48 colour JPEG": 1}
    again = session.image_census(1)
    assert again.read == 0 and [f.index for f, _why in again.unusable] == [1]
    assert "is 64x48 but the session records 640x480" in again.unusable[0][1]


def test_a_copied_session_reads_every_image_again(make_session, tmp_path: Path) -> None:
    original = Session.open(make_session(frames=3).path)
    original.image_census(3)
    copy = tmp_path / "copy"
    shutil.copytree(original.path, copy)  # sizes and modification times kept
    _cut_end_marker_in_place(copy / "cam_3" / "000002.jpg")
    census = Session.open(copy).image_census(3)
    assert census.read == 3
    assert [f.index for f, _why in census.unusable] == [2]


def test_a_headers_file_that_is_not_one_is_ignored(make_session) -> None:
    session = Session.open(make_session(frames=2).path)
    cache = headers_cache_file(session.camera_folder(1))
    cache.parent.mkdir(parents=True, exist_ok=True)
    cache.write_bytes(b"PK\x03\x04 not a zip")
    census = session.image_census(1)
    assert (census.read, census.unusable) == (2, [])
    assert session.image_census(1).read == 0, "rewritten"
    headers_cache_file(session.camera_folder(2)).mkdir()
    assert session.image_census(2).read == 2
    assert session.image_census(2).unusable == []


def test_a_read_only_session_or_cache_is_checked_all_the_same(make_session, image_headers_cache) -> None:
    session = Session.open(make_session(frames=2).path)
    folder = session.camera_folder(1)
    folder.chmod(0o555)
    try:
        assert session.image_census(1).unusable == []
        assert session.image_census(1).read == 0, "remembered outside the read-only session"
    finally:
        folder.chmod(0o755)
    image_headers_cache.chmod(0o555)
    try:
        census = session.image_census(2)
        assert (census.read, census.unusable) == (2, [])
        assert not headers_cache_file(session.camera_folder(2)).exists() or os.geteuid() == 0
    finally:
        image_headers_cache.chmod(0o755)
