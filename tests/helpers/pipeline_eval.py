"""Compare a processed synthetic session with its ground truth (for the tests)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from handle_app.core.hand.angles import joint_angles
from handle_app.core.hand.kinematics import joint_centres_from_dh
from handle_app.core.session import Session
from handle_app.core.synth.ground_truth import GroundTruth

WRONG_LABEL_MM = 5.0


@dataclass
class Evaluation:
    """Errors of a processed session against its truth."""

    marker_errors: list[float] = field(default_factory=list)
    joint_errors: list[float] = field(default_factory=list)
    angle_errors: dict[str, list[float]] = field(default_factory=dict)
    fk_errors: list[float] = field(default_factory=list)
    wrong_labels: list[str] = field(default_factory=list)
    invisible_labelled: list[str] = field(default_factory=list)
    complete_frames: int = 0
    processed: int = 0
    observable_frames: int = 0
    observable_complete: int = 0

    def angle_median(self, joint_kind: str) -> float:
        """Median absolute error of e.g. ``pip.flexion`` over every finger, degrees."""
        return float(np.median(self.angle_errors[joint_kind]))


def _seen_by_a_pair(coverage: np.ndarray, minimum: float = 0.9) -> bool:
    """The marker is well seen by both cameras of pair 1 (1, 2) or pair 2 (2, 3)."""
    return bool(coverage[1] >= minimum and (coverage[0] >= minimum or coverage[2] >= minimum))


def evaluate(session: Session, truth: GroundTruth) -> Evaluation:
    """Per-marker, per-joint and per-angle errors of every processed frame set."""
    result = Evaluation()
    for frame in truth.frames:
        config = session.read_output(frame.index)
        if config is None:
            continue
        result.processed += 1
        result.complete_frames += int(config.model_complete)
        if all(_seen_by_a_pair(m.coverage) for m in frame.markers):
            result.observable_frames += 1
            result.observable_complete += int(config.model_complete)
        for marker in config.markers:
            key = f"{marker.finger}.{marker.name}"
            true = frame.marker(key)
            error = float(np.linalg.norm(marker.position - true.centre))
            result.marker_errors.append(error)
            if error > WRONG_LABEL_MM:
                result.wrong_labels.append(f"frame {frame.index} {key}: {error:.1f} mm off")
            if not true.visible.any():
                result.invisible_labelled.append(f"frame {frame.index} {key}")
        for joint in config.joint_centres:
            true_centre = frame.joint_centres[f"{joint.finger}.{joint.name}"]
            result.joint_errors.append(float(np.linalg.norm(joint.position - true_centre)))
        if config.base_frame is not None:
            for label, value in joint_angles(config).items():
                if label in frame.angles_deg:
                    kind = label.split(".", 1)[1]
                    result.angle_errors.setdefault(kind, []).append(abs(value - frame.angles_deg[label]))
            rebuilt = joint_centres_from_dh(config.base_frame, config.wrist_chain, config.chains)
            written = {(j.finger, j.name): j.position for j in config.joint_centres}
            for (finger, name), position in rebuilt.items():
                named = (str(getattr(finger, "value", finger)), name)
                if named in written:
                    result.fk_errors.append(float(np.linalg.norm(position - written[named])))
    return result
