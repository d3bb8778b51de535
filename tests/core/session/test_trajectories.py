"""Loading a session's outputs into arrays, against the synthetic ground truth they were written from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.errors import SessionFormatError
from handle_app.core.hand.anatomy import Finger
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.trajectories import JOINT_KEYS, load_trajectories, session_frame_rate
from handle_app.core.synth.ground_truth import FILE_NAME, read_ground_truth
from helpers.samples import copy_sample
from helpers.truth_outputs import write_truth_outputs

SAMPLE = Path(__file__).resolve().parents[3] / "sessions_sample" / "tip-to-tip"
BROKEN = 7
UNPROCESSED = (8, 9)
DEGRADED = 3


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Session:
    path = tmp_path_factory.mktemp("traj") / "tip-to-tip"
    copy_sample(SAMPLE, path)
    opened = Session.open(path)
    frames = [i for i in opened.frame_set_indices() if i not in UNPROCESSED]
    write_truth_outputs(opened, frames=frames, drop={DEGRADED: ["index.dip", "index.tip"]})
    opened.output_path(BROKEN).write_text("<hand_configuration><model_complete>2</model_complete>")
    return opened


def test_joint_centres_match_truth(session: Session) -> None:
    trajectories = load_trajectories(session, angles=lambda _c: {})
    truth = read_ground_truth(session.path / FILE_NAME)
    assert trajectories.frames.tolist() == list(range(60))
    assert trajectories.joint_centres.shape == (60, len(JOINT_KEYS), 3)
    for frame in (0, 30, 59):
        for key, centre in truth.frames[frame].joint_centres.items():
            # the XML keeps six decimals of mm * 0.1
            np.testing.assert_allclose(trajectories.joint(key)[frame], centre, atol=1e-4)


def test_unprocessed_degraded_and_broken_frames(session: Session) -> None:
    trajectories = load_trajectories(session, angles=lambda _c: {})
    expected = np.ones(60, bool)
    expected[[BROKEN, *UNPROCESSED]] = False
    np.testing.assert_array_equal(trajectories.processed, expected)
    assert trajectories.processed_count == 57
    assert set(trajectories.unreadable) == {BROKEN}
    assert "output/000007.xml" in trajectories.unreadable[BROKEN]
    assert np.all(np.isnan(trajectories.joint_centres[list(UNPROCESSED)]))
    assert np.all(np.isnan(trajectories.joint("index.tip")[DEGRADED]))
    assert np.all(np.isfinite(trajectories.joint("index.pip")[DEGRADED]))


def test_fingertip_distance_matches_truth(session: Session) -> None:
    trajectories = load_trajectories(session, angles=lambda _c: {})
    truth = read_ground_truth(session.path / FILE_NAME)
    distance = trajectories.fingertip_distance(Finger.THUMB, Finger.INDEX)
    for frame in (0, 20, 59):
        joints = truth.frames[frame].joint_centres
        expected = float(np.linalg.norm(joints["thumb.tip"] - joints["index.tip"]))
        assert distance[frame] == pytest.approx(expected, abs=1e-3)
    assert np.isnan(distance[DEGRADED])  # the index tip was not reconstructed


def test_angles_come_from_the_given_function(session: Session) -> None:
    seen: list[int | None] = []

    def angles(config: HandConfiguration) -> dict[str, float]:
        seen.append(config.frame)
        if config.frame == 5:
            raise SessionFormatError("output/000005.xml", "no chain")
        return {"index.pip.flexion": float(config.frame or 0)}

    trajectories = load_trajectories(session, angles=angles)
    series = trajectories.angles["index.pip.flexion"]
    assert series[10] == 10.0
    assert np.isnan(series[5]) and np.isnan(series[8])
    assert len(seen) == 57
    assert trajectories.angles_note is None


def test_progress_and_position(session: Session) -> None:
    calls: list[tuple[int, int]] = []
    trajectories = load_trajectories(
        session, angles=lambda _c: {}, progress=lambda d, t: calls.append((d, t))
    )
    assert calls[-1] == (60, 60) and len(calls) == 60
    assert trajectories.position(12) == 12
    assert trajectories.position(600) is None


def test_frame_rate_from_timestamps(session: Session) -> None:
    truth = read_ground_truth(session.path / FILE_NAME)
    assert session_frame_rate(session) == pytest.approx(truth.fps, rel=1e-3)
