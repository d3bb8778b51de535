"""Session I/O: how fast a long session's data.xml files are written and read back.

Run: ``.venv/bin/python benchmarks/bench_session_io.py [--frames N]``. Prints frames
per second for writing and reading the three data.xml files and opening the session.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))

from handle_app.core.session import FrameRecord, Session, frame_file_name
from helpers.sessions import thesis_calibration


def main() -> None:
    """Write and read a session of ``--frames`` frame sets and print the rates."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=10_000)
    args = parser.parse_args()
    machine = platform.processor() or platform.machine()
    print(f"machine: {machine}, {os.cpu_count()} cores, Python {platform.python_version()}")
    with tempfile.TemporaryDirectory() as tmp:
        session = Session.create(Path(tmp) / "s", thesis_calibration())
        for camera_id, frames in session.frames.items():
            frames.frames = [
                FrameRecord(i, frame_file_name(i), 1765620000.0 + i / 60.0, i) for i in range(args.frames)
            ]
            del camera_id
        start = time.perf_counter()
        session.save()
        written = time.perf_counter() - start
        start = time.perf_counter()
        opened = Session.open(session.path)
        read = time.perf_counter() - start
        assert len(opened.frame_set_indices()) == args.frames
    total = 3 * args.frames
    print(f"write 3 x data.xml of {args.frames} frames: {written:.3f} s ({total / written:,.0f} frames/s)")
    print(f"open the session (all files, checks):  {read:.3f} s ({total / read:,.0f} frames/s)")


if __name__ == "__main__":
    main()
