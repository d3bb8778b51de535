"""How fast the image stage runs, and how accurate its centroids are, per camera image.

Synthesises a tip-to-tip session (``--frames`` frame sets, noise 2, JPEG 90) or uses
``--session`` (a synthetic session with ground_truth.json), then, in this one process
with one OpenCV thread, times per image: JPEG decode alone, and decode + detect_markers
for each centroid method (plus the full-image path for comparison). Accuracy: the
median and 95th percentile distance of blobs from the projected marker centres, for
markers at least 95 % visible.

    .venv/bin/python benchmarks/bench_imaging.py --frames 30
"""

from __future__ import annotations

import argparse
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from handle_app.core.imaging.decode import decode_jpeg
from handle_app.core.imaging.parameters import CentroidMethod, ImagingParameters
from handle_app.core.imaging.segmentation import detect_markers, init_worker_process
from handle_app.core.session import Session
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session


def _accuracy(session_path: Path, images: dict[tuple[int, int], bytes], parameters: ImagingParameters) -> str:
    thresholds = Session.open(session_path).calibration.color_thresholds
    truth = read_ground_truth(session_path / "ground_truth.json")
    errors = []
    for frame in truth.frames:
        for camera in (1, 2, 3):
            det = detect_markers(
                decode_jpeg(images[frame.index, camera], label="x"),
                thresholds,
                camera=camera,
                parameters=parameters,
            )
            for marker in frame.markers:
                if marker.color is None or marker.coverage[camera - 1] < 0.95:
                    continue
                pixel = marker.pixel[camera - 1]
                near = [np.linalg.norm(b.centroid - pixel) for b in det.blobs[marker.color]]
                near = [d for d in near if d < 1.5]
                if len(near) == 1:
                    errors.append(near[0])
    e = np.array(errors)
    return f"median {np.median(e):.3f} px, p95 {np.percentile(e, 95):.3f} px over {len(e)} markers"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=30)
    parser.add_argument("--session", type=Path, help="an existing synthetic session")
    parser.add_argument("--repeat", type=int, default=3, help="passes over the images (best is kept)")
    args = parser.parse_args()
    init_worker_process()
    with tempfile.TemporaryDirectory() as tmp:
        path = args.session
        if path is None:
            path = Path(tmp) / "session"
            print(f"synthesising {args.frames} frame sets of tip-to-tip ...")
            synthesize_session(path, SynthOptions(Motion.TIP_TO_TIP, args.frames, seed=1, workers=2))
        session = Session.open(path)
        thresholds = session.calibration.color_thresholds
        images = {
            (record.index, camera): session.image_path(camera, record).read_bytes()
            for camera, frames in session.frames.items()
            for record in frames.frames
        }
        data = list(images.values())
        print(
            f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"load {os.getloadavg()[0]:.2f}; {len(data)} images 640 x 480, one OpenCV thread"
        )

        def per_image(work: object) -> float:
            best = float("inf")
            for _ in range(args.repeat):
                start = time.perf_counter()
                for item in data:
                    work(item)  # type: ignore[operator]
                best = min(best, (time.perf_counter() - start) / len(data))
            return best * 1e3

        decode_ms = per_image(lambda item: decode_jpeg(item, label="x"))
        print(f"decode only:                       {decode_ms:6.2f} ms/image")
        for method in CentroidMethod:
            parameters = ImagingParameters(centroid=method)
            ms = per_image(
                lambda item, p=parameters: detect_markers(
                    decode_jpeg(item, label="x"), thresholds, camera=2, parameters=p
                )
            )
            default = " (default)" if method is ImagingParameters().centroid else ""
            print(
                f"decode + detect, {method.value + default:26s} {ms:6.2f} ms/image "
                f"({1e3 / ms:5.0f} images/s on one core); {_accuracy(path, images, parameters)}"
            )
        ms = per_image(
            lambda item: detect_markers(
                decode_jpeg(item, label="x"), thresholds, camera=2, regions_of_interest_only=False
            )
        )
        print(f"decode + detect, full image (no ROI): {ms:6.2f} ms/image")


if __name__ == "__main__":
    main()
