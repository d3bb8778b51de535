"""How fast the hand stage runs: milliseconds per frame set, 23 marker points.

Takes the glove's 23 markers of a synthetic motion (20 finger markers in five colours,
three wrist markers) as stereo points with 0.3 mm noise, in shuffled order, and times
:meth:`handle_app.core.hand.reconstruction.HandReconstructor.reconstruct` (wrist
fixture, marker assignment, joint centres, DH chains, bone-length tracking) frame set
after frame set, as the pipeline runs it. Thesis table 6.2 for comparison: hand model
reconstruction 0.2 ms per frame set (C++, without the labelling's checks).

The wrist fixture is learned from the frame sets (no ``<fixture>``, as a session without
a measurement) unless ``--measured-fixture`` gives the hand stage the glove's triangle.

    .venv/bin/python benchmarks/bench_hand.py --frames 300 --motion tip-to-tip
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np

from handle_app.core.hand.anatomy import WRIST
from handle_app.core.hand.reconstruction import HandReconstructor
from handle_app.core.imaging.blobs import MarkerKind
from handle_app.core.session import HandDimensions
from handle_app.core.session.hand_dimensions import MeasuredFixture
from handle_app.core.stereo.points import MarkerPoint
from handle_app.core.synth.glove import (
    FINGER_COLORS,
    FIXTURE_OFFSETS_BASE,
    WRIST_COLOR,
    glove_marker_positions,
)
from handle_app.core.synth.glove_thresholds import glove_color_thresholds
from handle_app.core.synth.motions import HAND_MOTIONS, Motion, motion_frames
from handle_app.core.synth.skeleton import hand_skeleton


def point_sets(motion: Motion, n: int, *, sigma: float = 0.3, seed: int = 0) -> list[list[MarkerPoint]]:
    """Per frame set, the glove's markers of ``motion`` as noisy, shuffled stereo points."""
    dims = HandDimensions.thesis()
    rng = np.random.default_rng(seed)
    colors = {finger.value: color.name for finger, color in FINGER_COLORS.items()}
    sets = []
    for frame in motion_frames(motion, n, seed=seed):
        if frame.pose is None:
            continue
        skeleton = hand_skeleton(frame.pose, dims)
        points = []
        for marker, position in glove_marker_positions(skeleton, dims).items():
            noisy = position + rng.normal(0.0, sigma, 3)
            if marker.finger == WRIST:
                points.append(MarkerPoint(noisy, WRIST_COLOR.name, MarkerKind.WRIST, frozenset({1, 2})))
            else:
                points.append(MarkerPoint(noisy, colors[marker.finger], MarkerKind.FINGER, frozenset({1, 2})))
        sets.append([points[i] for i in rng.permutation(len(points))])
    return sets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--motion", type=Motion, default=Motion.TIP_TO_TIP, choices=sorted(HAND_MOTIONS))
    parser.add_argument(
        "--measured-fixture",
        action="store_true",
        help="give the hand stage the glove's triangle as <fixture>",
    )
    args = parser.parse_args()
    sets = point_sets(args.motion, args.frames)
    dims = HandDimensions.thesis()
    if args.measured_fixture:
        measured = {k: (float(v[0]), float(v[1]), float(v[2])) for k, v in FIXTURE_OFFSETS_BASE.items()}
        dims = dataclasses.replace(dims, fixture=MeasuredFixture(markers=measured))
    thresholds = glove_color_thresholds()
    start = time.perf_counter()
    reconstructor = HandReconstructor(dims, thresholds)
    setup_ms = (time.perf_counter() - start) * 1000.0
    times, complete = [], 0
    for index, points in enumerate(sets):
        start = time.perf_counter()
        config = reconstructor.reconstruct(points, frame=index)
        times.append((time.perf_counter() - start) * 1000.0)
        complete += config.model_complete
    fixture = "measured" if args.measured_fixture else "learned"
    print(
        f"hand stage: {len(sets)} frame sets of {args.motion.value}, 23 points each, {complete} complete, "
        f"fixture {fixture}"
    )
    print(
        f"  {statistics.mean(times):.2f} ms per frame set (median {statistics.median(times):.2f}, "
        f"std {statistics.pstdev(times):.2f}, max {max(times):.2f}); set-up {setup_ms:.1f} ms per session"
    )


if __name__ == "__main__":
    main()
