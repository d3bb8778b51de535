"""Strict parsing and atomic writing."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.session.xmlio import (
    atomic_output,
    parse_xml_bytes,
    write_bytes_atomic,
    write_bytes_unsynced,
)


def test_recover_mode_is_off() -> None:
    # lxml in recover mode would silently accept this
    with pytest.raises(SessionFormatError, match=r"^x\.xml: not well-formed XML"):
        parse_xml_bytes(b"<a><b></a>", "x.xml")


def test_entities_are_not_resolved_but_refused() -> None:
    data = b'<?xml version="1.0"?><!DOCTYPE a [<!ENTITY e SYSTEM "file:///etc/passwd">]><a>&e;</a>'
    with pytest.raises(SessionFormatError, match="DOCTYPE"):
        parse_xml_bytes(data, "x.xml")


def test_atomic_write_replaces(tmp_path: Path) -> None:
    path = tmp_path / "file.xml"
    path.write_bytes(b"old")
    write_bytes_atomic(path, b"new")
    assert path.read_bytes() == b"new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.xml"]


def test_crash_mid_write_leaves_old_file(tmp_path: Path) -> None:
    path = tmp_path / "file.xml"
    path.write_bytes(b"old content")

    class SimulatedCrashError(Exception):
        pass

    with pytest.raises(SimulatedCrashError), atomic_output(path) as (handle, _tmp):
        handle.write(b"half of the new")
        raise SimulatedCrashError
    assert path.read_bytes() == b"old content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.xml"]


def test_written_files_get_ordinary_permissions(tmp_path: Path) -> None:
    import os
    import stat

    path = tmp_path / "file.xml"
    write_bytes_atomic(path, b"data")
    umask = os.umask(0o022)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask


def test_unsynced_write_is_write_bytes_and_tells_the_file_status(tmp_path: Path) -> None:
    data = b"<a>" + bytes(range(256)) * 300 + b"</a>"  # several pages
    plain, unsynced = tmp_path / "plain.xml", tmp_path / "unsynced.xml"
    plain.write_bytes(data)
    status = write_bytes_unsynced(unsynced, data)
    assert unsynced.read_bytes() == data
    after = os.stat(unsynced)
    assert (
        (status.st_size, status.st_mtime_ns)
        == (after.st_size, after.st_mtime_ns)
        == (len(data), after.st_mtime_ns)
    )
    assert after.st_mode == os.stat(plain).st_mode  # the mode open() gives
    write_bytes_unsynced(unsynced, b"short")  # an existing file is replaced, not appended to
    assert unsynced.read_bytes() == b"short"
