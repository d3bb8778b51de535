"""The quick reader of output files gives exactly what the strict reader gives."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.session import Session
from handle_app.core.session.output import read_hand_configuration
from handle_app.core.session.output_reader import read_output_quickly
from helpers.truth_outputs import processed_sample_copy

PROBLEMS = '<problems><problem stage="image" camera="2" file="cam_2/000010.jpg">bad</problem></problems>'


def test_every_processed_output_reads_the_same(processed: Session) -> None:
    paths = sorted(processed.output_folder.glob("*.xml"))
    assert len(paths) == 60
    for path in paths:
        assert read_output_quickly(path) == read_hand_configuration(path, f"output/{path.name}")


def test_degraded_and_problem_outputs_read_the_same(tmp_path: Path) -> None:
    session = Session.open(processed_sample_copy(tmp_path))  # a degraded frame set, no DH chains
    for path in sorted(session.output_folder.glob("*.xml"))[25:35]:
        assert read_output_quickly(path) == read_hand_configuration(path, f"output/{path.name}")


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("<model_complete>", '<note by="lab">kept</note><model_complete>'),  # unknown element: kept
        ("<joint_centers>", '<joint_centers source="x">'),  # unknown attribute: kept
        ("</markers>", "<unassigned><x>1</x><y>2</y><z>3</z></unassigned></markers>"),
        (
            "</hand_configuration>",
            '<problems><problem stage="image" camera="2">bad</problem></problems></hand_configuration>',
        ),
    ],
)
def test_what_the_quick_path_does_not_expect_goes_to_the_strict_reader(
    processed_copy: Session, old: str, new: str
) -> None:
    path = processed_copy.output_path(10)
    path.write_text(path.read_text().replace(old, new, 1))
    assert read_output_quickly(path) == read_hand_configuration(path, f"output/{path.name}")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("<scale_factor>0.100000", "<scale_factor>nan", "scale_factor"),
        ('finger="index" joint="pip"', 'finger="index" joint="knee"', "index has no 'knee'"),
        ("<model_complete>1", "<model_complete>yes", "model_complete"),
    ],
)
def test_a_bad_file_raises_the_strict_readers_error(
    processed_copy: Session, old: str, new: str, message: str
) -> None:
    path = processed_copy.output_path(10)
    path.write_text(path.read_text().replace(old, new, 1))
    with pytest.raises(SessionFormatError, match=message):
        read_output_quickly(path)
