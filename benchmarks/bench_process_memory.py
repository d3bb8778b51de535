"""Memory of a long run: ``handle-app process`` on a 10,000-frame-set session.

Run: ``.venv/bin/python benchmarks/bench_process_memory.py [--frames 10000]``.
The session is the bundled sample cycled to the length asked (hard-linked images).
The process tree's resident memory (the main process plus its workers) is sampled
from /proc every 0.1 s; the peak of the sum is printed, with the time taken.
Goal: under 500 MB however long the session.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from long_session import long_session
from process_tree import process_tree

SAMPLE = Path(__file__).parents[1] / "sessions_sample" / "tip-to-tip"


def _tree_rss_kb(root: int) -> int:
    """Resident memory of ``root`` and all its descendants, kB."""
    return sum(sample.rss_kb for sample in process_tree(root).values())


def main() -> None:
    """Build the session, process it, print the peak memory."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--source", type=Path, default=SAMPLE)
    args = parser.parse_args()
    handle_app = Path(sys.executable).parent / "handle-app"
    with tempfile.TemporaryDirectory(prefix="handle-memory-") as tmp:
        session = long_session(args.source, Path(tmp) / "long", args.frames)
        print(f"session: {len(session.frame_set_indices())} frame sets ({args.source.name} cycled)")
        start = time.perf_counter()
        process = subprocess.Popen(
            [str(handle_app), "process", str(session.path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT
        )
        peak = 0
        while process.poll() is None:
            peak = max(peak, _tree_rss_kb(process.pid))
            time.sleep(0.1)
        seconds = time.perf_counter() - start
        output = process.stdout.read().decode() if process.stdout else ""
        print(output.strip().splitlines()[1] if output.strip() else "(no output)")
        print(f"exit code {process.returncode}, {seconds:.1f} s, {args.frames / seconds:.1f} frame sets/s")
        print(f"peak resident memory of the process tree: {peak / 1024:.1f} MB (goal < 500 MB)")


if __name__ == "__main__":
    main()
