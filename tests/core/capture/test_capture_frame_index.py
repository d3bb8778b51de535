"""cam_N/data.xml grown in place: valid and ordered after every frame, repairable when torn."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.capture.frame_index import FOOTER, TAIL_FRAMES, GrowingFrameList, repair_frame_list
from handle_app.core.errors import SessionError
from handle_app.core.session import FrameRecord
from handle_app.core.session.frames import read_camera_frames


def _record(index: int) -> FrameRecord:
    return FrameRecord(index, f"{index:06d}.jpg", 1765620000.0 + index / 60, sequence=index)


def test_frames_out_of_order_are_listed_in_order_after_every_write(tmp_path: Path) -> None:
    path = tmp_path / "data.xml"
    frames = GrowingFrameList(path, 2)
    rng = np.random.default_rng(4)
    order = np.arange(400)
    for start in range(0, 400, 5):  # parallel encoders: a few frames come out of order
        rng.shuffle(order[start : start + 5])
    for count, index in enumerate(order, start=1):
        frames.add(_record(int(index)))
        listed = read_camera_frames(path, "data.xml")  # valid XML, strictly increasing indices
        assert len(listed.frames) == count and listed.camera == 2
    frames.add(_record(7))  # a frame listed already is not listed twice
    frames.add(_record(2000))
    frames.add(_record(1))  # older than every recent frame: the file is rewritten whole
    frames.close()
    listed = read_camera_frames(path, "data.xml")
    assert listed.indices() == [*range(400), 2000]
    assert listed.frames[5].timestamp == pytest.approx(_record(5).timestamp)


def test_a_frame_costs_one_small_write_however_long_the_list(tmp_path: Path) -> None:
    path = tmp_path / "data.xml"
    frames = GrowingFrameList(path, 1)
    for index in range(5000):
        frames.add(_record(index))
    before = path.stat().st_size
    frames.add(_record(5000))
    grown = path.stat().st_size - before
    assert grown == len(path.read_bytes().splitlines()[-2]) + 1  # just the new line
    assert len(frames._tail) == TAIL_FRAMES
    frames.close()


def test_a_torn_list_is_cut_back_to_its_last_whole_frame(tmp_path: Path) -> None:
    path = tmp_path / "data.xml"
    frames = GrowingFrameList(path, 3)
    for index in range(10):
        frames.add(_record(index))
    frames.close()
    whole = path.read_bytes()
    assert repair_frame_list(path) == 10 and path.read_bytes() == whole  # whole: untouched
    path.write_bytes(whole[: -len(FOOTER) - 20])  # a power cut in the middle of the last write
    assert repair_frame_list(path) == 9
    assert read_camera_frames(path, "data.xml").indices() == list(range(9))
    (tmp_path / "other.xml").write_bytes(b"<?xml version='1.0'?>\n<root>")
    with pytest.raises(SessionError, match=r"not a data\.xml being recorded"):
        repair_frame_list(tmp_path / "other.xml")
