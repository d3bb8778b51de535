"""DH parameters (tables 4.9-4.11) and their forward kinematics."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import FINGERS, Finger
from handle_app.core.hand.dh import FINGER_FRAMES, THUMB_FRAMES, finger_chain, frames_reached
from handle_app.core.hand.kinematics import joint_centres_from_dh
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.output import DHFrame, read_hand_configuration, write_hand_configuration
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import Motion, motion_frames
from helpers.hand_markers import glove_points

DIMS = HandDimensions.thesis()
LISTING_3 = Path(__file__).parents[2] / "data" / "thesis" / "listing_3_hand_configuration.xml"


@pytest.fixture(scope="module")
def configs():
    rng = np.random.default_rng(31)
    reconstructor = HandReconstructor(DIMS, glove_color_thresholds())
    out = []
    for frame in motion_frames(Motion.OBJECT_ROTATION, 12, seed=4):
        assert frame.pose is not None
        points, _, _ = glove_points(frame.pose, DIMS, rng)
        out.append(reconstructor.reconstruct(points, frame=frame.index, timestamp=1765620000.0 + frame.time))
    return out


def _max_fk_error(config) -> float:
    rebuilt = joint_centres_from_dh(config.base_frame, config.wrist_chain, config.chains)
    assert len(rebuilt) == len(config.joint_centres)
    return max(float(np.linalg.norm(rebuilt[(j.finger, j.name)] - j.position)) for j in config.joint_centres)


def test_tables_alphas_and_zero_parameters(configs) -> None:
    for config in configs:
        assert [(f.number, f.d, f.a, math.degrees(f.alpha)) for f in config.wrist_chain] == [
            (1, 0.0, 0.0, 90.0)
        ]
        for finger in FINGERS:
            chain = config.chains[finger]
            specs = THUMB_FRAMES if finger is Finger.THUMB else FINGER_FRAMES
            assert [f.number for f in chain] == [s.number for s in specs]
            assert [f.alpha for f in chain] == [s.alpha for s in specs]
            zero_d = {3, 4, 5} if finger is Finger.THUMB else {3, 4}
            zero_a = {3, 5} if finger is Finger.THUMB else {3}
            for frame in chain:
                if frame.number in zero_d:
                    assert abs(frame.d) < 1e-9, (finger, frame)
                if frame.number in zero_a:
                    assert frame.a == 0.0


def test_forward_kinematics_reproduces_centres(configs) -> None:
    assert max(_max_fk_error(c) for c in configs) < 1e-9


def test_forward_kinematics_after_writing_and_reading(configs, tmp_path: Path) -> None:
    for config in configs:
        path = tmp_path / f"{config.frame:06d}.xml"
        write_hand_configuration(path, config)
        back = read_hand_configuration(path)
        assert back.model_complete
        assert _max_fk_error(back) < 0.01


def test_degraded_chain_lists_the_frames_reached(configs) -> None:
    config = configs[0]
    frame1 = config.base_frame.base2ref @ config.wrist_chain[0].matrix()
    centres = {j.name: j.position for j in config.joint_centres if j.finger == "index"}
    full = [centres[n] for n in Finger.INDEX.marker_joints]
    for m, expected in ((1, [2]), (2, [2, 3, 4]), (3, [2, 3, 4, 5]), (4, [2, 3, 4, 5, 6])):
        chain = finger_chain(Finger.INDEX, frame1, np.array(full[:m]))
        assert [f.number for f in chain] == expected
        assert frames_reached(Finger.INDEX, m) == len(expected)
        rebuilt = joint_centres_from_dh(config.base_frame, config.wrist_chain, {Finger.INDEX: chain})
        for name, position in zip(Finger.INDEX.marker_joints[:m], full[:m], strict=True):
            np.testing.assert_allclose(rebuilt[("index", name)], position, atol=1e-9)
    assert frames_reached(Finger.THUMB, 3) == 5


def test_chain_not_following_the_table_is_an_error(configs) -> None:
    config = configs[0]
    bad = {Finger.INDEX: [DHFrame(3, 0.0, 0.0, 10.0, 0.0)]}
    with pytest.raises(ProcessingError, match="frame_2"):
        joint_centres_from_dh(config.base_frame, config.wrist_chain, bad)
    with pytest.raises(ProcessingError, match="frame_1"):
        joint_centres_from_dh(config.base_frame, [DHFrame(2, 0.0, 0.0, 0.0, 0.0)], config.chains)


def test_thesis_listing_3_index_spacing_matches_table_4_7() -> None:
    config = read_hand_configuration(LISTING_3)
    assert config.base_frame is not None
    centres = joint_centres_from_dh(config.base_frame, config.wrist_chain, config.chains)
    chain = [centres[("wrist", "ru")]] + [centres[("index", n)] for n in Finger.INDEX.marker_joints]
    spacing = np.linalg.norm(np.diff(np.array(chain), axis=0), axis=1)
    table = np.array([DIMS.bone_length(Finger.INDEX, b) for b in Finger.INDEX.bones])
    # the thesis's own reconstruction: within 15 % of the measured bones
    assert np.all(np.abs(spacing - table) <= 0.15 * table), spacing
