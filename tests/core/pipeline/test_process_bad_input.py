"""Bad input to processing: named problems, every other frame set processed, no crash."""

from __future__ import annotations

from pathlib import Path

import pytest
from lxml import etree

from handle_app.cli.main import main
from handle_app.core.errors import ProcessingError, SessionExistsError
from handle_app.core.pipeline.runner import FrameOutcome, FrameRange, ProcessingOptions, process_session
from handle_app.core.session import Session
from helpers.samples import copy_sample

SAMPLE = Path(__file__).parents[3] / "sessions_sample" / "tip-to-tip"
FRAMES = FrameRange(0, 5)


@pytest.fixture
def session(tmp_path: Path) -> Session:
    target = tmp_path / "tip"
    copy_sample(SAMPLE, target)
    return Session.open(target)


def _problems(session: Session, index: int) -> list[str]:
    config = session.read_output(index)
    assert config is not None
    return [f"{p.file}: {p.message}" for p in config.problems]


def test_corrupt_truncated_and_missing_images(session: Session) -> None:
    (session.path / "cam_2" / "000002.jpg").write_bytes(b"this is not a JPEG image at all")
    data = (session.path / "cam_1" / "000003.jpg").read_bytes()
    (session.path / "cam_1" / "000003.jpg").write_bytes(data[: len(data) // 2])
    (session.path / "cam_3" / "000004.jpg").unlink()
    summary = process_session(session, ProcessingOptions(workers=2, frames=FRAMES))
    assert summary.frame_sets == 6
    assert summary.finished_with_problems
    assert any("cam_2/000002.jpg" in p and "not a JPEG image" in p for p in _problems(session, 2))
    assert any("cam_1/000003.jpg" in p and "truncated" in p for p in _problems(session, 3))
    assert any("cam_3/000004.jpg" in p and "missing" in p for p in _problems(session, 4))
    for index in (0, 1, 5):
        output = session.read_output(index)
        assert output is not None and output.model_complete and not output.problems
    # a frame set that lost one camera is still reconstructed from the other pair
    output = session.read_output(4)
    assert output is not None and output.base_frame is not None


def test_cli_exit_code_tells_problems_from_success(
    session: Session, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["process", str(session.path), "--frames", "0:2", "--workers", "1"]) == 0
    (session.path / "cam_2" / "000001.jpg").write_bytes(b"")
    assert main(["process", str(session.path), "--frames", "0:2", "--workers", "1", "--overwrite"]) == 1
    out = capsys.readouterr().out
    assert "frame sets processed: 3" in out
    assert "cam_2/000001.jpg: image file is empty" in out


def test_thresholds_that_find_nothing(session: Session) -> None:
    tree = etree.parse(str(session.path / "color_thresholds.xml"))
    for value in tree.getroot().iter("value"):
        parent = value.getparent()
        if parent is not None and parent.get("type") == "lower":
            value.text = "255.0"
    tree.write(str(session.path / "color_thresholds.xml"), xml_declaration=True, encoding="UTF-8")
    session = Session.open(session.path)
    summary = process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 2)))
    assert summary.outcomes[FrameOutcome.FAILED] == 3
    assert all(s.mean == 0 for s in summary.markers_per_camera.values())
    assert any("wrist" in p for p in _problems(session, 0))


def test_hand_outside_the_views(session: Session) -> None:
    import cv2
    import numpy as np

    black = cv2.imencode(".jpg", np.zeros((480, 640, 3), np.uint8))[1].tobytes()
    for camera in (1, 2, 3):
        (session.path / f"cam_{camera}" / "000000.jpg").write_bytes(black)
    summary = process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 1)))
    assert summary.outcomes[FrameOutcome.FAILED] == 1
    output = session.read_output(0)
    assert output is not None and output.base_frame is None and output.problems


def test_session_with_no_frames(session: Session) -> None:
    for frames in session.frames.values():
        frames.frames = []
    session.save()
    with pytest.raises(ProcessingError, match="no frame sets to process"):
        process_session(Session.open(session.path))


def test_existing_output_is_kept_without_overwrite(session: Session) -> None:
    process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 1)))
    before = (session.output_folder / "000000.xml").read_bytes()
    with pytest.raises(SessionExistsError, match="pass --overwrite"):
        process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 1)))
    with pytest.raises(SessionExistsError):
        process_session(session, ProcessingOptions(workers=1))
    assert (session.output_folder / "000000.xml").read_bytes() == before
    # a range that does not touch the existing results may be added
    process_session(session, ProcessingOptions(workers=1, frames=FrameRange(2, 2)))
    assert sorted(p.name for p in session.output_folder.iterdir() if not p.name.startswith(".")) == [
        "000000.xml",
        "000001.xml",
        "000002.xml",
        "manifest.json",
    ]
    process_session(session, ProcessingOptions(workers=1, frames=FrameRange(0, 0), overwrite=True))
    assert not list(session.path.glob(".output-*"))


def test_frame_range_parsing() -> None:
    assert FrameRange.parse("3:7") == FrameRange(3, 7)
    assert FrameRange.parse("5:") == FrameRange(5, None)
    assert FrameRange.parse(":9") == FrameRange(None, 9)
    assert FrameRange.parse("4") == FrameRange(4, 4)
    with pytest.raises(ProcessingError, match="not FIRST:LAST"):
        FrameRange.parse("a:b")
    with pytest.raises(ProcessingError, match="FIRST is after LAST"):
        FrameRange.parse("9:3")
