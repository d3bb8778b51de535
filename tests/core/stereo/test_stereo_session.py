"""End to end on a synthetic session: ground-truth pixel centres as blobs, every frame set."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import Session
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.ground_truth import FILE_NAME, FrameTruth, read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session

MIN_COVERAGE = 0.95
CENTROID_NOISE_PX = 0.1


@pytest.fixture(scope="module")
def session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("stereo") / "tip"
    synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, 6, seed=4, workers=1))
    return path


def frame_detections(
    frame: FrameTruth, rng: np.random.Generator
) -> tuple[dict[int, CameraDetections], dict[tuple[int, str, int], str]]:
    """Blobs at the projected centres of markers at least 95 % visible, 0.1 px noise."""
    detections = {c: CameraDetections(c) for c in (1, 2, 3)}
    truth: dict[tuple[int, str, int], str] = {}
    for marker in frame.markers:
        if marker.color is None:
            continue
        kind = MarkerKind.WRIST if marker.finger == "wrist" else MarkerKind.FINGER
        for camera in (1, 2, 3):
            if marker.coverage[camera - 1] < MIN_COVERAGE:
                continue
            blobs = detections[camera].blobs.setdefault(marker.color, [])
            truth[(camera, marker.color, len(blobs))] = marker.key
            centroid = marker.pixel[camera - 1] + rng.normal(0.0, CENTROID_NOISE_PX, 2)
            blobs.append(Blob(centroid, 30.0, 1.0, marker.color, kind))
    return detections, truth


def test_markers_of_a_session_are_reconstructed(session: Path) -> None:
    opened = Session.open(session)
    rig = StereoRig.from_session(opened)
    truth_file = read_ground_truth(session / FILE_NAME)
    rng = np.random.default_rng(0)
    errors = []
    reconstructible = found = 0
    for frame in truth_file.frames:
        detections, truth = frame_detections(frame, rng)
        result = reconstruct(detections, rig)
        seen = {key for (camera, _, _), key in truth.items()}
        pairs_possible = {
            m.key
            for m in frame.markers
            if m.color is not None and sum(m.coverage[c] >= MIN_COVERAGE for c in (0, 1)) == 2
        } | {
            m.key
            for m in frame.markers
            if m.color is not None and sum(m.coverage[c] >= MIN_COVERAGE for c in (1, 2)) == 2
        }
        reconstructible += len(pairs_possible & seen)
        keys = []
        for point in result.points:
            markers = {truth[(camera, point.color, index)] for camera, index in point.blobs.items()}
            assert len(markers) == 1, f"frame {frame.index}: a point made of blobs of {sorted(markers)}"
            key = markers.pop()
            keys.append(key)
            errors.append(float(np.linalg.norm(point.position - frame.marker(key).centre)))
        assert len(keys) == len(set(keys)), f"frame {frame.index}: a marker reconstructed twice"
        found += len(keys)
    errors_mm = np.array(errors)
    assert found >= 0.95 * reconstructible
    assert np.median(errors_mm) <= 0.5
    assert np.percentile(errors_mm, 95) <= 1.5
