"""Which files of ``output/`` are results: the one count the CLI, the export and the GUI use."""

from __future__ import annotations

from pathlib import Path

from handle_app.core.session.output_folder import MANIFEST_FILE, result_count, result_files


def test_results_are_the_numbered_xml_files_sorted(tmp_path: Path) -> None:
    output = tmp_path / "output"
    output.mkdir()
    for name in (
        "000012.xml",
        "000003.xml",
        "1234567.xml",
        MANIFEST_FILE,
        "notes.xml",
        "00001.xml",
        "000004.xml.tmp",
    ):
        (output / name).write_text("x")
    (output / "000020.xml").mkdir()  # a folder of that name is no result
    names = [p.name for p in result_files(output)]
    assert names == ["000003.xml", "000012.xml", "1234567.xml"]
    assert result_count(output) == 3


def test_no_output_folder_has_no_results(tmp_path: Path) -> None:
    assert result_files(tmp_path / "output") == [] and result_count(tmp_path / "output") == 0
    (tmp_path / "output").write_text("a file, not a folder")
    assert result_count(tmp_path / "output") == 0
