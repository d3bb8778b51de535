"""measure_session_fixture on a rendered session: the renderer's triangle, measured."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from handle_app.core.hand.fixture_measurement import FixtureMeasurementOptions
from handle_app.core.pipeline.measure_fixture import (
    MarkerSource,
    measure_session_fixture,
    write_measured_fixture,
)
from handle_app.core.session import Session
from handle_app.core.session.hand_dimensions import read_hand_dimensions
from handle_app.core.synth.glove import FIXTURE_OFFSETS_BASE
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session


def test_the_rendered_fixture_is_measured_from_the_images(tmp_path: Path) -> None:
    path = tmp_path / "still"
    synthesize_session(path, SynthOptions(Motion.WRIST, 5, seed=1, workers=1))
    session = Session.open(path)
    result = measure_session_fixture(session, options=FixtureMeasurementOptions(min_frames=4))
    assert result.source is MarkerSource.PROCESSED
    measurement = result.measurement
    assert measurement.ok, measurement.reason
    assert measurement.fixture is not None
    for name, truth in FIXTURE_OFFSETS_BASE.items():
        np.testing.assert_allclose(measurement.fixture.markers[name], truth, atol=1.0)
    write_measured_fixture(session, measurement)
    assert read_hand_dimensions(path / "hand_dimensions.xml").fixture == measurement.fixture
