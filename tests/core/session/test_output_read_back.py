"""``as_read_back``: a configuration's numbers as the file written from it reads back."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.session import HandConfiguration
from handle_app.core.session.output import as_read_back, read_hand_configuration, write_hand_configuration
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import Motion, motion_frames
from helpers.hand_markers import glove_points
from helpers.sessions import thesis_calibration


@pytest.fixture(scope="module")
def configurations() -> list[HandConfiguration]:
    """Complete, degraded and failed configurations, unrounded, as the hand stage makes them."""
    dims = thesis_calibration().hand_dimensions
    rng = np.random.default_rng(3)
    reconstructor = HandReconstructor(dims, glove_color_thresholds())
    out = []
    for index, frame in enumerate(motion_frames(Motion.FINGER_FLEX, 9, seed=4)):
        assert frame.pose is not None
        points, _names, _ = glove_points(frame.pose, dims, rng)
        if index % 3 == 1:
            points = [p for k, p in enumerate(points) if k % 4]
        if index % 3 == 2:
            points = points[3:]
        out.append(reconstructor.reconstruct(points, frame=index, timestamp=1765620000.0 + index / 60 + 1e-7))
    return out


@pytest.mark.parametrize("scale", [0.1, 1.0, 1 / 3])
def test_equals_the_file_read_back(configurations, tmp_path: Path, scale: float) -> None:
    for original in configurations:
        config = dataclasses.replace(original, scale_factor=scale)
        path = tmp_path / f"{config.frame:06d}.xml"
        write_hand_configuration(path, config, durable=False)
        read = read_hand_configuration(path)
        read.problems = list(config.problems)  # texts are not numbers: kept as they are
        assert as_read_back(config) == read
    assert any(as_read_back(c) != c for c in configurations)  # the hand stage's numbers are not rounded
