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

``--variants N`` instead renders N random rig variants (``core.synth.variants``:
cameras of 640x480, 1280x720 or 1280x960 with their own K, rig geometry, marker
sizes, hand 350-1000 mm, lighting, background), ``--variant-frames`` frame sets
each, runs the image and stereo stages on them (every fact from the session) and
reports, per variant and scheme, the share of markers seen cleanly by at least two
cameras that come out as a 3D point of their colour and kind within 5 mm
(``recall``), points near no marker of their colour (``wrong``) and the 3D error.
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from handle_app.core.imaging.blobs import Blob, CameraDetections, MarkerKind
from handle_app.core.session import HandDimensions
from handle_app.core.session.calibration_index import THESIS_MERGE_THRESHOLDS
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from handle_app.core.stereo.points import StereoResult
from handle_app.core.stereo.reconstruct import reconstruct
from handle_app.core.stereo.rig import StereoRig
from handle_app.core.synth.glove import glove_marker_positions
from handle_app.core.synth.motions import Motion, motion_frames
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.synth.skeleton import hand_skeleton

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


WRONG_MM = 5.0


def variant_report(seed: int, frames: int, folder: Path) -> list[str]:
    """Lines of one variant's stereo-stage figures under both schemes."""
    from handle_app.core.imaging.parameters import ImagingParameters  # noqa: PLC0415
    from handle_app.core.pipeline.image_stage import FrameStage, ImageTask  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415
    from handle_app.core.synth.ground_truth import read_ground_truth  # noqa: PLC0415
    from handle_app.core.synth.synthesize import SynthOptions, synthesize_session  # noqa: PLC0415
    from handle_app.core.synth.variants import random_variant  # noqa: PLC0415

    variant = random_variant(seed)
    path = folder / f"v{seed}"
    synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, frames, seed=seed, variant=variant, workers=1))
    session = Session.open(path)
    truth = {f.index: f for f in read_ground_truth(path / "ground_truth.json").frames}
    lines = [f"variant {seed}: {variant.summary()}"]
    for scheme in PairScheme:
        stage = FrameStage.create(
            session.calibration, ImagingParameters(), stereo=StereoParameters(scheme=scheme)
        )
        eligible = recalled = wrong = points = 0
        errors: list[float] = []
        for frame_set in session.frame_sets():
            images = {
                c: (str(session.image_path(c, r)), session.image_label(c, r))
                for c, r in frame_set.frames.items()
                if r is not None
            }
            result = stage.run(ImageTask(frame_set.index, images)).stereo
            markers = truth[frame_set.index].markers
            for point in result.points:
                points += 1
                near = [
                    float(np.linalg.norm(point.position - m.centre))
                    for m in markers
                    if m.color == point.color
                ]
                wrong += int(not near or min(near) > WRONG_MM)
            for marker in markers:
                if marker.clean_cameras < 2:
                    continue
                eligible += 1
                kind = MarkerKind.WRIST if marker.finger == "wrist" else MarkerKind.FINGER
                distances = [
                    float(np.linalg.norm(p.position - marker.centre))
                    for p in result.points
                    if p.color == marker.color and p.kind is kind
                ]
                if distances and min(distances) <= WRONG_MM:
                    recalled += 1
                    errors.append(min(distances))
        median = statistics.median(errors) if errors else float("nan")
        lines.append(
            f"  {scheme:13s} recall {recalled / max(1, eligible):6.1%} of {eligible}, "
            f"wrong {wrong}/{points}, 3D error median {median:.2f} mm"
        )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--variants", type=int, default=0, help="evaluate N random rig variants instead")
    parser.add_argument("--first-variant", type=int, default=1, help="seed of the first variant")
    parser.add_argument("--variant-frames", type=int, default=6, help="frame sets per variant")
    args = parser.parse_args()
    if args.variants:
        with tempfile.TemporaryDirectory(prefix="handle-variants-") as tmp:
            for seed in range(args.first_variant, args.first_variant + args.variants):
                print("\n".join(variant_report(seed, args.variant_frames, Path(tmp))), flush=True)
        return
    rig = thesis_rig()
    stereo = StereoRig.from_pairs(
        {1: rig.stereo_pair(1), 2: rig.stereo_pair(2)}, merge_thresholds=THESIS_MERGE_THRESHOLDS
    )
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
