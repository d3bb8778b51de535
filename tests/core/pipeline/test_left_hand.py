"""A left hand rendered by our synthetic rig, processed end to end: labelled, its angles
those of the ground truth (a left hand's mean what a right hand's do), the output
saying which hand it was."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.hand.anatomy import WRIST, Handedness
from handle_app.core.hand.angles import joint_angles
from handle_app.core.hand.fixture_measurement import FixtureMeasurementOptions
from handle_app.core.hand.mirroring import handedness_of
from handle_app.core.pipeline.measure_fixture import measure_session_fixture
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.synth.evaluation import evaluate_session, goal_failures
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from handle_app.core.synth.variants import Variant

FRAMES = 8


@pytest.fixture(scope="module", params=["learned", "measured"])
def left_session(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    variant = replace(
        Variant.thesis(), handedness=Handedness.LEFT, measured_fixture=request.param == "measured"
    )
    path = tmp_path_factory.mktemp("left") / request.param
    options = SynthOptions(motion=Motion.FINGER_FLEX, frames=FRAMES, workers=1, variant=variant)
    synthesize_session(path, options)
    process_session(Session.open(path), ProcessingOptions(workers=1))
    return path


def test_the_left_hand_meets_the_goals_of_a_right_one(left_session: Path) -> None:
    session = Session.open(left_session)
    truth = read_ground_truth(left_session / "ground_truth.json")
    evaluation = evaluate_session(session, truth)
    assert evaluation.base_frames == FRAMES
    assert evaluation.overall.eligible > 20 * FRAMES
    assert not goal_failures(evaluation)


def test_its_abduction_has_a_right_hands_sign(left_session: Path) -> None:
    session = Session.open(left_session)
    truth = read_ground_truth(left_session / "ground_truth.json")
    errors = []
    for frame in truth.frames:
        config = session.read_output(frame.index)
        assert config is not None and handedness_of(config) is Handedness.LEFT
        for label, value in joint_angles(config).items():
            if label.endswith(".mcp.abduction") and not label.startswith("thumb"):
                errors.append(abs(value - frame.angles_deg[label]))
    assert len(errors) == 4 * FRAMES and np.median(errors) <= 2.0


def test_the_file_names_the_hand_and_keeps_w1_radial(left_session: Path) -> None:
    text = (left_session / "output" / "000000.xml").read_text()
    assert text.count("<hand>left</hand>") == 1
    config = Session.open(left_session).read_output(0)
    assert config is not None and config.base_frame is not None
    truth = read_ground_truth(left_session / "ground_truth.json").frames[0]
    wrist = {m.name: m.position for m in config.markers if m.finger == WRIST}
    true_wrist = {m.joint: m.centre for m in truth.markers if m.finger == WRIST}
    assert all(np.linalg.norm(wrist[n] - true_wrist[n]) < 1.0 for n in ("w1", "w2", "w3"))
    assert truth.base2ref is not None
    assert np.allclose(config.base_frame.base2ref[:3, :3], truth.base2ref[:3, :3], atol=0.05)


def test_its_fixture_is_measured_in_the_left_hands_own_base_frame(left_session: Path) -> None:
    session = Session.open(left_session)
    result = measure_session_fixture(session, options=FixtureMeasurementOptions(min_frames=FRAMES))
    assert result.measurement.ok, result.measurement.reason
    fixture = result.measurement.fixture
    assert fixture is not None
    true = Variant.thesis().fixture.worn_on(Handedness.LEFT).offsets
    for name in ("w1", "w2", "w3"):
        assert np.allclose(fixture.markers[name], true[name], atol=1.0), name  # w1 on -Y
