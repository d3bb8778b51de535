"""hand_dimensions.xml's optional measured ``<fixture>``: read, written, kept, checked."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import Handedness
from handle_app.core.session.hand_dimensions import (
    HandDimensions,
    MeasuredFixture,
    read_hand_dimensions,
    write_hand_dimensions,
)

FIXTURE = MeasuredFixture(markers={"w1": (0.0, 20.0, 0.0), "w2": (0.0, -40.0, 0.0), "w3": (0.0, 0.0, 25.0)})


def _with_fixture(tmp_path: Path, fixture_xml: str) -> Path:
    path = tmp_path / "hand_dimensions.xml"
    write_hand_dimensions(path, HandDimensions.thesis())
    tree = etree.parse(str(path))
    wrist = tree.find("joint_dimensions/wrist")
    assert wrist is not None
    wrist.append(etree.fromstring(fixture_xml))
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")
    return path


def test_the_format_documents_example_is_read(tmp_path: Path) -> None:
    path = _with_fixture(
        tmp_path,
        '<fixture><marker name="w1"><x>0.0</x><y>20.0</y><z>0.0</z></marker>'
        '<marker name="w2"><x>0.0</x><y>-40.0</y><z>0.0</z></marker>'
        '<marker name="w3"><x>0.0</x><y>0.0</y><z>25.0</z></marker></fixture>',
    )
    dims = read_hand_dimensions(path)
    assert dims.fixture == FIXTURE
    assert dims.fixture.side("w1", "w2") == 60.0
    assert dims.fixture.apex_height() == pytest.approx(25.0)
    assert not dims.wrist_extras  # <fixture> is read, not kept as unknown


def test_round_trip_keeps_the_fixture_and_what_it_does_not_know(tmp_path: Path) -> None:
    path = _with_fixture(
        tmp_path,
        '<fixture method="static"><marker name="w3" q="1">'
        "<x>0.5</x><y>0.25</y><z>31.125</z><sd>0.2</sd></marker>"
        '<marker name="w1"><x>0.0</x><y>17.5</y><z>0.0</z></marker>'
        '<marker name="w2"><x>0.0</x><y>-19.0</y><z>0.0</z></marker><note>lab 2</note></fixture>',
    )
    dims = read_hand_dimensions(path)
    assert dims.fixture is not None and dims.fixture.markers["w3"] == (0.5, 0.25, 31.125)
    write_hand_dimensions(path, dims)
    text = path.read_text()
    assert 'method="static"' in text and "<sd>0.2</sd>" in text and "<note>lab 2</note>" in text
    assert read_hand_dimensions(path) == dims


def test_without_fixture_none_is_written(tmp_path: Path) -> None:
    path = tmp_path / "hand_dimensions.xml"
    write_hand_dimensions(path, HandDimensions.thesis())
    assert "fixture" not in path.read_text()
    assert read_hand_dimensions(path).fixture is None
    write_hand_dimensions(path, dataclasses.replace(HandDimensions.thesis(), fixture=FIXTURE))
    assert read_hand_dimensions(path).fixture == FIXTURE


@pytest.mark.parametrize(
    ("xml", "words"),
    [
        ('<fixture><marker name="w1"><x>0</x><y>1</y><z>0</z></marker></fixture>', "'w2' is missing"),
        (
            '<fixture><marker name="w4"><x>0</x><y>1</y><z>0</z></marker></fixture>',
            "no marker 'w4'",
        ),
        (
            '<fixture><marker name="w1"><x>0</x><y>1</y><z>0</z></marker>'
            '<marker name="w1"><x>0</x><y>1</y><z>0</z></marker></fixture>',
            "given twice",
        ),
        (
            '<fixture><marker name="w1"><x>0</x><y>10</y><z>0</z></marker>'
            '<marker name="w2"><x>0</x><y>-10</y><z>0</z></marker>'
            '<marker name="w3"><x>0</x><y>30</y><z>0</z></marker></fixture>',
            "one line",
        ),
        ('<fixture><marker name="w1"><x>a</x><y>1</y><z>0</z></marker></fixture>', "not a number"),
    ],
)
def test_a_bad_fixture_names_the_file_and_what_to_do(tmp_path: Path, xml: str, words: str) -> None:
    path = _with_fixture(tmp_path, xml)
    with pytest.raises(SessionFormatError) as info:
        read_hand_dimensions(path)
    assert info.value.file == "hand_dimensions.xml"
    assert words in str(info.value)


def _with_hand(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "hand_dimensions.xml"
    write_hand_dimensions(path, HandDimensions.thesis())
    tree = etree.parse(str(path))
    etree.SubElement(tree.getroot(), "hand").text = text
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")
    return path


@pytest.mark.parametrize("hand", list(Handedness))
def test_the_optional_hand_is_read_and_written_back(tmp_path: Path, hand: Handedness) -> None:
    dims = read_hand_dimensions(_with_hand(tmp_path, f" {hand.value} "))
    assert dims.hand is hand and not dims.extras  # read, not kept as unknown
    again = tmp_path / "again.xml"
    write_hand_dimensions(again, dims)
    assert read_hand_dimensions(again).hand is hand


def test_without_hand_none_is_written(tmp_path: Path) -> None:
    path = tmp_path / "hand_dimensions.xml"
    write_hand_dimensions(path, HandDimensions.thesis())
    assert "<hand>" not in path.read_text() and read_hand_dimensions(path).hand is None


def test_a_hand_that_is_neither_left_nor_right_is_refused(tmp_path: Path) -> None:
    with pytest.raises(SessionFormatError, match=r"hand.*must be left or right, is 'both'"):
        read_hand_dimensions(_with_hand(tmp_path, "both"))
