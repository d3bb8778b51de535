"""The output writer's direct formatting against the lxml tree it replaces (same bytes),
its fallbacks, and non-durable writing."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session import (
    BaseFrame,
    DHFrame,
    HandConfiguration,
    HandDimensions,
    LabelledPoint,
    Problem,
)
from handle_app.core.session.output import (
    as_read_back,
    hand_configuration_bytes,
    hand_configuration_tree,
    read_hand_configuration,
    write_hand_configuration,
    written_configuration,
)
from handle_app.core.session.xmlio import xml_bytes
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import Motion, motion_frames
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()


def _tree_bytes(config: HandConfiguration) -> bytes:
    return xml_bytes(hand_configuration_tree(config))


@pytest.fixture(scope="module")
def configurations() -> list[HandConfiguration]:
    """Complete, degraded (points dropped) and failed (no wrist) hand configurations."""
    rng = np.random.default_rng(8)
    reconstructor = HandReconstructor(DIMS, glove_color_thresholds())
    out = []
    for index, frame in enumerate(motion_frames(Motion.FIST, 12, seed=2)):
        assert frame.pose is not None
        points, names, _ = glove_points(frame.pose, DIMS, rng)
        if index % 3 == 1:
            points = [p for k, p in enumerate(points) if k % 5]  # some markers missing
        if index % 3 == 2 and index % 2:  # no wrist fixture
            points = [p for p, (finger, _joint) in zip(points, names, strict=True) if finger != "wrist"]
        out.append(reconstructor.reconstruct(points, frame=index, timestamp=1765620000.0 + index / 60))
    return out


def test_same_bytes_as_the_tree(configurations) -> None:
    assert any(c.model_complete for c in configurations)
    assert any(c.base_frame is None for c in configurations)
    assert any(c.base_frame is not None and not c.model_complete for c in configurations)
    for config in configurations:
        assert hand_configuration_bytes(config) == _tree_bytes(config)


def test_same_bytes_for_edge_cases() -> None:
    awkward = "a <b> & \"c\" 'd'\n\ttabbed\r ü ☃"
    problems = [
        Problem("image", awkward, camera=2, file='cam_2/"odd" & <name>.jpg'),
        Problem("hand", ""),
        Problem("stereo", "   "),
    ]
    configurations = [
        HandConfiguration(model_complete=False),
        HandConfiguration(model_complete=False, frame=0, has_dh_parameters=False, timestamp=0.5),
        HandConfiguration(model_complete=False, frame=7, chains={}, problems=problems),
        HandConfiguration(
            model_complete=True,
            frame=3,
            scale_factor=1.0,
            base_frame=BaseFrame(np.array([1.0, -2.0, 3e-9]), np.eye(3)[0], np.eye(3)[1], np.eye(3)[2]),
            wrist_chain=[DHFrame(1, 0.1, 0.0, 0.0, np.pi / 2)],
            chains={Finger.INDEX: [DHFrame(2, -1e-12, -0.0, 55.5, -np.pi / 2)], Finger.LITTLE: []},
            markers=[LabelledPoint("index", "mcp", np.array([np.nan, np.inf, -1.0]))],
            unassigned=[np.array([1.0, 2.0, 3.0]), np.array([-0.0000004, 5.0, 6.0])],
            joint_centres=[LabelledPoint("wrist", "ru", np.array([0.0, 0.0, 600.0]))],
        ),
    ]
    configurations.append(  # a '%' in a text: the writer's template is a %-format
        HandConfiguration(
            model_complete=False,
            frame=4,
            timestamp=1.0e9,
            markers=[LabelledPoint("index%s", "mcp%", np.array([1.0, 2.0, 3.0]))],
            joint_centres=[LabelledPoint("%%", "%(name)s", np.array([4.0, 5.0, 6.0]))],
            problems=[Problem("image%d", "100 % of %s", camera=1, file="cam_1/%06d.jpg")],
        )
    )
    for config in configurations:
        assert hand_configuration_bytes(config) == _tree_bytes(config)
        written = written_configuration(config)
        assert written.data == _tree_bytes(config)
        # pickled: bit for bit, NaN included (== says NaN != NaN)
        assert pickle.dumps(written.read_back) == pickle.dumps(as_read_back(config))


def test_written_configuration_is_the_bytes_and_their_read_back(configurations, tmp_path: Path) -> None:
    for config in configurations:
        written = written_configuration(config)
        assert written.data == hand_configuration_bytes(config)
        assert written.read_back == as_read_back(config)
        path = tmp_path / f"{config.frame:06d}.xml"
        path.write_bytes(written.data)
        read = read_hand_configuration(path)
        read.problems = list(config.problems)  # texts are not numbers: kept as they are
        assert written.read_back == read


def test_text_lxml_refuses_is_refused_the_same(tmp_path: Path) -> None:
    config = HandConfiguration(model_complete=False, problems=[Problem("image", "control \x01 character")])
    with pytest.raises(ValueError):
        _tree_bytes(config)
    with pytest.raises(ValueError):
        write_hand_configuration(tmp_path / "000000.xml", config, durable=False)
    assert list(tmp_path.iterdir()) == []


def test_kept_extras_are_written_through_the_tree(tmp_path: Path, configurations) -> None:
    path = tmp_path / "000001.xml"
    write_hand_configuration(path, configurations[0])
    tree = etree.parse(str(path))
    markers = tree.getroot().find("markers")
    assert markers is not None
    etree.SubElement(markers, "future_element").text = "42"
    tree.getroot().set("future_attribute", "kept")
    tree.write(str(path), xml_declaration=True, encoding="UTF-8")
    back = read_hand_configuration(path)
    data = hand_configuration_bytes(back)
    assert data == _tree_bytes(back)
    assert b"<future_element>42</future_element>" in data and b'future_attribute="kept"' in data
    written = written_configuration(back)
    assert written.data == data and written.read_back == as_read_back(back)


def test_durable_and_staged_writes_give_the_same_file(tmp_path: Path, configurations) -> None:
    for config in configurations[:3]:
        durable, staged = tmp_path / "durable.xml", tmp_path / "staged.xml"
        write_hand_configuration(durable, config)
        write_hand_configuration(staged, config, durable=False)
        assert durable.read_bytes() == staged.read_bytes() == _tree_bytes(config)
        assert read_hand_configuration(staged) == read_hand_configuration(durable)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["durable.xml", "staged.xml"]  # no temporary files


def test_bad_scale_factor_is_refused() -> None:
    with pytest.raises(SessionFormatError, match="scale_factor"):
        hand_configuration_bytes(HandConfiguration(model_complete=False, scale_factor=0.0))
