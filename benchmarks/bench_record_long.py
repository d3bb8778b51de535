"""A long recording (30 minutes by default): three synthetic cameras at 60 fps, disk included.

Run: ``nice .venv/bin/python benchmarks/bench_record_long.py [--minutes 30] [--loop-frames 8]``.
Every minute it prints the writer's cost over the last minute (wall seconds the writer
thread spent writing images, growing the frame lists, fsyncing and rewriting
recording.xml, per second recorded, and the writer thread's CPU time per second),
the frames written, dropped and discarded so far, and the load average; the lines at
1, 10 and 30 minutes are the ones the goal looks at: the cost must stay flat (a frame
list rewritten whole would grow with the recording) and nothing may be discarded.
The session is deleted at the end unless ``--output`` is given.
"""

from __future__ import annotations

import argparse
import os
import platform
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

MARKS = (1, 10, 30)


def main() -> None:
    """Record ``--minutes`` and print the writer's cost minute by minute."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--loop-frames", type=int, default=8, help="rendered loop (0: solid frames)")
    parser.add_argument("--output", type=Path, default=None, help="keep the session in this new folder")
    args = parser.parse_args()
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}",
        flush=True,
    )
    loop = (
        prerender_loop("tip-to-tip", args.loop_frames, cache_dir=default_cache_dir(), workers=1)
        if args.loop_frames
        else SyntheticLoop.solid(4)
    )
    calibration = synthetic_calibration(thesis_rig())
    with tempfile.TemporaryDirectory() as tmp:
        path = args.output or Path(tmp) / "long_session"
        with Recorder(synthetic_cameras(loop), options=RecorderOptions()) as recorder:
            recorder.start_session(path, calibration)
            started = time.monotonic()
            last = (0.0, 0.0, 0.0)  # seconds, writer busy, writer cpu
            minute = 1
            print("minute  busy ms/s  cpu ms/s  written  dropped  discarded  load", flush=True)
            while time.monotonic() - started < args.minutes * 60 and recorder.fault is None:
                time.sleep(min(1.0, max(started + minute * 60 - time.monotonic(), 0.0)) or 0.01)
                if time.monotonic() - started < minute * 60:
                    continue
                stats = recorder.stats()
                span = stats.seconds - last[0]
                busy = (stats.writer_busy_seconds - last[1]) / span * 1e3
                cpu = (stats.writer_cpu_seconds - last[2]) / span * 1e3
                written = sum(c.written for c in stats.cameras.values())
                mark = "  <-" if minute in MARKS else ""
                print(
                    f"{minute:6d}  {busy:9.1f}  {cpu:8.1f}  {written:7d}  {stats.dropped:7d}  "
                    f"{stats.discarded:9d}  {os.getloadavg()[0]:4.2f}{mark}",
                    flush=True,
                )
                last = (stats.seconds, stats.writer_busy_seconds, stats.writer_cpu_seconds)
                minute += 1
            report = recorder.stop_session()
        session = Session.open(path)
        listed = sum(len(f.frames) for f in session.frames.values())
    dropped = sum(c.dropped for c in report.cameras.values())
    discarded = sum(c.discarded for c in report.cameras.values())
    print(
        f"recorded {report.seconds / 60:.1f} min: {report.frame_sets} frame sets, {report.complete} "
        f"complete, {listed} frames listed, dropped {dropped}, discarded {discarded}, faults "
        f"{len(report.faults)}, fault {report.fault}"
    )
    sys.exit(0 if report.ok else 1)


if __name__ == "__main__":
    main()
