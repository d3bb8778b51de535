"""The hand stage: labelled 3D marker points to a labelled, DH-described hand (thesis ch. 4).

Per frame set, :meth:`HandReconstructor.reconstruct`

1. identifies the wrist fixture among the wrist-kind points, of whatever shape, from
   the triangle, the hand and the last frame sets, and builds the base frame and the
   RU centre (:mod:`~handle_app.core.hand.fixture`); without it nothing else can be
   placed and the frame set is reported failed (a :class:`Problem`, no exception);
2. assigns each finger colour's points to the finger's joints
   (:mod:`~handle_app.core.hand.assignment`) with distance bands from the tracked bone
   lengths (:mod:`~handle_app.core.hand.bone_lengths`), the last frame sets' labels
   deciding between labellings that fit about equally well, a chain with one missing
   marker labelled beyond it where no other labelling competes;
3. approximates the joint centres (:mod:`~handle_app.core.hand.joint_centres`);
4. describes the hand in DH parameters (:mod:`~handle_app.core.hand.dh`): ``frame_1``
   from the middle MCP (or, with the middle finger missing, the mean direction of the
   MCPs reached, reported as a problem); a finger without markers gets an empty chain;
5. offers the bone lengths of every complete, unambiguous finger to the tracker.

The reconstructor's state is one :class:`~handle_app.core.hand.tracking.HandState`
(fixture, bone lengths, last labels, the thumb's axis): frame sets are processed in
order. ``model_complete`` is set when the base frame and all five chains are complete.
The hand is a right one, whose conventions the session format's are; a session's
processing uses :class:`~handle_app.core.hand.handed_reconstruction.HandedReconstructor`,
which gives it a left hand as its mirror image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, WRIST_MARKERS, Finger
from handle_app.core.hand.assignment import (
    AssignmentOptions,
    ChainAssignment,
    DistanceBandModel,
    assign_finger_with_limits,
    marker_offsets,
)
from handle_app.core.hand.bone_lengths import BoneLengthTracker
from handle_app.core.hand.dh import finger_chain, wrist_frame
from handle_app.core.hand.fixture import FixtureIdentifier, FixtureOptions, FixtureTrack, hand_cue
from handle_app.core.hand.joint_centres import DEFAULT_THUMB_AXIS_BASE, fingers_joint_centres
from handle_app.core.hand.tracking import HandState
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.color_thresholds import ColorThresholds
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.output import BaseFrame, DHFrame, HandConfiguration, LabelledPoint, Problem
from handle_app.core.stereo.points import MarkerPoint

STAGE = "hand"


@dataclass(frozen=True)
class ReconstructionParameters:
    """Thresholds of the hand stage.

    Attributes:
        fixture: the wrist fixture's identification thresholds.
        assignment: the finger assignment's thresholds (thesis: 5 mm distance tolerance).
        min_plane_spread: mm RMS off a line under which a finger's markers do not fit
            its flexion plane (the prior axis is used).
        thumb_prior_base: (3,) the thumb's prior flexion axis in the base frame until
            the session's own is learned.
        follow_max_gap: frame sets a finger's last labels are followed over.
        tracker_window, tracker_min_samples, tracker_max_deviation: the bone-length
            tracker's running-median window, samples before it is used, and the
            relative window around the measured lengths it may never leave.
    """

    fixture: FixtureOptions = field(default_factory=FixtureOptions)
    assignment: AssignmentOptions = field(default_factory=AssignmentOptions)
    min_plane_spread: float = 1.5
    thumb_prior_base: tuple[float, float, float] = DEFAULT_THUMB_AXIS_BASE
    follow_max_gap: int = 10
    tracker_window: int = 60
    tracker_min_samples: int = 5
    tracker_max_deviation: float = 0.15


@dataclass(frozen=True, eq=False)
class FingerResult:
    """One finger of one frame set (for evaluation and the GUI).

    Attributes:
        assignment: which candidate points were labelled, and why not more.
        points: (n, 3) the finger colour's candidate points.
        centres: (m, 3) joint centres of the labelled prefix.
        chain: its DH frames.
    """

    assignment: ChainAssignment
    points: np.ndarray
    centres: np.ndarray
    chain: list[DHFrame] = field(default_factory=list)


class HandReconstructor:
    """Reconstructs the hand of each frame set in order (module doc).

    Args:
        dims: the subject's hand (complete: every bone, joint, fingertip and markers).
        thresholds: the colours; each finger colour's ``finger``, the ``wrist`` colour.
        parameters: thresholds of the stage.
        state: the state to continue from (a new one by default).

    Raises:
        ProcessingError: incomplete hand dimensions or colours without fingers.
    """

    def __init__(
        self,
        dims: HandDimensions,
        thresholds: ColorThresholds,
        *,
        parameters: ReconstructionParameters = ReconstructionParameters(),
        state: HandState | None = None,
    ) -> None:
        gaps = dims.missing()
        if gaps:
            raise ProcessingError(
                f"hand_dimensions.xml: {gaps[0]} is missing; the hand stage needs complete dimensions"
            )
        problems = thresholds.problems_for_session()
        if problems:
            raise ProcessingError(f"color_thresholds.xml: {problems[0]}")
        self.dims = dims
        self.parameters = parameters
        self.finger_of_color: dict[str, Finger] = {
            c.name: c.finger for c in thresholds.colors if c.finger is not None
        }
        self.wrist_color = thresholds.wrist_color.name
        if state is None:
            state = HandState(
                fixture=FixtureTrack.of(dims),
                bones=BoneLengthTracker.from_dimensions(
                    dims,
                    window=parameters.tracker_window,
                    min_samples=parameters.tracker_min_samples,
                    max_relative_deviation=parameters.tracker_max_deviation,
                ),
            )
        self.state = state
        self._fixture = FixtureIdentifier(dims, options=parameters.fixture, track=state.fixture)
        self._offsets = {f: marker_offsets(f, dims) for f in FINGERS}
        self._band_models = {f: DistanceBandModel(f, dims, options=parameters.assignment) for f in FINGERS}
        self._thumb_prior_base = np.array(parameters.thumb_prior_base)
        self.last_fingers: dict[Finger, FingerResult] = {}

    @property
    def tracker(self) -> BoneLengthTracker:
        """The bone-length tracker of :attr:`state`."""
        return self.state.bones

    def thumb_prior_base(self) -> np.ndarray:
        """(3,) the thumb's prior flexion axis in the base frame: the session's learned
        mean axis once there is one, else the parameters'."""
        learned = self.state.thumb_axis.mean()
        return self._thumb_prior_base if learned is None else np.array(learned)

    # -----------------------------------------------------------------------------
    def reconstruct(
        self, points: list[MarkerPoint], *, frame: int, timestamp: float | None = None
    ) -> HandConfiguration:
        """The hand configuration of one frame set from its marker points."""
        problems: list[Problem] = []
        positions, finite = positions_of(points)
        unassigned: list[np.ndarray] = []
        wrist_rows: list[int] = []
        finger_rows: dict[Finger, list[int]] = {f: [] for f in FINGERS}
        for row, (point, ok) in enumerate(zip(points, finite, strict=True)):
            if not ok:
                continue
            if point.kind is MarkerKind.WRIST:
                if point.color == self.wrist_color:
                    wrist_rows.append(row)
                else:
                    unassigned.append(positions[row])
                continue
            finger = self.finger_of_color.get(point.color)
            if finger is None:
                unassigned.append(positions[row])
                problems.append(
                    Problem(STAGE, f"frame {frame}: a point has the unknown colour '{point.color}'")
                )
                continue
            finger_rows[finger].append(row)
        dropped = len(finite) - sum(finite)
        if dropped:
            problems.append(
                Problem(STAGE, f"frame {frame}: {dropped} point(s) without a finite 3D position were ignored")
            )
        wrist_points = [positions[row] for row in wrist_rows]
        by_finger = {f: positions.take(rows, axis=0) for f, rows in finger_rows.items()}

        fixture = self._fixture.identify(positions.take(wrist_rows, axis=0), hand_cue(by_finger), frame=frame)
        self.last_fingers = {}
        if not fixture.ok or fixture.base2ref is None:
            problems.append(Problem(STAGE, f"frame {frame}: no base frame: {fixture.reason}"))
            unassigned.extend(wrist_points)
            for finger in FINGERS:
                unassigned.extend(by_finger[finger])  # its rows
            return no_hand(frame, timestamp, unassigned, problems)

        base2ref = fixture.base2ref
        ru = fixture.ru_centre
        markers = [
            LabelledPoint(WRIST, name, fixture.markers[name].copy())
            for name in WRIST_MARKERS
            if name not in fixture.predicted
        ]
        unassigned.extend(wrist_points[i] for i in fixture.unused)
        joint_centres = [LabelledPoint(WRIST, WRIST_JOINT, ru.copy())]

        centres_of: dict[Finger, np.ndarray] = {}
        assignments: dict[Finger, ChainAssignment] = {}
        candidates_of: dict[Finger, np.ndarray] = {}
        labelled: dict[Finger, np.ndarray] = {}  # the labelled markers of each finger reached
        for finger in FINGERS:
            candidates = candidates_of[finger] = by_finger[finger]
            limits = self._band_models[finger].limits(self.tracker.lengths(finger))
            track = self.state.fingers[finger]
            assignment = assign_finger_with_limits(
                finger,
                candidates,
                ru,
                limits,
                options=self.parameters.assignment,
                previous=track.recent(frame, self.parameters.follow_max_gap),
            )
            assignments[finger] = assignment
            slots = assignment.labelled()
            if slots:
                rows = candidates.tolist()
                track.update({slot: (rows[i][0], rows[i][1], rows[i][2]) for slot, i in slots.items()}, frame)
            chosen = set(slots.values())
            unassigned.extend(candidates[i] for i in range(len(candidates)) if i not in chosen)
            if not assignment.complete:
                problems.append(
                    Problem(
                        STAGE,
                        f"frame {frame}: {finger.value}: {len(assignment.indices)} of 4 markers labelled: "
                        f"{assignment.reason}",
                    )
                )
            markers.extend(
                LabelledPoint(finger.value, name, candidates[i].copy())
                for name, i in zip(assignment.joints_after_gap, assignment.after_gap, strict=True)
            )
            if not assignment.indices:
                continue
            labelled[finger] = candidates.take(
                assignment.indices, axis=0
            )  # a new array: its rows are the markers'
            markers.extend(
                LabelledPoint(finger.value, name, position)
                for name, position in zip(assignment.joints, labelled[finger], strict=True)
            )
        results = fingers_joint_centres(
            labelled,
            self._offsets,
            ru,
            base2ref,
            min_plane_spread=self.parameters.min_plane_spread,
            thumb_prior_base=self.thumb_prior_base(),
        )
        thumb = results.get(Finger.THUMB)
        if thumb is not None and thumb.axis_from_plane:
            ax, ay, az = (base2ref[:3, :3].T @ thumb.axis).tolist()
            self.state.thumb_axis.add((ax, ay, az))
        for finger in FINGERS:
            result = results.get(finger)
            if result is None:
                centres_of[finger] = np.empty((0, 3))
                continue
            centres_of[finger] = result.centres
            own = result.centres.copy()  # the output's own copy (result.centres is the FingerResult's)
            joint_centres.extend(
                LabelledPoint(finger.value, name, centre)
                for name, centre in zip(assignments[finger].joints, own, strict=True)
            )

        wrist_chain, reference_problem = self._wrist_chain(base2ref, centres_of)
        if reference_problem:
            problems.append(Problem(STAGE, f"frame {frame}: {reference_problem}"))
        chains: dict[Finger, list[DHFrame]] = {}
        frame1 = base2ref @ wrist_chain[0].matrix() if wrist_chain else None
        for finger in FINGERS:
            centres = centres_of[finger]
            if frame1 is not None and len(centres):
                chains[finger] = finger_chain(finger, frame1, centres)
            else:
                chains[finger] = []
            self.last_fingers[finger] = FingerResult(
                assignments[finger], candidates_of[finger].copy(), centres, chains[finger]
            )
            done = assignments[finger]
            if done.complete and not done.ambiguous and not done.followed:
                self.tracker.update(finger, _bone_lengths(ru, centres))

        complete = all(assignments[f].complete for f in FINGERS) and bool(wrist_chain)
        return HandConfiguration(
            model_complete=complete,
            frame=frame,
            timestamp=timestamp,
            base_frame=BaseFrame(
                origin=base2ref[:3, 3].copy(),
                x_axis=base2ref[:3, 0].copy(),
                y_axis=base2ref[:3, 1].copy(),
                z_axis=base2ref[:3, 2].copy(),
            ),
            wrist_chain=wrist_chain,
            chains=chains,
            markers=markers,
            unassigned=unassigned,
            joint_centres=joint_centres,
            problems=problems,
        )

    def _wrist_chain(
        self, base2ref: np.ndarray, centres_of: dict[Finger, np.ndarray]
    ) -> tuple[list[DHFrame], str]:
        """``frame_1`` from the middle MCP (thesis 4.6.2), else from the mean MCP direction."""
        middle = centres_of[Finger.MIDDLE]
        if len(middle):
            return [wrist_frame(base2ref, middle[0])], ""
        ru = base2ref[:3, 3]
        mcps = [centres_of[f][0] for f in FINGERS[1:] if len(centres_of[f])]
        if not mcps:
            if len(centres_of[Finger.THUMB]):
                return [wrist_frame(base2ref, base2ref[:3, :3] @ np.array([1.0, 0.0, 0.0]) + ru)], (
                    "no MCP of index to little reached: the wrist's frame_1 has theta 0"
                )
            return [], ""
        directions = np.array([(p - ru) / np.linalg.norm(p - ru) for p in mcps])
        return [wrist_frame(base2ref, ru + directions.mean(axis=0))], (
            "the middle MCP was not reached: the wrist's frame_1 aims at the mean direction of the other MCPs"
        )


def no_hand(
    frame: int, timestamp: float | None, unassigned: list[np.ndarray], problems: list[Problem]
) -> HandConfiguration:
    """The configuration of a frame set without a hand: every point unassigned, ``problems`` why."""
    return HandConfiguration(
        model_complete=False,
        frame=frame,
        timestamp=timestamp,
        chains={f: [] for f in FINGERS},
        unassigned=unassigned,
        problems=problems,
    )


def positions_of(points: list[MarkerPoint]) -> tuple[np.ndarray, list[bool]]:
    """(N, 3) positions of the points (NaN rows where not three numbers) and whether
    each is three finite numbers; one array for all, not numpy calls per point."""
    try:
        positions = np.array([p.position for p in points], dtype=np.float64).reshape(len(points), 3)
    except (TypeError, ValueError):  # a position that is not three numbers: point by point
        positions = np.full((len(points), 3), np.nan)
        for row, point in enumerate(points):
            try:
                position = np.asarray(point.position, dtype=np.float64).reshape(-1)
            except (TypeError, ValueError):
                continue
            if position.shape == (3,):
                positions[row] = position
    finite: list[bool] = np.all(np.isfinite(positions), axis=1).tolist()
    return positions, finite


def _bone_lengths(ru: np.ndarray, centres: np.ndarray) -> list[float]:
    """The m distances along the chain RU centre, then the (m, 3) ``centres``."""
    out = []
    (px, py, pz) = ru.tolist()
    for qx, qy, qz in centres.tolist():
        dx, dy, dz = qx - px, qy - py, qz - pz
        out.append(math.sqrt(dx * dx + dy * dy + dz * dz))
        px, py, pz = qx, qy, qz
    return out


__all__ = ["FingerResult", "HandReconstructor", "ReconstructionParameters", "no_hand", "positions_of"]
