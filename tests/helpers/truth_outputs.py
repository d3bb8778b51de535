"""TEST ONLY: output/NNNNNN.xml written from a synthetic session's ground truth.

Stands in for the pipeline's results in GUI and trajectory tests: joint centres and
markers of ``ground_truth.json`` and a base frame from its ``base2ref``; no DH chains.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from handle_app.core.pipeline.results_index import refresh_results_index
from handle_app.core.session import BaseFrame, HandConfiguration, LabelledPoint, Session
from handle_app.core.synth.ground_truth import FILE_NAME, FrameTruth, read_ground_truth
from helpers.samples import copy_sample


def configuration_from_truth(truth: FrameTruth, *, drop: Iterable[str] = ()) -> HandConfiguration:
    """The hand configuration of one frame's truth; ``drop`` lists ``finger.joint`` keys to leave out
    (of both the joint centres and the markers), as a degraded reconstruction would."""
    dropped = set(drop)
    base = None
    if truth.base2ref is not None:
        b = np.asarray(truth.base2ref)
        base = BaseFrame(origin=b[:3, 3], x_axis=b[:3, 0], y_axis=b[:3, 1], z_axis=b[:3, 2])
    joints = [
        LabelledPoint(key.split(".")[0], key.split(".")[1], np.asarray(position))
        for key, position in truth.joint_centres.items()
        if key not in dropped
    ]
    markers = [
        LabelledPoint(m.finger, m.joint, np.asarray(m.centre))
        for m in truth.markers
        if m.key not in dropped and m.finger != "rod"
    ]
    return HandConfiguration(
        model_complete=not dropped,
        frame=truth.index,
        timestamp=truth.timestamp,
        base_frame=base,
        markers=markers,
        joint_centres=joints,
    )


def write_truth_outputs(
    session: Session, *, frames: Iterable[int] | None = None, drop: dict[int, Iterable[str]] | None = None
) -> list[int]:
    """Write outputs for ``frames`` (all by default) of the synthetic ``session``; return them."""
    truth = read_ground_truth(session.path / FILE_NAME)
    wanted = set(frames) if frames is not None else None
    written = []
    for frame in truth.frames:
        if wanted is not None and frame.index not in wanted:
            continue
        session.write_output(configuration_from_truth(frame, drop=(drop or {}).get(frame.index, ())))
        written.append(frame.index)
    refresh_results_index(session)  # as processing writes it
    return written


SAMPLE_SESSION = Path(__file__).resolve().parents[2] / "sessions_sample" / "tip-to-tip"
UNPROCESSED_FRAME = 12
DEGRADED_FRAME = 30


def processed_sample_copy(folder: Path) -> Path:
    """The sample session copied into ``folder`` with truth outputs; frame set 12 is left
    unprocessed and frame set 30 degraded (index DIP and tip missing)."""
    path = folder / "processed"
    copy_sample(SAMPLE_SESSION, path)
    session = Session.open(path)
    frames = [i for i in session.frame_set_indices() if i != UNPROCESSED_FRAME]
    write_truth_outputs(session, frames=frames, drop={DEGRADED_FRAME: ["index.dip", "index.tip"]})
    return path
