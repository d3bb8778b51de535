"""The JPEG headers of a camera folder's images read in bulk: the same answers as one by one."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.errors import ImageError
from handle_app.core.session.images import FIRST_HEAD_BYTES, FolderImageReader, ImageHeader, read_image_header


def _jpeg(width: int, height: int, *, grey: bool = False, seed: int = 0) -> bytes:
    rng = np.random.default_rng(seed)
    shape = (height, width) if grey else (height, width, 3)
    ok, data = cv2.imencode(".jpg", rng.integers(0, 255, shape, dtype=np.uint8))
    assert ok
    return data.tobytes()


def _with_app1(jpeg: bytes, size: int) -> bytes:
    """``jpeg`` with an APP1 segment of ``size`` bytes after its start marker (as EXIF)."""
    segment = b"\xff\xe1" + (size + 2).to_bytes(2, "big") + b"x" * size
    return jpeg[:2] + segment + jpeg[2:]


FILES = {
    "colour": lambda: _jpeg(64, 48),
    "another colour": lambda: _jpeg(64, 48, seed=1),
    "truncated, same tables": lambda: _jpeg(64, 48, seed=2)[:-40],
    "greyscale": lambda: _jpeg(64, 48, grey=True),
    "other size": lambda: _jpeg(32, 48),
    "header past the first read": lambda: _with_app1(_jpeg(64, 48), FIRST_HEAD_BYTES + 100),
    "truncated, header past the first read": lambda: _with_app1(_jpeg(64, 48), FIRST_HEAD_BYTES)[:-10],
    "header cut off": lambda: (
        _with_app1(_jpeg(64, 48), 3 * FIRST_HEAD_BYTES)[: 2 * FIRST_HEAD_BYTES] + b"\xff\xd9"
    ),
    "empty": lambda: b"",
    "not a JPEG": lambda: b"\x89PNG\r\n\x1a\n" + b"\x00" * 100,
}


def _answer(read: object) -> ImageHeader | str:
    try:
        return read()  # type: ignore[operator]
    except ImageError as error:
        return str(error)


def test_folder_reader_answers_as_the_one_file_reader(tmp_path: Path) -> None:
    names = {}
    for number, (case, make) in enumerate(FILES.items()):
        names[case] = f"{number:06d}.jpg"
        (tmp_path / names[case]).write_bytes(make())
    expected = {c: _answer(lambda n=n: read_image_header(tmp_path / n, label=n)) for c, n in names.items()}
    with FolderImageReader(tmp_path) as reader:
        for _ in range(2):  # the second round parses nothing it has seen
            found = {c: _answer(lambda n=n: reader.header(n, label=n)) for c, n in names.items()}
            assert found == expected
    assert expected["colour"] == ImageHeader(64, 48, 3)
    assert expected["header past the first read"] == ImageHeader(64, 48, 3)
    assert "truncated" in str(expected["truncated, same tables"])
    assert "no frame header" in str(expected["header cut off"])


def test_folder_reader_hands_links_back_and_refuses_what_is_no_file(tmp_path: Path) -> None:
    (tmp_path / "000000.jpg").write_bytes(_jpeg(64, 48))
    (tmp_path / "000001.jpg").symlink_to("000000.jpg")
    os.mkfifo(tmp_path / "000002.jpg")
    (tmp_path / "000003.jpg").mkdir()
    with FolderImageReader(tmp_path) as reader:
        assert reader.header("000001.jpg", label="l") is None
        with pytest.raises(ImageError, match="FIFO"):
            reader.header("000002.jpg", label="l")
        with pytest.raises(ImageError, match="folder"):
            reader.header("000003.jpg", label="l")
        with pytest.raises(ImageError, match="is missing"):
            reader.header("000004.jpg", label="l")
