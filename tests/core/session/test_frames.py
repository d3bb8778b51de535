"""``cam_N/data.xml``: the file as the recorder writes it read without a tree, exactly as
the XML readers read it; anything else goes to them."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.session import frames
from handle_app.core.session.frames import CameraFrames, FrameRecord, read_camera_frames, write_camera_frames

LABEL = "cam_1/data.xml"


def _written(tmp_path: Path, sequences: bool = True) -> Path:
    records = [
        FrameRecord(i, f"{i:06d}.jpg", 1765620000.016667 + i / 60.0, i + 3 if sequences else None)
        for i in range(50)
    ]
    path = tmp_path / "data.xml"
    write_camera_frames(path, CameraFrames(camera=1, frames=records))
    return path


def _through_the_tree(path: Path, monkeypatch: pytest.MonkeyPatch) -> CameraFrames:
    with monkeypatch.context() as patch:
        patch.setattr(frames, "_plain_document", lambda _data: None)
        return read_camera_frames(path, LABEL)


def _tree_free(monkeypatch: pytest.MonkeyPatch) -> list[bool]:
    """Whether each data.xml read from now on was read without a tree."""
    seen: list[bool] = []
    real = frames._plain_document

    def recording(data: bytes) -> CameraFrames | None:
        found = real(data)
        seen.append(found is not None)
        return found

    monkeypatch.setattr(frames, "_plain_document", recording)
    return seen


@pytest.mark.parametrize("sequences", [True, False])
def test_the_recorders_file_is_read_without_a_tree_and_the_same(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, sequences: bool
) -> None:
    path = _written(tmp_path, sequences)
    expected = _through_the_tree(path, monkeypatch)
    seen = _tree_free(monkeypatch)
    read = read_camera_frames(path, LABEL)
    assert seen == [True]
    assert read == expected and read.camera == 1 and len(read.frames) == 50
    assert read.frames[7].timestamp == float(f"{1765620000.016667 + 7 / 60.0:.6f}")


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('<frame index="3" file="000003.jpg"', '<frame file="000003.jpg" index="3"'),  # other order
        ('file="000004.jpg"', 'file="000004.jpg" exposure="5"'),  # an unknown attribute: kept
        ('<frame index="5"', '<!-- a note --><frame index="5"'),
        ("</data>", "<note>x</note></data>"),  # an unknown element: kept
        ('timestamp="1765620000.116667"', 'timestamp="1.765620000116667e9"'),
        ('file="000008.jpg"', 'file="sub/000008.jpg"'),
        ('file="000009.jpg"', 'file="..000009.jpg"'),  # "..": the path checks decide
        ('<data camera="1">', "<data camera='1'>"),
        ('<?xml version="1.0" encoding="UTF-8"?>', "<?xml version='1.0' encoding='UTF-8'?>"),
        ('sequence="5"/>', 'sequence="5"/>stray text'),
    ],
)
def test_anything_else_is_read_through_the_tree(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, old: str, new: str
) -> None:
    path = _written(tmp_path)
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    try:
        expected: CameraFrames | str = _through_the_tree(path, monkeypatch)
    except SessionFormatError as error:
        expected = str(error)
    seen = _tree_free(monkeypatch)
    try:
        read: CameraFrames | str = read_camera_frames(path, LABEL)
    except SessionFormatError as error:
        read = str(error)
    assert seen == [False] and read == expected


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('index="9"', 'index="2"', "frame index 2 follows 8"),
        ('timestamp="1765620000.166667"', 'timestamp="1765610000.166667"', "cannot go back in time"),
        ('file="000004.jpg"', 'file="../000004.jpg"', "../000004.jpg"),
    ],
)
def test_a_bad_list_is_named_the_same_way(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, old: str, new: str, message: str
) -> None:
    path = _written(tmp_path)
    path.write_text(path.read_text().replace(old, new, 1))
    with pytest.raises(SessionFormatError) as tree:
        _through_the_tree(path, monkeypatch)
    with pytest.raises(SessionFormatError) as read:
        read_camera_frames(path, LABEL)
    assert str(read.value) == str(tree.value) and message in str(read.value)
