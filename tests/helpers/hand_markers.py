"""Marker points of the synthetic glove for the hand stage's tests (no rendering)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from handle_app.core.hand.anatomy import WRIST, Finger, Handedness
from handle_app.core.hand.pose import HandPose
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove import (
    DEFAULT_FIXTURE,
    FINGER_COLORS,
    WRIST_COLOR,
    Fixture,
    glove_marker_positions,
)
from handle_app.core.synth.skeleton import HandSkeleton, hand_skeleton

MarkerName = tuple[str, str]


def glove_points(
    pose: HandPose,
    dims: HandDimensions,
    rng: np.random.Generator,
    *,
    sigma: float = 0.3,
    drop: Iterable[MarkerName] = (),
    fixture: Mapping[str, np.ndarray] | None = None,
    hand: Handedness = Handedness.RIGHT,
) -> tuple[list[MarkerPoint], list[MarkerName], HandSkeleton]:
    """The glove's markers of ``pose`` as stereo points with Gaussian noise ``sigma`` mm,
    without those named in ``drop``, shuffled; plus each point's true name and the skeleton.

    ``fixture`` (``w1 w2 w3`` -> (3,) offset from the skeleton's fixture point in the
    base frame, mm, as on a right hand) replaces the glove's wrist fixture by another one.
    A left ``hand`` is the mirror image of the right one, its fixture too."""
    skeleton = hand_skeleton(pose, dims, hand)
    dropped = set(drop)
    points: list[MarkerPoint] = []
    names: list[MarkerName] = []
    positions = glove_marker_positions(skeleton, dims, DEFAULT_FIXTURE.worn_on(hand))
    if fixture is not None:
        R = skeleton.base2ref[:3, :3]
        offsets = Fixture(dict(fixture)).worn_on(hand).offsets
        positions.update(
            {m: skeleton.fixture_point + R @ offsets[m.joint] for m in positions if m.finger == WRIST}
        )
    for marker, position in positions.items():
        name = (marker.finger, marker.joint)
        if name in dropped:
            continue
        noisy = position + rng.normal(0.0, sigma, 3)
        if marker.finger == WRIST:
            points.append(MarkerPoint(noisy, WRIST_COLOR.name, MarkerKind.WRIST, frozenset({1, 2})))
        else:
            color = FINGER_COLORS[Finger(marker.finger)].name
            points.append(MarkerPoint(noisy, color, MarkerKind.FINGER, frozenset({1, 2})))
        names.append(name)
    order = rng.permutation(len(points))
    return [points[i] for i in order], [names[i] for i in order], skeleton


def true_name(position: np.ndarray, points: list[MarkerPoint], names: list[MarkerName]) -> MarkerName | None:
    """The true name of the input point at ``position`` (None: not an input marker)."""
    for point, name in zip(points, names, strict=True):
        if np.array_equal(point.position, position):
            return name
    return None
