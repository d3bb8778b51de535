"""The results on the time grid: every frame set on its sample, what is missing listed."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.export import results as results_module
from handle_app.core.export.results import MARKER_KEYS, frame_ranges, load_results
from handle_app.core.session import Session
from handle_app.core.session.trajectories import JOINT_KEYS


def test_every_frame_set_on_its_sample_with_the_xml_values(processed: Session) -> None:
    results = load_results(processed, angles=False, kinematics=True)
    assert results.samples == 60 and (results.frame_sets == np.arange(60)).all()
    assert results.rate == pytest.approx(60.0, rel=1e-4) and results.first_frame == 1
    assert not results.problems and set(results.outcomes) <= {"complete", "degraded"}
    config = processed.read_output(25)
    assert config is not None
    for marker in config.markers:
        np.testing.assert_array_equal(
            results.markers[25, MARKER_KEYS.index(f"{marker.finger}.{marker.name}")], marker.position
        )
    for joint in config.joint_centres:
        np.testing.assert_array_equal(
            results.joints[25, JOINT_KEYS.index(f"{joint.finger}.{joint.name}")], joint.position
        )
    assert results.root_rotation is not None and results.bone_axes is not None
    assert config.base_frame is not None
    np.testing.assert_array_equal(results.root_rotation[25], config.base_frame.base2ref[:3, :3])
    np.testing.assert_allclose(np.linalg.norm(results.bone_axes[25], axis=1), 1.0, atol=1e-6)  # 6 decimals


def test_worker_processes_read_the_same(processed: Session, monkeypatch: pytest.MonkeyPatch) -> None:
    serial = load_results(processed, angles=True)
    monkeypatch.setattr(results_module, "PARALLEL_FROM", 10)
    monkeypatch.setattr(results_module, "CHUNK", 16)
    parallel = load_results(processed, angles=True)
    assert parallel.outcomes == serial.outcomes
    assert serial.angles is not None and parallel.angles is not None
    np.testing.assert_array_equal(parallel.markers, serial.markers)
    np.testing.assert_array_equal(parallel.angles, serial.angles)


def test_unreadable_and_unprocessed_frame_sets_are_listed(processed_copy: Session) -> None:
    session = processed_copy
    for frame in (3, 4, 5, 9):
        session.output_path(frame).unlink()
    session.output_path(7).write_text("<hand_configuration>")
    results = load_results(session, angles=False)
    assert "frame sets 3-5, 7, 9 (5 of 60) are not processed" in results.problems[0]
    assert "000007.xml" in results.problems[1]
    assert results.outcomes[3] == "unprocessed" and np.isnan(results.markers[3]).all()


def test_frame_ranges() -> None:
    assert frame_ranges([1, 2, 3, 7, 9, 10]) == "1-3, 7, 9-10"
    assert frame_ranges(list(range(0, 40, 2)), limit=3) == "0, 2, 4 and 17 more ranges"
