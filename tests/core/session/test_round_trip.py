"""Every file type reads back as it was written, unknown elements and attributes included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from handle_app.core.hand.anatomy import Finger
from handle_app.core.session import (
    BaseFrame,
    CalibrationIndex,
    CameraFrames,
    DHFrame,
    FrameRecord,
    HandConfiguration,
    HandDimensions,
    LabelledPoint,
    Problem,
    Session,
)
from handle_app.core.session.calibration_index import read_calibration_index, write_calibration_index
from handle_app.core.session.color_thresholds import read_color_thresholds, write_color_thresholds
from handle_app.core.session.frames import read_camera_frames, write_camera_frames
from handle_app.core.session.hand_dimensions import read_hand_dimensions, write_hand_dimensions
from handle_app.core.session.output import read_hand_configuration, write_hand_configuration
from handle_app.core.session.root import read_session_description, write_session_description
from handle_app.core.session.stereo import read_stereo, write_stereo
from helpers.sessions import glove_thresholds, thesis_calibration, thesis_stereo

DECLARATION = b'<?xml version="1.0" encoding="UTF-8"?>'


def _inject_unknowns(path: Path, xpath: str = ".") -> None:
    """Add an unknown attribute and an unknown child element at ``xpath``."""
    tree = etree.parse(str(path))
    target = tree.getroot() if xpath == "." else tree.getroot().find(xpath)
    assert target is not None, xpath
    target.set("future_attribute", "kept")
    extra = etree.SubElement(target, "future_element", unit="mm")
    etree.SubElement(extra, "value").text = "42"
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")


def _assert_unknowns_kept(path: Path, xpath: str = ".") -> None:
    root = etree.parse(str(path)).getroot()
    target = root if xpath == "." else root.find(xpath)
    assert target is not None
    assert target.get("future_attribute") == "kept"
    extra = target.find("future_element")
    assert extra is not None and extra.get("unit") == "mm" and extra.findtext("value") == "42"


def test_hand_dimensions(tmp_path: Path) -> None:
    path = tmp_path / "hand_dimensions.xml"
    write_hand_dimensions(path, HandDimensions.thesis())
    assert path.read_bytes().startswith(DECLARATION)
    assert read_hand_dimensions(path) == HandDimensions.thesis()
    for xpath in (".", "bone_dimensions/index", "joint_dimensions/wrist", "markers"):
        _inject_unknowns(path, xpath)
    dims = read_hand_dimensions(path)
    write_hand_dimensions(path, dims)
    for xpath in (".", "bone_dimensions/index", "joint_dimensions/wrist", "markers"):
        _assert_unknowns_kept(path, xpath)
    assert read_hand_dimensions(path) == dims


def test_color_thresholds(tmp_path: Path) -> None:
    path = tmp_path / "color_thresholds.xml"
    write_color_thresholds(path, glove_thresholds())
    assert read_color_thresholds(path) == glove_thresholds()
    _inject_unknowns(path, "color[@name='red']")
    _inject_unknowns(path, "color[@name='red']/thresholds/threshold_3")
    again = read_color_thresholds(path)
    write_color_thresholds(path, again)
    _assert_unknowns_kept(path, "color[@name='red']")
    _assert_unknowns_kept(path, "color[@name='red']/thresholds/threshold_3")
    bounds = [(r.lower, r.upper) for r in read_color_thresholds(path).by_name("red").ranges]
    assert bounds == [(r.lower, r.upper) for r in glove_thresholds().by_name("red").ranges]


def test_calibration_index(tmp_path: Path) -> None:
    path = tmp_path / "calibration.xml"
    write_calibration_index(path, CalibrationIndex())
    assert read_calibration_index(path) == CalibrationIndex()
    _inject_unknowns(path, "stereo_pair[@id='2']")
    index = read_calibration_index(path)
    write_calibration_index(path, index)
    _assert_unknowns_kept(path, "stereo_pair[@id='2']")


@pytest.mark.parametrize("pair", [1, 2])
def test_stereo(tmp_path: Path, pair: int) -> None:
    path = tmp_path / f"p{pair}_stereo.xml"
    write_stereo(path, thesis_stereo(pair))
    assert path.read_bytes().startswith(DECLARATION)
    assert read_stereo(path) == thesis_stereo(pair)
    # an unknown FileStorage node survives a read and a write
    tree = etree.parse(str(path))
    note = etree.SubElement(tree.getroot(), "calibrated_by")
    note.text = '"checkerboard 9x6"'
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")
    calibration = read_stereo(path)
    write_stereo(path, calibration)
    assert etree.parse(str(path)).getroot().findtext("calibrated_by") == '"checkerboard 9x6"'
    assert read_stereo(path) == calibration


def test_stereo_baseline_matches_thesis() -> None:
    assert thesis_stereo(1).baseline == pytest.approx(331.0562, abs=1e-3)
    assert thesis_stereo(2).baseline == pytest.approx(331.7844, abs=1e-3)


def test_camera_frames(tmp_path: Path) -> None:
    path = tmp_path / "data.xml"
    frames = CameraFrames(
        camera=1,
        frames=[
            FrameRecord(0, "000000.jpg", 1765620000.016667, 0),
            FrameRecord(1, "000001.jpg", 1765620000.033334, 1),
            FrameRecord(3, "000003.jpg", 1765620000.066668, None),
        ],
    )
    write_camera_frames(path, frames)
    assert read_camera_frames(path, "cam_1/data.xml") == frames
    _inject_unknowns(path, "frame[@index='1']")
    again = read_camera_frames(path, "cam_1/data.xml")
    write_camera_frames(path, again)
    _assert_unknowns_kept(path, "frame[@index='1']")


def _configuration() -> HandConfiguration:
    rng = np.random.default_rng(1)
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rotation *= np.sign(np.linalg.det(rotation))
    return HandConfiguration(
        model_complete=False,
        frame=12,
        timestamp=1765620000.216667,
        base_frame=BaseFrame(
            origin=np.array([7.5, 219.8, -119.5]),
            x_axis=rotation[:, 0].round(6),
            y_axis=rotation[:, 1].round(6),
            z_axis=rotation[:, 2].round(6),
        ),
        wrist_chain=[DHFrame(1, np.radians(-4.458602), 0.0, 0.0, np.radians(90.0))],
        chains={
            Finger.INDEX: [
                DHFrame(2, np.radians(48.432644), -26.73507, 93.05589, np.radians(-90.0)),
                DHFrame(3, np.radians(4.389958), 0.0, 0.0, np.radians(90.0)),
            ],
            Finger.LITTLE: [],
        },
        markers=[
            LabelledPoint("index", "pip", np.array([10.5, -20.25, 650.125])),
            LabelledPoint("wrist", "w1", np.array([1.0, 2.0, 600.0])),
        ],
        unassigned=[np.array([3.0, 4.0, 700.0])],
        joint_centres=[LabelledPoint("wrist", "ru", np.array([0.5, 30.0, 610.0]))],
        problems=[Problem("image", "not a JPEG image", camera=2, file="cam_2/000012.jpg")],
    )


def test_hand_configuration(tmp_path: Path) -> None:
    path = tmp_path / "000012.xml"
    config = _configuration()
    write_hand_configuration(path, config)
    text = path.read_text()
    assert '<finger_5 name="little"/>' in text  # the contract's empty element
    assert "<scale_factor>0.100000</scale_factor>" in text
    back = read_hand_configuration(path)
    # six decimals of mm * 0.1: lengths within 1e-5 mm, angles within 1e-6 degrees
    np.testing.assert_allclose(back.base_frame.origin, config.base_frame.origin, atol=1e-5)
    assert back.chains[Finger.LITTLE] == []
    assert back.chains[Finger.INDEX][0].a == pytest.approx(93.05589, abs=1e-5)
    assert back.markers[0].finger == "index" and back.markers[0].name == "pip"
    assert back.problems == config.problems
    write_hand_configuration(path, back)
    assert read_hand_configuration(path) == back  # a fixed point after one round
    _inject_unknowns(path, "dh_parameters/finger_2/frame_3")
    _inject_unknowns(path, "markers")
    again = read_hand_configuration(path)
    write_hand_configuration(path, again)
    _assert_unknowns_kept(path, "dh_parameters/finger_2/frame_3")
    _assert_unknowns_kept(path, "markers")


def test_root(tmp_path: Path, make_session) -> None:
    session = make_session()
    path = session.path / "root.xml"
    _inject_unknowns(path)
    _inject_unknowns(path, "cameras/camera[@id='3']")
    description = read_session_description(path)
    write_session_description(path, description)
    _assert_unknowns_kept(path)
    _assert_unknowns_kept(path, "cameras/camera[@id='3']")
    assert read_session_description(path) == description


def test_session_create_and_open(make_session) -> None:
    session = make_session(frames=4)
    opened = Session.open(session.path)
    assert opened.description == session.description
    assert opened.calibration.stereo == thesis_calibration().stereo
    assert opened.calibration.hand_dimensions == HandDimensions.thesis()
    assert [fs.index for fs in opened.frame_sets()] == [0, 1, 2, 3]
    assert all(fs.complete for fs in opened.frame_sets())
    assert opened.check() == []
    for name in ("root.xml", "calibration.xml", "hand_dimensions.xml", "color_thresholds.xml"):
        assert (session.path / name).read_bytes().startswith(DECLARATION)


def test_session_output_round_trip(make_session) -> None:
    session = make_session()
    config = _configuration()
    session.write_output(config)
    assert session.output_path(12).name == "000012.xml"
    back = session.read_output(12)
    assert back is not None and back.frame == 12
    assert session.read_output(0) is None
