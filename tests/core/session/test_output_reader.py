"""The quick reader of output files gives exactly what the strict reader gives."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import Handedness
from handle_app.core.hand.mirroring import handedness_of, left_hand_configuration
from handle_app.core.session import HandConfiguration, Session, output_reader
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


def _strict_reads(monkeypatch: pytest.MonkeyPatch) -> list[Path]:
    """Every file the quick reader hands to the strict reader from now on."""
    seen: list[Path] = []

    def counting(path: Path, label: str) -> HandConfiguration:
        seen.append(Path(path))
        return read_hand_configuration(path, label)

    monkeypatch.setattr(output_reader, "read_hand_configuration", counting)
    return seen


def _left_hand_output(session: Session, frame: int) -> Path:
    """Frame set ``frame``'s output rewritten as the left hand whose mirror image it is."""
    config = session.read_output(frame)
    assert config is not None
    session.write_output(left_hand_configuration(config))
    return session.output_path(frame)


def test_a_left_hand_output_is_read_quickly(processed_copy: Session, monkeypatch: pytest.MonkeyPatch) -> None:
    path = _left_hand_output(processed_copy, 10)
    assert path.read_text().rstrip().endswith("<hand>left</hand>\n</hand_configuration>")
    strict = _strict_reads(monkeypatch)
    quick = read_output_quickly(path)
    assert strict == []  # the quick path read it
    assert quick == read_hand_configuration(path, f"output/{path.name}")
    assert handedness_of(quick) is Handedness.LEFT
    right = read_output_quickly(processed_copy.output_path(11))
    assert handedness_of(right) is Handedness.RIGHT and not right.extras


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("<hand>left</hand>", '<hand side="x">left</hand>'),  # an attribute
        ("<hand>left</hand>", "<hand>left<x/></hand>"),  # a child element
        ("<hand>left</hand>", "<hand>middle</hand>"),  # no hand the format names
        ("<hand>left</hand>", "<hand>left</hand><hand>right</hand>"),  # twice
    ],
)
def test_an_unexpected_hand_element_goes_to_the_strict_reader(
    processed_copy: Session, monkeypatch: pytest.MonkeyPatch, old: str, new: str
) -> None:
    path = _left_hand_output(processed_copy, 10)
    path.write_text(path.read_text().replace(old, new, 1))
    strict = _strict_reads(monkeypatch)
    assert read_output_quickly(path) == read_hand_configuration(path, f"output/{path.name}")
    assert strict == [path]
