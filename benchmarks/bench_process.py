"""Processing speed: our pipeline against the thesis-order baseline, side by side.

Run: ``.venv/bin/python benchmarks/bench_process.py [SESSION] [--repeat N] [--workers N] [--scale 2]``
(default session: the bundled ``sessions_sample/tip-to-tip``, processed into a copy;
``--scale 2`` first enlarges its images and calibration to 1280x960: every image
resized, each K scaled, as a camera of twice the resolution would see the scene).

Prints, for the same session in one run:

1. JPEG decode only with the pipeline's decoder (simplejpeg), single process and with
   the pool: the floor any pipeline that reads JPEGs stands on; and ``cv2.imdecode``
   single process, for reference.
2. The thesis-order baseline this script carries (thesis 5.2.6): full-image
   rectification of all four images of the two pairs (cv2.remap), then per rectified
   image two 3x3 medians, HSV, each colour's thresholds, closing, outer contours and
   moments; single-threaded (one OpenCV thread), as the thesis did it. It decodes with
   the pipeline's decoder, so the comparison is of the order of work alone.
3. ``handle-app process`` (the real pipeline, every stage, XML written), with the
   default worker pool: all three cameras (the default) and ``--thesis-pairs``.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from handle_app.core.imaging.decode import read_image
from handle_app.core.memory import reuse_freed_memory
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.processes import process_pool
from handle_app.core.session import ColorThresholds, Session, StereoCalibration
from handle_app.core.stereo.parameters import PairScheme, StereoParameters
from long_session import long_session

SAMPLE = Path(__file__).parents[1] / "sessions_sample" / "tip-to-tip"


def _image_paths(session: Session) -> list[list[Path]]:
    return [
        [session.image_path(c, r) for c, r in sorted(fs.frames.items()) if r is not None]
        for fs in session.frame_sets()
    ]


def _decode_files(paths: list[Path], decoder: str = "ours") -> int:
    cv2.setNumThreads(1)
    reuse_freed_memory()  # as the pipeline's workers do
    for path in paths:
        if decoder == "ours":
            read_image(path, label=path.name)
        else:
            image = cv2.imdecode(np.fromfile(path, np.uint8), cv2.IMREAD_COLOR)
            assert image is not None
    return len(paths)


def decode_rate(frame_sets: list[list[Path]], workers: int, decoder: str = "ours") -> float:
    """Frame sets per second of decoding every JPEG (``decoder``: "ours", the pipeline's
    :func:`read_image`, or "cv2", ``cv2.imdecode``)."""
    start = time.perf_counter()
    if workers <= 1:
        _decode_files([p for fs in frame_sets for p in fs], decoder)
    else:
        chunks = [[p for fs in frame_sets[i::workers] for p in fs] for i in range(workers)]
        with process_pool(workers) as pool:
            list(pool.map(_decode_files, chunks, [decoder] * workers))
    return len(frame_sets) / (time.perf_counter() - start)


def _scaled_camera_matrix(K: np.ndarray, factor: int) -> np.ndarray:
    """K of a camera with ``factor`` times the pixels (pixel centres at integers)."""
    scaled = np.array(K, dtype=np.float64)
    scaled[0, 0] *= factor
    scaled[1, 1] *= factor
    scaled[0, 2] = factor * (K[0, 2] + 0.5) - 0.5
    scaled[1, 2] = factor * (K[1, 2] + 0.5) - 0.5
    return scaled


def scaled_session(source: Path, target: Path, factor: int) -> Path:
    """A copy of ``source`` at ``factor`` times the image size: images resized, K scaled."""
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("output", ".output-*", "ground_truth.json"))
    session = Session.open(target)
    for camera in session.description.cameras:
        camera.width *= factor
        camera.height *= factor
        for record in session.frames[camera.id].frames:
            path = session.image_path(camera.id, record)
            image = cv2.imdecode(np.fromfile(path, np.uint8), cv2.IMREAD_COLOR)
            assert image is not None, path
            big = cv2.resize(image, None, fx=factor, fy=factor, interpolation=cv2.INTER_CUBIC)
            ok, jpeg = cv2.imencode(".jpg", big, [cv2.IMWRITE_JPEG_QUALITY, 90])
            assert ok
            path.write_bytes(jpeg.tobytes())
    for pair, stereo in session.calibration.stereo.items():
        session.calibration.stereo[pair] = replace(
            stereo,
            image_size=(stereo.image_size[0] * factor, stereo.image_size[1] * factor),
            K_left=_scaled_camera_matrix(stereo.K_left, factor),
            K_right=_scaled_camera_matrix(stereo.K_right, factor),
        )
    session.save()
    return target


class ThesisBaseline:
    """The thesis's order of work (5.2.6), single-threaded."""

    def __init__(self, session: Session) -> None:
        self.maps: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        for pair_id, (left, right) in {1: (1, 2), 2: (2, 3)}.items():
            stereo: StereoCalibration = session.calibration.stereo[pair_id]
            size = stereo.image_size
            R1, R2, P1, P2, _Q, _roi1, _roi2 = cv2.stereoRectify(
                stereo.K_left,
                stereo.D_left,
                stereo.K_right,
                stereo.D_right,
                size,
                stereo.R,
                stereo.T.reshape(3, 1),
            )
            self.maps[(pair_id, left)] = cv2.initUndistortRectifyMap(
                stereo.K_left, stereo.D_left, R1, P1, size, cv2.CV_32FC1
            )
            self.maps[(pair_id, right)] = cv2.initUndistortRectifyMap(
                stereo.K_right, stereo.D_right, R2, P2, size, cv2.CV_32FC1
            )
        self.thresholds: ColorThresholds = session.calibration.color_thresholds
        self.kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))

    def frame_set(self, paths: list[Path]) -> int:
        """Process one frame set (cameras 1, 2, 3); return the number of regions found."""
        # the pipeline's decoder, so the comparison is of the order of work alone
        images = [read_image(p, label=p.name) for p in paths]
        found = 0
        for (_pair, camera), (map_x, map_y) in self.maps.items():
            image = images[camera - 1]
            assert image is not None
            rectified = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR)
            smooth = cv2.medianBlur(cv2.medianBlur(rectified, 3), 3)
            hsv = cv2.cvtColor(smooth, cv2.COLOR_BGR2HSV)
            for color in self.thresholds.colors:
                mask = np.zeros(hsv.shape[:2], np.uint8)
                for hsv_range in color.ranges:
                    lower = np.array(hsv_range.lower.as_tuple(), np.float64)
                    upper = np.minimum(np.array(hsv_range.upper.as_tuple(), np.float64) - 1, 255)
                    mask |= cv2.inRange(hsv, lower, upper)
                closed = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self.kernel)
                contours, _ = cv2.findContours(closed, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
                for contour in contours:
                    moments = cv2.moments(contour)
                    found += int(moments["m00"] > 0)
        return found


def baseline_rate(session: Session, frame_sets: list[list[Path]]) -> float:
    """Frame sets per second of the thesis-order baseline, one OpenCV thread."""
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        baseline = ThesisBaseline(session)
        start = time.perf_counter()
        for paths in frame_sets:
            baseline.frame_set(paths)
        return len(frame_sets) / (time.perf_counter() - start)
    finally:
        cv2.setNumThreads(threads)


def main() -> None:
    """Measure and print the three rates."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("session", nargs="?", type=Path, default=SAMPLE)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--frames", type=int, default=600, help="frame sets (the session is cycled)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each; the best is printed")
    parser.add_argument("--scale", type=int, default=1, help="enlarge images and K by this factor first")
    args = parser.parse_args()
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"OpenCV {cv2.__version__}; load average {os.getloadavg()[0]:.2f}"
    )
    with tempfile.TemporaryDirectory(prefix="handle-bench-") as tmp:
        source = args.session
        if args.scale > 1:
            source = scaled_session(source, Path(tmp) / f"scaled-{args.session.name}", args.scale)
        session = long_session(source, Path(tmp) / args.session.name, args.frames)
        frame_sets = _image_paths(session)
        n = len(frame_sets)
        print(f"session: {args.session} ({n} frame sets, {sum(len(f) for f in frame_sets)} images)")
        decode_cv2 = max(decode_rate(frame_sets, 1, "cv2") for _ in range(args.repeat))
        decode_1 = max(decode_rate(frame_sets, 1) for _ in range(args.repeat))
        decode_n = max(decode_rate(frame_sets, args.workers) for _ in range(args.repeat))
        baseline = max(baseline_rate(session, frame_sets) for _ in range(args.repeat))
        ours = thesis_pairs = 0.0
        summary = None
        thesis_options = ProcessingOptions(
            workers=args.workers, overwrite=True, stereo=StereoParameters(scheme=PairScheme.THESIS_PAIRS)
        )
        for _ in range(args.repeat):
            thesis_summary = process_session(session, thesis_options)
            thesis_pairs = max(thesis_pairs, thesis_summary.frame_sets / thesis_summary.seconds)
            summary = process_session(session, ProcessingOptions(workers=args.workers, overwrite=True))
            ours = max(ours, summary.frame_sets / summary.seconds)
        print(f"JPEG decode only, cv2.imdecode, 1 proc: {decode_cv2:8.1f} frame sets/s")
        print(f"JPEG decode only, 1 process:            {decode_1:8.1f} frame sets/s")
        print(f"JPEG decode only, {args.workers} processes:           {decode_n:8.1f} frame sets/s")
        print(f"thesis-order baseline (1 thread):       {baseline:8.1f} frame sets/s")
        print(f"handle-app process --thesis-pairs:      {thesis_pairs:8.1f} frame sets/s")
        print(f"handle-app process ({args.workers} workers):         {ours:8.1f} frame sets/s")
        print(f"speed-up over the baseline: {ours / baseline:.1f}x (goal >= 3x and >= 100 frame sets/s)")
        if summary is not None:
            print()
            print(summary.report())
    sys.stdout.flush()


if __name__ == "__main__":
    main()
