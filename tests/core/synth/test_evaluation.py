"""The goal metrics of issue 11 against outputs made from the truth itself."""

from __future__ import annotations

import itertools
import shutil
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.session import LabelledPoint, Session
from handle_app.core.synth.evaluation import DEPTH_BANDS, WRONG_LABEL_MM, evaluate_session, goal_failures
from handle_app.core.synth.ground_truth import GroundTruth, read_ground_truth
from helpers.truth_outputs import SAMPLE_SESSION, configuration_from_truth


def _shown_by(marker: object) -> int:
    return int(np.count_nonzero(np.asarray(marker.coverage) > 0))  # type: ignore[attr-defined]


@pytest.fixture()
def sample(tmp_path: Path) -> tuple[Session, GroundTruth]:
    """The sample session, its first 12 frame sets written from the truth with every
    marker that two cameras show (as a perfect processing would)."""
    path = tmp_path / "sample"
    shutil.copytree(SAMPLE_SESSION, path, ignore=shutil.ignore_patterns("output"))
    session = Session.open(path)
    truth = read_ground_truth(path / "ground_truth.json")
    truth.frames = truth.frames[:12]
    for frame in truth.frames:
        unseen = [m.key for m in frame.markers if _shown_by(m) < 2]
        session.write_output(configuration_from_truth(frame, drop=unseen))
    return session, truth


def test_perfect_outputs(sample: tuple[Session, GroundTruth]) -> None:
    session, truth = sample
    evaluation = evaluate_session(session, truth)
    overall = evaluation.overall
    eligible = sum(m.clean_cameras >= 2 for f in truth.frames for m in f.markers)
    assert overall.eligible == eligible > 200
    assert overall.labelled_share == 1.0
    assert overall.wrong == 0 and overall.labelled_unseen == 0
    assert overall.marker_median == pytest.approx(0.0, abs=1e-4)  # the files round to 1e-5 mm
    assert overall.joint_median == pytest.approx(0.0, abs=1e-4)  # the files round to 1e-5 mm
    assert evaluation.base_frames == evaluation.processed == 12
    # the sample's hand is at 600-700 mm: every marker view is in the near band
    assert evaluation.bands["400-700mm"].eligible == eligible
    assert evaluation.bands["~1000mm"].eligible == 0
    # the truth outputs carry no DH chains, so no angles: that goal is unmeasured (fails)
    failures = goal_failures(evaluation)
    assert failures and all("flexion" in f for f in failures)


def test_swapped_missing_and_invented_labels(sample: tuple[Session, GroundTruth]) -> None:
    session, truth = sample
    frame = truth.frames[3]
    config = session.read_output(frame.index)
    assert config is not None
    by_key = {f"{m.finger}.{m.name}": m for m in config.markers}
    tip_i, tip_m = by_key.pop("index.tip"), by_key.pop("middle.tip")
    by_key.pop("ring.pip")
    swapped = [LabelledPoint("index", "tip", tip_m.position), LabelledPoint("middle", "tip", tip_i.position)]
    unseen = next((m for f in truth.frames for m in f.markers if _shown_by(m) < 2), None)
    config.markers = [*by_key.values(), *swapped]
    session.write_output(config)
    evaluation = evaluate_session(session, truth)
    assert evaluation.overall.wrong == 2
    assert np.linalg.norm(tip_i.position - tip_m.position) > WRONG_LABEL_MM
    assert evaluation.overall.eligible_labelled == evaluation.overall.eligible - 3 + 2
    assert any("index.tip" in e for e in evaluation.overall.examples)
    assert evaluation.overall.wrong_share == pytest.approx(2 / evaluation.overall.labelled)
    if unseen is not None:  # a label where fewer than two cameras show the marker
        other = next(f for f in truth.frames if unseen in f.markers)
        config = session.read_output(other.index)
        assert config is not None
        config.markers.append(LabelledPoint(unseen.finger, unseen.joint, unseen.centre))
        session.write_output(config)
        assert evaluate_session(session, truth).overall.labelled_unseen == 1


def test_depth_bands_are_disjoint() -> None:
    ranges = sorted(DEPTH_BANDS.values())
    assert all(a[1] <= b[0] for a, b in itertools.pairwise(ranges))
