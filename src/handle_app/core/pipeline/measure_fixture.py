"""Measure a session's wrist fixture and write it into its hand_dimensions.xml.

The labelled fixture markers of every frame set come from the session's ``output/``
where every frame set has been processed (and ``reprocess`` is off), else from running
the image, stereo and hand stages here, in frame order, with the fixture identified
from the data (any ``<fixture>`` the session has is not used, so a wrong one cannot
bias its own replacement). :func:`~handle_app.core.hand.fixture_measurement.measure_fixture`
checks the result; :func:`write_measured_fixture` writes only a measurement that passed.
On a left hand the coordinates are in its own base frame (``w1``, radial, on its -Y).
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import WRIST, WRIST_MARKERS, Handedness
from handle_app.core.hand.fixture_measurement import (
    FixtureMeasurement,
    FixtureMeasurementOptions,
    measure_fixture,
)
from handle_app.core.hand.handed_reconstruction import HandedReconstructor
from handle_app.core.hand.mirroring import handedness_of, left_hand_fixture
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.image_stage import FrameStage, ImageTask
from handle_app.core.session import HandConfiguration, Session
from handle_app.core.session.hand_dimensions import write_hand_dimensions
from handle_app.core.session.lock import session_lock

ProgressCallback = Callable[[int, int], None]


class MarkerSource(StrEnum):
    """Where the labelled fixture markers came from."""

    OUTPUT = "output"  # the session's processed output/ files
    PROCESSED = "processed"  # the image, stereo and hand stages, run here


@dataclass(frozen=True)
class SessionFixtureMeasurement:
    """The measurement of one session and where its markers came from."""

    measurement: FixtureMeasurement
    source: MarkerSource


def _wrist_markers(config: HandConfiguration, hands: Counter[Handedness]) -> dict[str, np.ndarray] | None:
    """The labelled fixture markers of ``config`` (None: not all three), its hand counted."""
    found = {m.name: m.position for m in config.markers if m.finger == WRIST and m.name in WRIST_MARKERS}
    if len(found) != len(WRIST_MARKERS):
        return None
    hands[handedness_of(config)] += 1
    return found


def measure_session_fixture(
    session: Session,
    *,
    reprocess: bool = False,
    options: FixtureMeasurementOptions | None = None,
    imaging: ImagingParameters | None = None,
    progress: ProgressCallback | None = None,
) -> SessionFixtureMeasurement:
    """Measure the fixture of ``session`` (module doc).

    Raises:
        ProcessingError: the session has no frame sets.
    """
    frame_sets = list(session.frame_sets())
    if not frame_sets:
        raise ProcessingError(f"{session.path.name}: no frame sets (the cameras' data.xml list no frames)")
    labelled: list[dict[str, np.ndarray] | None] = []
    hands: Counter[Handedness] = Counter()
    processed = [session.output_path(fs.index).exists() for fs in frame_sets]
    if not reprocess and all(processed):
        for k, fs in enumerate(frame_sets):
            config = session.read_output(fs.index)
            labelled.append(None if config is None else _wrist_markers(config, hands))
            if progress is not None:
                progress(k + 1, len(frame_sets))
        source = MarkerSource.OUTPUT
    else:
        calibration = session.calibration
        dims = dataclasses.replace(calibration.hand_dimensions, fixture=None)
        stage = FrameStage.create(calibration, imaging or ImagingParameters())
        hand = HandedReconstructor(dims, calibration.color_thresholds)
        for k, fs in enumerate(frame_sets):
            images = {
                camera: (str(session.image_path(camera, record)), session.image_label(camera, record))
                for camera, record in fs.frames.items()
                if record is not None
            }
            result = stage.run(ImageTask(fs.index, images))
            labelled.append(_wrist_markers(hand.reconstruct(result.stereo.points, frame=fs.index), hands))
            if progress is not None:
                progress(k + 1, len(frame_sets))
        source = MarkerSource.PROCESSED
    measurement = measure_fixture(
        labelled,
        marker_diameter=session.calibration.hand_dimensions.wrist_marker_diameter,
        options=options or FixtureMeasurementOptions(),
    )
    if measurement.fixture is not None and hands[Handedness.LEFT] > hands[Handedness.RIGHT]:
        measurement = dataclasses.replace(measurement, fixture=left_hand_fixture(measurement.fixture))
    return SessionFixtureMeasurement(measurement, source)


def write_measured_fixture(session: Session, measurement: FixtureMeasurement) -> None:
    """Write the passed ``measurement`` as ``<fixture>`` of the session's hand_dimensions.xml
    (atomically; everything else in the file kept) and into ``session.calibration``.

    Raises:
        ProcessingError: the measurement did not pass its checks.
        SessionBusyError: a ``process`` or ``batch`` is writing the session (nothing written).
    """
    if not measurement.ok or measurement.fixture is None:
        raise ProcessingError(f"the fixture measurement failed and is not written: {measurement.reason}")
    calibration = session.calibration
    dims = dataclasses.replace(calibration.hand_dimensions, fixture=measurement.fixture)
    with session_lock(session.path, doing="written (the measured fixture)"):
        write_hand_dimensions(session.path / calibration.index.hand_dimensions_file, dims)
    calibration.hand_dimensions = dims


__all__ = ["MarkerSource", "SessionFixtureMeasurement", "measure_session_fixture", "write_measured_fixture"]
