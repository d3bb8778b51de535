"""Each bad input of the foundation issue: a typed error naming the file and what is wrong."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from lxml import etree

from handle_app.core.errors import SessionError, SessionExistsError, SessionFormatError
from handle_app.core.session import Session, Severity
from helpers.sessions import thesis_calibration


def _edit(path: Path, edit) -> None:
    tree = etree.parse(str(path))
    edit(tree.getroot())
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")


def _open_error(session_path: Path) -> SessionFormatError:
    with pytest.raises(SessionFormatError) as info:
        Session.open(session_path)
    return info.value


def test_root_not_well_formed(make_session) -> None:
    session = make_session()
    (session.path / "root.xml").write_text('<?xml version="1.0" encoding="UTF-8"?>\n<session><cameras>')
    error = _open_error(session.path)
    assert error.file == "root.xml"
    assert "not well-formed XML" in str(error)


def test_root_without_cameras(make_session) -> None:
    session = make_session()
    _edit(session.path / "root.xml", lambda root: root.remove(root.find("cameras")))
    error = _open_error(session.path)
    assert str(error).startswith("root.xml: ")
    assert "<cameras> is missing" in str(error)


def test_root_with_two_cameras(make_session) -> None:
    session = make_session()
    _edit(session.path / "root.xml", lambda root: root.find("cameras").remove(root.find("cameras")[2]))
    assert "cameras 1, 2 and 3" in str(_open_error(session.path))


def test_not_a_session_folder(tmp_path: Path) -> None:
    (tmp_path / "photos").mkdir()
    with pytest.raises(SessionFormatError, match="not a handle-app session folder"):
        Session.open(tmp_path / "photos")
    with pytest.raises(SessionError, match="no such session folder"):
        Session.open(tmp_path / "absent")


@pytest.mark.parametrize(
    "name",
    ["p2_stereo.xml", "p1_stereo.xml", "hand_dimensions.xml", "color_thresholds.xml", "calibration.xml"],
)
def test_missing_calibration_file(make_session, name: str) -> None:
    session = make_session()
    (session.path / name).unlink()
    error = _open_error(session.path)
    assert error.file == name
    assert "missing" in str(error)


def test_missing_data_xml(make_session) -> None:
    session = make_session()
    (session.path / "cam_3" / "data.xml").unlink()
    error = _open_error(session.path)
    assert error.file == "cam_3/data.xml"
    assert "named by root.xml" in str(error)


def test_thresholds_not_in_pairs(make_session) -> None:
    session = make_session()

    def drop_last(root: etree._Element) -> None:
        block = root.find("color[@name='red']/thresholds")
        assert block is not None
        block.remove(block[-1])
        block.set("count", "3")

    _edit(session.path / "color_thresholds.xml", drop_last)
    error = _open_error(session.path)
    assert str(error) == (
        "color_thresholds.xml: <color[@name='red']/thresholds>: "
        "colour 'red' has 3 thresholds; they come in lower/upper pairs"
    )


def test_thresholds_out_of_range(make_session) -> None:
    session = make_session()
    _edit(
        session.path / "color_thresholds.xml",
        lambda root: setattr(root.find("color[@name='blue']/thresholds/threshold_1/hue"), "text", "200"),
    )
    error = _open_error(session.path)
    assert error.file == "color_thresholds.xml"
    assert "colour 'blue': hue 200.0 is outside 0-180" in str(error)


def test_thresholds_swapped_types(make_session) -> None:
    session = make_session()
    _edit(
        session.path / "color_thresholds.xml",
        lambda root: root.find("color[@name='green']/thresholds/threshold_1").set("type", "upper"),
    )
    assert "colour 'green'" in str(_open_error(session.path))


@pytest.mark.parametrize(
    ("node", "rows", "cols", "expected"),
    [("K_left", 2, 3, "matrix is 2x3, expected 3x3"), ("T", 1, 2, "matrix is 1x2, expected 3x1 or 1x3")],
)
def test_wrong_matrix_shape(make_session, node: str, rows: int, cols: int, expected: str) -> None:
    session = make_session()

    def reshape(root: etree._Element) -> None:
        matrix = root.find(node)
        matrix.find("rows").text = str(rows)
        matrix.find("cols").text = str(cols)
        matrix.find("data").text = " ".join(["1.0"] * (rows * cols))

    _edit(session.path / "p2_stereo.xml", reshape)
    error = _open_error(session.path)
    assert error.file == "p2_stereo.xml"
    assert error.element == node
    assert expected in str(error)


def test_stereo_missing_node(make_session) -> None:
    session = make_session()
    _edit(session.path / "p1_stereo.xml", lambda root: root.remove(root.find("R")))
    assert str(_open_error(session.path)) == "p1_stereo.xml: element <R> is missing"


def test_stereo_not_a_rotation(make_session) -> None:
    session = make_session()

    def scale(root: etree._Element) -> None:
        root.find("R/data").text = "2 0 0 0 2 0 0 0 2"

    _edit(session.path / "p1_stereo.xml", scale)
    assert "is not a rotation matrix" in str(_open_error(session.path))


def test_stereo_image_size_differs_from_camera(make_session) -> None:
    session = make_session()
    _edit(session.path / "p1_stereo.xml", lambda root: setattr(root.find("image_width"), "text", "320"))
    error = _open_error(session.path)
    assert error.file == "p1_stereo.xml"
    assert "calibrated for 320x480 images but camera 1 records 640x480; recalibrate the pair" in str(error)


def test_negative_diameter(make_session) -> None:
    session = make_session()
    _edit(
        session.path / "hand_dimensions.xml",
        lambda root: setattr(root.find("joint_dimensions/ring/joint[@name='pip']/diameter"), "text", "-16.5"),
    )
    error = _open_error(session.path)
    assert error.file == "hand_dimensions.xml"
    assert "ring pip diameter must be positive, is -16.5" in str(error)
    assert "joint[@name='pip']" in str(error)


def test_finger_missing_in_hand_dimensions(make_session) -> None:
    session = make_session()
    _edit(
        session.path / "hand_dimensions.xml",
        lambda root: root.find("bone_dimensions").remove(root.find("bone_dimensions/little")),
    )
    error = _open_error(session.path)
    assert error.file == "hand_dimensions.xml"
    assert "little bone 'metacarpal' in <bone_dimensions> is missing" in str(error)


def test_unknown_bone_named(make_session) -> None:
    session = make_session()
    _edit(
        session.path / "hand_dimensions.xml",
        lambda root: root.find("bone_dimensions/index/bone").set("name", "carpal"),
    )
    assert "index has no bone 'carpal'" in str(_open_error(session.path))


def test_missing_image_is_named_not_fatal(make_session) -> None:
    session = make_session(frames=3)
    (session.path / "cam_2" / "000001.jpg").unlink()
    opened = Session.open(session.path)
    issues = opened.check()
    assert [(i.severity, i.file) for i in issues] == [(Severity.ERROR, "cam_2/000001.jpg")]
    assert "image of frame 1 is missing" in issues[0].message


def test_frame_count_mismatch_is_reported(make_session) -> None:
    session = make_session(frames=3)

    def drop(root: etree._Element) -> None:
        root.remove(root[-1])

    _edit(session.path / "cam_1" / "data.xml", drop)
    opened = Session.open(session.path)
    sets = list(opened.frame_sets())
    assert [s.complete for s in sets] == [True, True, False]
    assert sets[2].frames[1] is None
    messages = [str(i) for i in opened.check()]
    assert any(re.search(r"camera 1: 2, camera 2: 3, camera 3: 3", m) for m in messages)
    # looked up one by one, the frame sets are the same
    for frame_set in sets:
        assert opened.frame_set(frame_set.index).frames == frame_set.frames
    with pytest.raises(KeyError):
        opened.frame_set(3)


def test_frame_indices_out_of_order(make_session) -> None:
    session = make_session(frames=3)
    _edit(session.path / "cam_1" / "data.xml", lambda root: root[2].set("index", "1"))
    error = _open_error(session.path)
    assert error.file == "cam_1/data.xml"
    assert "indices must be unique and increasing" in str(error)


def test_frame_file_outside_session(make_session) -> None:
    session = make_session(frames=2)
    _edit(session.path / "cam_2" / "data.xml", lambda root: root[0].set("file", "../../etc/passwd"))
    assert "must be a path inside the session folder" in str(_open_error(session.path))


def test_data_xml_of_another_camera(make_session) -> None:
    session = make_session()
    _edit(session.path / "cam_1" / "data.xml", lambda root: root.set("camera", "2"))
    assert str(_open_error(session.path)).startswith('cam_1/data.xml: says camera="2"')


def test_create_never_overwrites(make_session, tmp_path: Path) -> None:
    session = make_session()
    before = (session.path / "root.xml").read_bytes()
    with pytest.raises(SessionExistsError, match="nothing was overwritten"):
        Session.create(session.path, thesis_calibration())
    assert (session.path / "root.xml").read_bytes() == before
