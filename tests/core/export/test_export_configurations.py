"""Exporting the per-frame-set configurations: a byte copy of output/, never overwriting."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.errors import CancelledError, OutputTargetError, ProcessingError
from handle_app.core.export import export_configurations
from handle_app.core.session import Session
from helpers.samples import copy_sample
from helpers.truth_outputs import SAMPLE_SESSION, processed_sample_copy


@pytest.fixture(scope="module")
def processed(tmp_path_factory: pytest.TempPathFactory) -> Session:
    return Session.open(processed_sample_copy(tmp_path_factory.mktemp("configs")))


def test_every_output_is_copied_byte_for_byte(processed: Session, tmp_path: Path) -> None:
    target = tmp_path / "out" / "configs"
    count = export_configurations(processed, target)
    originals = sorted(processed.output_folder.glob("*.xml"))
    assert count == len(originals) > 0
    assert sorted(p.name for p in target.iterdir()) == [p.name for p in originals]
    for original in originals:
        assert (target / original.name).read_bytes() == original.read_bytes()


def test_a_cancelled_copy_leaves_none_of_its_files(processed: Session, tmp_path: Path) -> None:
    target = tmp_path / "configs"
    target.mkdir()
    (target / "notes.txt").write_text("the user's own file")
    counts: list[tuple[int, int]] = []
    with pytest.raises(CancelledError, match="the 5 files copied were removed"):
        export_configurations(
            processed, target, progress=lambda *c: counts.append(c), stop_requested=lambda: len(counts) >= 5
        )
    total = len(list(processed.output_folder.glob("*.xml")))
    assert counts == [(done, total) for done in range(1, 6)]
    assert sorted(p.name for p in target.iterdir()) == ["notes.txt"]


def test_unprocessed_session_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "raw"
    copy_sample(SAMPLE_SESSION, path)
    with pytest.raises(ProcessingError, match="no output"):
        export_configurations(Session.open(path), tmp_path / "target")
    assert not (tmp_path / "target").exists()


def test_existing_file_is_never_overwritten(processed: Session, tmp_path: Path) -> None:
    first = sorted(processed.output_folder.glob("*.xml"))[0]
    tmp_path.joinpath(first.name).write_text("mine")
    with pytest.raises(ProcessingError, match="nothing was copied"):
        export_configurations(processed, tmp_path)
    assert tmp_path.joinpath(first.name).read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.name]


def test_own_output_folder_is_refused(processed: Session) -> None:
    with pytest.raises(OutputTargetError, match="is the session's own folder or in it"):
        export_configurations(processed, processed.output_folder)
    with pytest.raises(OutputTargetError, match="is the session's own folder or in it"):
        export_configurations(processed, processed.camera_folder(1))
