"""A data.xml's frames remembered in the user's cache: read back the same, never for a
changed or freshly written file, and a broken cache is ignored."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from handle_app.core.session import frames, frames_cache
from handle_app.core.session.frames import CameraFrames, FrameRecord, read_camera_frames, write_camera_frames

LABEL = "cam_1/data.xml"
HOUR_NS = 3600 * 10**9


def _written(folder: Path, *, files: str = "{:06d}.jpg", settled: bool = True) -> Path:
    records = [
        FrameRecord(i, files.format(i), 1765620000.016667 + i / 60.0, i + 3 if i % 4 else None)
        for i in range(0, 100, 2)
    ]
    path = folder / "data.xml"
    write_camera_frames(path, CameraFrames(camera=2, frames=records))
    if settled:  # written an hour ago
        info = path.stat()
        os.utime(path, ns=(info.st_atime_ns, info.st_mtime_ns - HOUR_NS))
    return path


def _parses(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """One entry per data.xml parsed (not read from the cache) from now on."""
    parsed: list[int] = []
    real = frames._plain_document

    def counting(data: bytes) -> CameraFrames | None:
        parsed.append(1)
        return real(data)

    monkeypatch.setattr(frames, "_plain_document", counting)
    return parsed


@pytest.fixture(autouse=True)
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return frames_cache.cache_dir()


@pytest.mark.parametrize("files", ["{:06d}.jpg", "img_{:04d}.png"])
def test_a_settled_file_is_read_back_from_the_cache_as_parsed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cache: Path, files: str
) -> None:
    path = _written(tmp_path, files=files)
    parsed = _parses(monkeypatch)
    first = read_camera_frames(path, LABEL)
    assert parsed == [1] and len(list(cache.glob("*.npz"))) == 1
    again = read_camera_frames(path, LABEL)
    assert parsed == [1]  # from the cache
    assert again == first and again.frames[1].sequence == 5 and again.frames[0].sequence is None


def test_a_changed_or_fresh_file_is_parsed_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cache: Path
) -> None:
    path = _written(tmp_path)
    parsed = _parses(monkeypatch)
    read_camera_frames(path, LABEL)
    path.write_bytes(path.read_bytes().replace(b'index="2"', b'index="3"'))  # in place, same size
    changed = read_camera_frames(path, LABEL)
    assert parsed == [1, 1] and changed.frames[1].index == 3
    read_camera_frames(path, LABEL)  # modified just now: not remembered until it settles
    assert parsed == [1, 1, 1]


def test_a_broken_cache_is_ignored(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, cache: Path) -> None:
    path = _written(tmp_path)
    first = read_camera_frames(path, LABEL)
    for cached in cache.glob("*.npz"):
        cached.write_bytes(b"PK\x03\x04 torn")
    parsed = _parses(monkeypatch)
    assert read_camera_frames(path, LABEL) == first and parsed == [1]
