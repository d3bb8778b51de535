"""The whole pipeline on synthetic sessions, against their exact ground truth (issue 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session
from helpers.pipeline_eval import Evaluation, evaluate
from helpers.samples import copy_sample

SAMPLES = Path(__file__).parents[3] / "sessions_sample"


def _processed(
    source: Path, target: Path, stereo: StereoParameters | None = None
) -> tuple[Session, Evaluation]:
    copy_sample(source, target)
    session = Session.open(target)
    summary = process_session(session, ProcessingOptions(workers=2, stereo=stereo or StereoParameters()))
    assert summary.frame_sets == len(session.frame_set_indices())
    return session, evaluate(session, read_ground_truth(target / "ground_truth.json"))


@pytest.fixture(scope="module", params=["tip-to-tip", "finger-flex"])
def sample(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Evaluation:
    return _processed(SAMPLES / request.param, tmp_path_factory.mktemp("process") / request.param)[1]


def test_marker_positions(sample: Evaluation) -> None:
    errors = np.array(sample.marker_errors)
    assert len(errors) > 1000
    assert np.median(errors) <= 0.5
    assert np.percentile(errors, 95) <= 1.5


def test_joint_centres(sample: Evaluation) -> None:
    assert np.median(sample.joint_errors) <= 2.0


@pytest.mark.parametrize("kind", ["pip.flexion", "dip.flexion", "ip.flexion"])
def test_flexion_angles(sample: Evaluation, kind: str) -> None:
    assert sample.angle_median(kind) <= 2.0


def test_forward_kinematics_of_written_dh(sample: Evaluation) -> None:
    assert len(sample.fk_errors) > 1000
    assert max(sample.fk_errors) <= 0.01


def test_labels(sample: Evaluation) -> None:
    assert sample.invisible_labelled == []
    assert sample.wrong_labels == []
    # every frame set in which each marker is well seen by one pair is reconstructed complete
    assert sample.observable_frames >= 0.75 * sample.processed
    assert sample.observable_complete == sample.observable_frames


def test_heavy_occlusion_degrades_but_never_mislabels(tmp_path_factory: pytest.TempPathFactory) -> None:
    source = tmp_path_factory.mktemp("fist") / "fist"
    synthesize_session(source, SynthOptions(Motion.FIST, 24, seed=3, workers=2))
    # all three cameras: more complete, never mislabelled
    _, every = _processed(source, tmp_path_factory.mktemp("fist-every") / "fist")
    assert every.wrong_labels == [] and every.invisible_labelled == []
    # the thesis's two pairs lose markers camera 2 does not see: degraded frame sets
    thesis = StereoParameters(scheme=PairScheme.THESIS_PAIRS)
    session, result = _processed(source, tmp_path_factory.mktemp("fist-processed") / "fist", thesis)
    assert every.complete_frames >= result.complete_frames
    assert result.wrong_labels == []
    assert result.invisible_labelled == []
    outputs = [session.read_output(i) for i in session.frame_set_indices()]
    # (with marker sizes from the session and kinds at depth even the thesis's pairs now
    # reconstruct every fist frame set of this seed; where one degrades, it must be so)
    for output in outputs:
        assert output is not None
        if not output.model_complete and output.base_frame is not None:
            # a degraded chain is written as far as it was reconstructed
            assert any(
                len(chain) < (7 if f.value == "thumb" else 6) - 1 for f, chain in output.chains.items()
            )
