"""Thesis 6.2.2: the 100 mm rod moved from 400 to 850 mm (table 6.9)."""

from __future__ import annotations

import numpy as np
import pytest

from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.motions import ROD_LENGTH, Motion, motion_frames
from helpers.stereo_scenes import ScenePoint, film, synth_stereo_rig

CENTROID_NOISE_PX = 0.1
THESIS_MERGED_STD_MM = 0.3042  # table 6.9, both pairs
REQUIRED_STD_MM = 0.30


@pytest.fixture(scope="module")
def lengths() -> dict[str, np.ndarray]:
    rig: StereoRig = synth_stereo_rig()
    rng = np.random.default_rng(69)
    frames = motion_frames(Motion.ROD, 240, seed=2)
    found: dict[str, list[float]] = {"pair 1": [], "pair 2": [], "merged": [], "three views": []}
    thesis = StereoParameters(scheme=PairScheme.THESIS_PAIRS)
    depths = []
    for frame in frames:
        assert frame.rod is not None
        ends = frame.rod.centres
        depths.append(ends[:, 2].mean())
        detections, _ = film(
            [ScenePoint(e, "yellow", MarkerKind.WRIST) for e in ends], noise_px=CENTROID_NOISE_PX, rng=rng
        )
        result = reconstruct(detections, rig, parameters=thesis)
        every = reconstruct(detections, rig, marker_radii_mm=(3.0, 7.5))
        for name, points in (
            ("pair 1", result.per_pair[1]),
            ("pair 2", result.per_pair[2]),
            ("merged", [p for p in result.points if len(p.pairs) == 2]),
            ("three views", [p for p in every.points if len(p.blobs) == 3 and p.kind is MarkerKind.WRIST]),
        ):
            assert len(points) == 2, (
                f"{name}: the rod at {ends[:, 2].mean():.0f} mm gave {len(points)} spheres"
            )
            found[name].append(float(np.linalg.norm(points[0].position - points[1].position)))
    assert min(depths) < 450 and max(depths) > 800  # the sweep covers the thesis's depths
    return {name: np.array(values) for name, values in found.items()}


@pytest.mark.parametrize("name", ["pair 1", "pair 2", "merged", "three views"])
def test_rod_length_is_as_steady_as_the_thesis_rig(lengths: dict[str, np.ndarray], name: str) -> None:
    deviation = lengths[name] - ROD_LENGTH
    assert np.std(deviation) <= REQUIRED_STD_MM
    assert abs(np.mean(deviation)) <= 0.1  # no bias from the exact calibration
    assert np.max(np.abs(deviation)) < 1.5  # thesis: maximum deviation under 1.5 mm


def test_merging_keeps_the_length_steady(lengths: dict[str, np.ndarray]) -> None:
    """Averaging the pairs (which share camera 2) is no worse than the worse pair."""
    merged = np.std(lengths["merged"])
    assert merged <= max(np.std(lengths["pair 1"]), np.std(lengths["pair 2"]))
    assert merged <= THESIS_MERGED_STD_MM
    assert np.std(lengths["three views"]) <= merged  # all three cameras at once: no worse
