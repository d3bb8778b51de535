"""How fast the stereo stage runs: milliseconds per frame set, 23 markers per camera.

Films the glove's 23 markers (20 finger markers in five colours, three wrist
markers) of a synthetic hand pose through the thesis rig's three cameras as blobs
with 0.1 px centroid noise and discs of the projected size (the wrist colour's blobs
undecided, as the image stage leaves them), and times
:func:`handle_app.core.stereo.reconstruct` (rectifying the centroids, matching,
Hartley-Sturm, triangulation, merging) with all three cameras and with the thesis's
two pairs, and
the cost of a result crossing the pipeline's process boundary (pickle size, dump
and load). Thesis table 6.2 for comparison: image rectification 20.9 ms, 3D
reconstruction 2.5 ms, merging 0.01 ms per frame set.

    .venv/bin/python benchmarks/bench_stereo.py --frames 500
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import time

import numpy as np

from handle_app.core.hand.skeleton import hand_skeleton
from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import HandDimensions
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.points import StereoResult
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.glove import glove_marker_positions
from handle_app.core.synth.motions import Motion, motion_frames
from handle_app.core.synth.rig import thesis_rig

COLORS = {
    "thumb": "yellow",
    "wrist": "yellow",
    "index": "blue",
    "middle": "red",
    "ring": "green",
    "little": "orange",
}


def marker_sets(n: int) -> list[list[tuple[np.ndarray, str, MarkerKind]]]:
    """Per frame set, the 23 glove markers (centre, colour, kind) of a tip-to-tip motion."""
    frames = motion_frames(Motion.TIP_TO_TIP, n)
    dims = HandDimensions.thesis()
    sets = []
    for frame in frames:
        skeleton = hand_skeleton(frame.pose, dims) if frame.pose is not None else None
        if skeleton is None:
            continue
        markers = []
        for marker_id, centre in glove_marker_positions(skeleton, dims).items():
            kind = MarkerKind.WRIST if marker_id.finger == "wrist" else MarkerKind.FINGER
            markers.append((np.asarray(centre), COLORS[marker_id.finger], kind))
        sets.append(markers)
    return sets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    args = parser.parse_args()
    rig = thesis_rig()
    stereo = StereoRig.from_pairs({1: rig.stereo_pair(1), 2: rig.stereo_pair(2)})
    rng = np.random.default_rng(0)
    dims = HandDimensions.thesis()
    radii = (dims.finger_marker_diameter / 2.0, dims.wrist_marker_diameter / 2.0)
    inputs = []
    for markers in marker_sets(args.frames):
        detections = {c: CameraDetections(c) for c in (1, 2, 3)}
        for camera in (1, 2, 3):
            centres = np.array([m[0] for m in markers])
            pixels = rig.camera(camera).project(centres)
            depths = rig.camera(camera).to_camera(centres)[:, 2]
            focal = rig.camera(camera).K[0, 0]
            for pixel, depth, (_, color, kind) in zip(pixels, depths, markers, strict=True):
                if 0 <= pixel[0] <= 639 and 0 <= pixel[1] <= 479:
                    centroid = pixel + rng.normal(0, 0.1, 2)
                    area = np.pi * (focal * radii[kind is MarkerKind.WRIST] / depth) ** 2
                    seen = MarkerKind.UNDECIDED if color == COLORS["wrist"] else kind
                    detections[camera].blobs.setdefault(color, []).append(
                        Blob(centroid, float(area), 1.0, color, seen)
                    )
        inputs.append(detections)
    for scheme in PairScheme:
        parameters = StereoParameters(scheme=scheme)
        reconstruct(inputs[0], stereo, parameters=parameters, marker_radii_mm=radii)  # warm up
        times, counts, results = [], [], []
        for detections in inputs:
            start = time.perf_counter()
            result = reconstruct(detections, stereo, parameters=parameters, marker_radii_mm=radii)
            times.append((time.perf_counter() - start) * 1000.0)
            counts.append(len(result.points))
            results.append(result)
        _report(scheme, inputs, times, counts, results)


def _report(
    scheme: PairScheme,
    inputs: list[dict[int, CameraDetections]],
    times: list[float],
    counts: list[int],
    results: list[StereoResult],
) -> None:
    """Print one scheme's times and its results' pickled size."""
    dumped, dump_us, load_us = [], [], []
    for result in results:
        start = time.perf_counter()
        data = pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL)
        middle = time.perf_counter()
        pickle.loads(data)
        dump_us.append((middle - start) * 1e6)
        load_us.append((time.perf_counter() - middle) * 1e6)
        dumped.append(len(data))
    blobs = statistics.mean(d[c].count() for d in inputs for c in (1, 2, 3))
    points = statistics.mean(counts)
    print(f"stereo stage ({scheme}): {len(inputs)} frame sets, {blobs:.1f} blobs/camera, {points:.1f} points")
    print(
        f"  {statistics.mean(times):.2f} ms per frame set (median {statistics.median(times):.2f}, "
        f"std {statistics.pstdev(times):.2f}, max {max(times):.2f}); thesis table 6.2: 23.5 ms"
    )
    print(
        f"  result pickled: {statistics.mean(dumped):.0f} bytes, dump {statistics.median(dump_us):.0f} us, "
        f"load {statistics.median(load_us):.0f} us (median)"
    )


if __name__ == "__main__":
    main()
