"""How well a processed synthetic session matches its ground truth: the goals of issue 11.

Per frame set, every glove marker of the truth is one *marker view*; the metrics are
pooled over frame sets (and over sessions, :meth:`Metrics.merged`):

- **eligible**: the marker is seen cleanly (:mod:`~handle_app.core.synth.ground_truth`)
  by at least two cameras; **labelled share**: of the eligible, how many the output
  labels (any position);
- **wrong labels**: of every label written, those farther than ``WRONG_LABEL_MM`` from
  the true marker of that label;
- **labelled unseen**: labels of markers that fewer than two cameras show at all (no
  stereo pair could have seen them: the label was invented);
- **3D marker error**: distance of each correct label (within ``WRONG_LABEL_MM``)
  from its true centre, median and 95th percentile (wrong labels are counted above,
  not mixed into the accuracy);
- **joint-centre error**: every written joint centre against the truth's;
- **flexion-angle error**: ``|measured - true|`` of every finger and thumb flexion
  angle :func:`~handle_app.core.hand.angles.joint_angles` reports (MCP, PIP, DIP, IP;
  not the wrist's, whose measured value includes the subject's neutral metacarpal
  direction, see that module).

Depth bands (:data:`DEPTH_BANDS`) split the same metrics by the marker's (joint's,
for angles the wrist's) depth in camera 2's frame. :data:`GOALS` are the issue's
targets; :func:`goal_failures` lists the ones a set of metrics misses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.hand.angles import joint_angles
from handle_app.core.session import Session
from handle_app.core.synth.ground_truth import FrameTruth, GroundTruth

WRONG_LABEL_MM = 5.0
"""A label farther than this from the true marker of that name is wrong (finger
markers are at least ~15 mm apart on every hand the variants make)."""

DEPTH_BANDS: dict[str, tuple[float, float]] = {"400-700mm": (400.0, 700.0), "~1000mm": (850.0, 1150.0)}
"""Name -> (near, far) mm of camera-2 depth."""

FAR_FACTOR = 2.8
"""How much larger the 3D marker errors may be at ~1000 mm than at 400-700 mm: stereo
depth error grows with the square of the distance, (1000 / 600)^2 = 2.8."""
FAR_MODEL_FACTOR = 2.0
"""How much larger joint-centre and angle errors may be at ~1000 mm (they average
several markers, so grow more slowly than one marker's error)."""


@dataclass(frozen=True)
class Goals:
    """Limits a set of metrics should meet (None: not checked)."""

    labelled_share: float | None = 0.95
    wrong_share: float | None = 0.01
    labelled_unseen: int | None = 0
    marker_median_mm: float | None = None
    marker_p95_mm: float | None = None
    joint_median_mm: float | None = None
    flexion_median_deg: float | None = None


GOALS: dict[str, Goals] = {
    "all": Goals(),
    "400-700mm": Goals(
        labelled_share=None,
        wrong_share=None,
        labelled_unseen=None,
        marker_median_mm=0.5,
        marker_p95_mm=1.5,
        joint_median_mm=2.0,
        flexion_median_deg=2.0,
    ),
    "~1000mm": Goals(
        labelled_share=None,
        wrong_share=None,
        labelled_unseen=None,
        marker_median_mm=0.5 * FAR_FACTOR,
        marker_p95_mm=1.5 * FAR_FACTOR,
        joint_median_mm=2.0 * FAR_MODEL_FACTOR,
        flexion_median_deg=2.0 * FAR_MODEL_FACTOR,
    ),
}
"""Issue 11's goals: recall and labels over everything, accuracy per depth band."""


def _median(values: list[float]) -> float:
    return float(np.median(values)) if values else math.nan


@dataclass
class Metrics:
    """Counts and error lists of one scope (a band, a session, everything)."""

    frame_sets: int = 0
    eligible: int = 0
    eligible_labelled: int = 0
    labelled: int = 0
    wrong: int = 0
    labelled_unseen: int = 0
    marker_errors: list[float] = field(default_factory=list)
    joint_errors: list[float] = field(default_factory=list)
    flexion_errors: list[float] = field(default_factory=list)
    examples: list[str] = field(default_factory=list)

    MAX_EXAMPLES = 8

    @property
    def labelled_share(self) -> float:
        """Of the markers two cameras see cleanly, the share labelled (nan: none)."""
        return self.eligible_labelled / self.eligible if self.eligible else math.nan

    @property
    def wrong_share(self) -> float:
        """Of the labels written, the share that are wrong (0 without labels)."""
        return self.wrong / self.labelled if self.labelled else 0.0

    @property
    def marker_median(self) -> float:
        return _median(self.marker_errors)

    @property
    def marker_p95(self) -> float:
        return float(np.percentile(self.marker_errors, 95)) if self.marker_errors else math.nan

    @property
    def joint_median(self) -> float:
        return _median(self.joint_errors)

    @property
    def flexion_median(self) -> float:
        return _median(self.flexion_errors)

    def note(self, text: str) -> None:
        """Keep ``text`` as an example of a problem (the first few only)."""
        if len(self.examples) < self.MAX_EXAMPLES:
            self.examples.append(text)

    def add(self, other: Metrics) -> None:
        """Pool ``other`` into this one."""
        self.frame_sets += other.frame_sets
        self.eligible += other.eligible
        self.eligible_labelled += other.eligible_labelled
        self.labelled += other.labelled
        self.wrong += other.wrong
        self.labelled_unseen += other.labelled_unseen
        self.marker_errors += other.marker_errors
        self.joint_errors += other.joint_errors
        self.flexion_errors += other.flexion_errors
        for example in other.examples:
            self.note(example)

    @classmethod
    def merged(cls, parts: list[Metrics]) -> Metrics:
        """All of ``parts`` pooled."""
        total = cls()
        for part in parts:
            total.add(part)
        return total


@dataclass
class SessionEvaluation:
    """Metrics of one processed session: overall and per depth band.

    Attributes:
        overall: every marker view.
        bands: depth band name -> the views in that band.
        frame_sets: frame sets of the truth; processed: those with an output file.
        base_frames: outputs with a base frame.
    """

    overall: Metrics = field(default_factory=Metrics)
    bands: dict[str, Metrics] = field(default_factory=lambda: {name: Metrics() for name in DEPTH_BANDS})
    frame_sets: int = 0
    processed: int = 0
    base_frames: int = 0

    def scope(self, name: str) -> Metrics:
        """``all`` (overall) or a depth band's metrics."""
        return self.overall if name == "all" else self.bands[name]

    def add(self, other: SessionEvaluation) -> None:
        """Pool ``other`` into this one."""
        self.overall.add(other.overall)
        for name, metrics in other.bands.items():
            self.bands.setdefault(name, Metrics()).add(metrics)
        self.frame_sets += other.frame_sets
        self.processed += other.processed
        self.base_frames += other.base_frames


def _band(depth: float) -> str | None:
    for name, (near, far) in DEPTH_BANDS.items():
        if near <= depth < far:
            return name
    return None


def _scopes(evaluation: SessionEvaluation, depth: float) -> list[Metrics]:
    band = _band(depth)
    return [evaluation.overall] + ([evaluation.bands[band]] if band is not None else [])


def _flexion_labels(angles: dict[str, float]) -> list[str]:
    return [k for k in angles if k.endswith(".flexion") and not k.startswith("wrist.")]


def evaluate_frame(evaluation: SessionEvaluation, frame: FrameTruth, session: Session) -> None:
    """Add frame set ``frame.index``'s output (if any) to ``evaluation``."""
    evaluation.frame_sets += 1
    config = session.read_output(frame.index)
    markers = {m.key: m for m in frame.markers if m.finger != "rod"}
    written = {} if config is None else {f"{m.finger}.{m.name}": m.position for m in config.markers}
    if config is not None:
        evaluation.processed += 1
        evaluation.base_frames += int(config.base_frame is not None)
    for key, truth in markers.items():
        depth = float(truth.centre[2])
        scopes = _scopes(evaluation, depth)
        label = written.get(key)
        for scope in scopes:
            if truth.clean_cameras >= 2:
                scope.eligible += 1
                scope.eligible_labelled += int(label is not None)
        if label is None:
            continue
        error = float(np.linalg.norm(np.asarray(label) - truth.centre))
        shown = int(np.count_nonzero(np.asarray(truth.coverage) > 0.0))
        for scope in scopes:
            scope.labelled += 1
            if shown < 2:
                scope.labelled_unseen += 1
                scope.note(f"frame {frame.index} {key}: labelled, shown by {shown} camera(s)")
            if error > WRONG_LABEL_MM:
                scope.wrong += 1
                scope.note(f"frame {frame.index} {key}: labelled {error:.1f} mm from the true marker")
            else:
                scope.marker_errors.append(error)
    evaluation.overall.frame_sets += 1
    if config is None:
        return
    for joint in config.joint_centres:
        true_centre = frame.joint_centres.get(f"{joint.finger}.{joint.name}")
        if true_centre is None:
            continue
        error = float(np.linalg.norm(joint.position - true_centre))
        for scope in _scopes(evaluation, float(true_centre[2])):
            scope.joint_errors.append(error)
    if config.base_frame is not None and frame.wrist_position is not None:
        angles = joint_angles(config)
        for scope in _scopes(evaluation, float(frame.wrist_position[2])):
            scope.flexion_errors += [
                abs(angles[k] - frame.angles_deg[k]) for k in _flexion_labels(angles) if k in frame.angles_deg
            ]


def evaluate_session(session: Session, truth: GroundTruth) -> SessionEvaluation:
    """The metrics of every frame set of ``truth`` against ``session``'s outputs."""
    evaluation = SessionEvaluation()
    for frame in truth.frames:
        evaluate_frame(evaluation, frame, session)
    return evaluation


def goal_failures(evaluation: SessionEvaluation, goals: dict[str, Goals] | None = None) -> list[str]:
    """The goals ``evaluation`` misses, one readable line each (empty: all met).

    A band without any marker views is not checked."""
    failures = []
    for scope_name, goal in (goals or GOALS).items():
        metrics = evaluation.scope(scope_name)
        if metrics.labelled + metrics.eligible == 0:
            continue
        checks = [
            ("labelled share", metrics.labelled_share, goal.labelled_share, ">="),
            ("wrong labels", metrics.wrong_share, goal.wrong_share, "<="),
            ("labelled unseen", float(metrics.labelled_unseen), goal.labelled_unseen, "<="),
            ("3D marker median mm", metrics.marker_median, goal.marker_median_mm, "<="),
            ("3D marker p95 mm", metrics.marker_p95, goal.marker_p95_mm, "<="),
            ("joint centre median mm", metrics.joint_median, goal.joint_median_mm, "<="),
            ("flexion median deg", metrics.flexion_median, goal.flexion_median_deg, "<="),
        ]
        for name, value, limit, sense in checks:
            if limit is None:
                continue
            ok = (value >= limit) if sense == ">=" else (value <= limit)
            if not ok:  # nan (nothing measured) fails too
                failures.append(f"{scope_name}: {name} {value:.3f} (goal {sense} {limit:g})")
    return failures
