"""Recording: three synthetic cameras at 60 fps into a session, JPEG encoding and disk included.

Run: ``.venv/bin/python benchmarks/bench_record.py [--seconds 60] [--loop-frames 8]``. Prints
frames captured, written, dropped and discarded per camera, the median frame interval,
the queues' high-water marks and the CPU used (``os.times``: user + system of this
process over wall time, in cores).
"""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

from handle_app.core.capture.recorder import Recorder, RecorderOptions
from handle_app.core.capture.synthetic import (
    SyntheticLoop,
    default_cache_dir,
    prerender_loop,
    synthetic_cameras,
)
from handle_app.core.session import Session
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.synth.synthesize import synthetic_calibration


def main() -> None:
    """Record ``--seconds`` and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--loop-frames", type=int, default=8, help="rendered loop (0: solid frames)")
    parser.add_argument("--encoders", type=int, default=2)
    parser.add_argument("--output", type=Path, default=None, help="where to record (a temporary folder)")
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}"
    )
    loop = (
        prerender_loop(
            "tip-to-tip", args.loop_frames, cache_dir=default_cache_dir(), workers=os.cpu_count() or 1
        )
        if args.loop_frames
        else SyntheticLoop.solid(4)
    )
    calibration = synthetic_calibration(thesis_rig())
    with tempfile.TemporaryDirectory() as tmp:
        path = (args.output or Path(tmp)) / "bench_session"
        recorder = Recorder(synthetic_cameras(loop), options=RecorderOptions(encoders=args.encoders))
        with recorder:
            recorder.start_session(path, calibration)
            cpu0, wall0 = os.times(), time.monotonic()
            high = (0, 0)
            while time.monotonic() - wall0 < args.seconds and recorder.fault is None:
                recorder.wait(1.0)
                stats = recorder.stats()
                high = (
                    max(high[0], stats.encode_queue.high_water),
                    max(high[1], stats.write_queue.high_water),
                )
            cpu1, wall1 = os.times(), time.monotonic()
            writer = recorder.stats()
            report = recorder.stop_session()
        cores = (cpu1.user + cpu1.system - cpu0.user - cpu0.system) / (wall1 - wall0)
        session = Session.open(path)
        print(
            f"recorded {report.seconds:.1f} s: {report.frame_sets} frame sets, {report.complete} complete, "
            f"fault: {report.fault}"
        )
        for camera_id, cam in sorted(report.cameras.items()):
            stamps = [f.timestamp for f in session.frames[camera_id].frames]
            median = statistics.median(b - a for a, b in itertools.pairwise(stamps)) * 1e3
            print(
                f"camera {camera_id}: captured {cam.frames}, written {cam.written}, dropped {cam.dropped}, "
                f"discarded {cam.discarded}, median interval {median:.2f} ms, {cam.measured_fps:.2f} fps, "
                f"max deviation {cam.max_deviation_ms:.2f} ms"
            )
        print(
            f"encode queue high-water {high[0]}/{recorder.options.encode_queue}, "
            f"write queue high-water {high[1]}/{recorder.options.write_queue}"
        )
        print(
            f"writer: {writer.writer_busy_seconds / max(writer.seconds, 1e-9) * 1e3:.1f} ms busy and "
            f"{writer.writer_cpu_seconds / max(writer.seconds, 1e-9) * 1e3:.1f} ms CPU per second recorded"
        )
        print(
            f"CPU {cores:.2f} cores (user+system over wall), max RSS "
            f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB"
        )
    sys.exit(0 if report.ok else 1)


if __name__ == "__main__":
    main()
