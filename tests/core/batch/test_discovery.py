"""Which sessions a batch finds."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.batch.discovery import find_sessions
from handle_app.core.errors import BatchError


def _fake_session(path: Path) -> Path:
    path.mkdir(parents=True)
    (path / "root.xml").write_text("<session/>")
    return path


def test_finds_sessions_below_folders_sorted_and_once(tmp_path: Path) -> None:
    b = _fake_session(tmp_path / "lab" / "subject-2" / "b")
    a = _fake_session(tmp_path / "lab" / "subject-1" / "a")
    c = _fake_session(tmp_path / "c")
    _fake_session(a / "nested")  # a session's own subfolders are not searched
    _fake_session(tmp_path / "lab" / ".hidden")
    _fake_session(tmp_path / "lab" / "subject-1" / "output")
    (tmp_path / "lab" / "empty").mkdir()

    found = find_sessions([c, tmp_path / "lab", a])

    assert found == [c, a, b]


def test_symbolic_links_to_folders_are_not_followed(tmp_path: Path) -> None:
    outside = _fake_session(tmp_path / "elsewhere" / "s")
    lab = tmp_path / "lab"
    lab.mkdir()
    (lab / "link").symlink_to(outside.parent, target_is_directory=True)

    assert find_sessions([lab]) == []


@pytest.mark.parametrize("make", ["missing", "file"])
def test_a_path_that_is_no_folder_is_named(tmp_path: Path, make: str) -> None:
    path = tmp_path / "x"
    if make == "file":
        path.write_text("not a session")
    with pytest.raises(BatchError, match=str(path)):
        find_sessions([path])
