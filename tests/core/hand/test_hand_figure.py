"""The drawable figure of a hand configuration: joints, bones, degraded chains."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handle_app.core.hand.hand_figure import hand_figure
from handle_app.core.session import HandDimensions
from handle_app.core.synth.ground_truth import FILE_NAME, read_ground_truth
from helpers.truth_outputs import configuration_from_truth

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"


def _truth_frame():
    return read_ground_truth(SAMPLE / FILE_NAME).frames[10]


def test_complete_hand_has_every_joint_and_bone() -> None:
    truth = _truth_frame()
    dims = HandDimensions.thesis()
    figure = hand_figure(configuration_from_truth(truth), dims)
    assert len(figure.joints) == 21 and len(figure.bones) == 20
    assert figure.complete and figure.base2ref is not None
    wrist = figure.joint_names.index("ru")
    assert figure.joint_radii[wrist] == dims.wrist_diameter / 2
    pip = [
        i
        for i, (f, n) in enumerate(zip(figure.joint_fingers, figure.joint_names, strict=True))
        if (f, n) == ("index", "pip")
    ]
    assert (
        figure.joint_radii[pip[0]]
        == dims.fingers[next(f for f in dims.fingers if f.value == "index")].joints["pip"] / 2
    )
    for (a, b), radius in zip(figure.bones, figure.bone_radii, strict=True):
        assert 0 < radius <= min(figure.joint_radii[a], figure.joint_radii[b])
    np.testing.assert_allclose(figure.joints[wrist], truth.joint_centres["wrist.ru"])
    assert len(figure.markers) == 23 and len(figure.unassigned) == 0


def test_degraded_chain_stops_at_the_first_missing_joint() -> None:
    truth = _truth_frame()
    # the index's PIP is missing: its DIP and tip are not drawn even though present
    config = configuration_from_truth(truth, drop=["index.pip"])
    figure = hand_figure(config, HandDimensions.thesis())
    index_joints = [n for f, n in zip(figure.joint_fingers, figure.joint_names, strict=True) if f == "index"]
    assert index_joints == ["mcp"]
    assert figure.bone_fingers.count("index") == 1
    assert not figure.complete


def test_empty_configuration() -> None:
    truth = _truth_frame()
    config = configuration_from_truth(truth)
    config.joint_centres, config.markers = [], []
    figure = hand_figure(config, HandDimensions.thesis())
    assert figure.empty and figure.centre() is None
    assert figure.bones.shape == (0, 2)
