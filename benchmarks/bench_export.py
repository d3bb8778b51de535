"""Export of a 10,000-frame-set session in every format: time and peak memory.

Run: ``.venv/bin/python benchmarks/bench_export.py [--frames 10000] [--formats c3d,trc,...]``.
The session is the bundled sample, processed once, cycled to the length asked
(``long_session.py``: hard-linked images; the output files hard-linked the same way).
Each format runs as its own ``handle-app export`` process (with ``--fill-gaps 10``);
its wall time, the CPU time and the peak resident memory of its process tree (the
export and its reading workers, sampled from /proc every 0.1 s) are printed with the
machine's load: on a loaded machine the CPU time says what an idle one would take
(about CPU / 2 for the reading, which two workers share, plus the rest).
Goal: under 10 s and under 500 MB for every format. The long session has the results
index processing writes (``--no-index``: without, every file read whole).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from handle_app.core.pipeline.results_index import ResultsIndex
from handle_app.core.pipeline.runner import ProcessingOptions, process_session
from handle_app.core.session import Session
from handle_app.core.session.output import output_file_name
from long_session import long_session
from process_tree import process_tree

SAMPLE = Path(__file__).parents[1] / "sessions_sample" / "tip-to-tip"
FORMATS = ("c3d", "trc", "bvh", "shadow", "csv")
GOAL_SECONDS = 10.0
GOAL_MB = 500.0


def long_processed_session(folder: Path, frame_sets: int, *, index: bool = True) -> Session:
    """The sample processed, then cycled to ``frame_sets`` with its outputs hard-linked.

    With ``index``, the long session gets the results index processing would have written:
    the sample's rows cycled (a hard link has its source's size and modification time).
    """
    source = folder / "sample"
    session = long_session(SAMPLE, source, len(Session.open(SAMPLE).frame_set_indices()))
    process_session(session, ProcessingOptions(workers=1))
    outputs = sorted(session.output_folder.glob("*.xml"))
    long = long_session(source, folder / "long", frame_sets)
    long.output_folder.mkdir()
    for frame in range(frame_sets):
        os.link(outputs[frame % len(outputs)], long.output_folder / output_file_name(frame))
    if index:
        sample_index = ResultsIndex.load(session.output_folder)
        assert sample_index is not None, "processing wrote no results index"
        cycled = sample_index.select(np.arange(frame_sets) % len(sample_index))
        cycled.frames[:] = np.arange(frame_sets)
        cycled.save(long.output_folder)
    return long


def run_export(session: Path, fmt: str, target: Path) -> tuple[float, float, float, int]:
    """(seconds, CPU seconds and peak MB of the process tree, exit code) of one export process."""
    command = [str(Path(sys.executable).parent / "handle-app"), "export", str(session), "--format", fmt]
    command += ["--fill-gaps", "10", "--output", str(target)]
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    peak_kb = 0
    cpu: dict[int, float] = {}  # pid -> CPU seconds, the last seen of each process
    while process.poll() is None:
        tree = process_tree(process.pid)
        peak_kb = max(peak_kb, sum(sample.rss_kb for sample in tree.values()))
        cpu.update({pid: sample.cpu_s for pid, sample in tree.items()})
        time.sleep(0.1)
    seconds = time.perf_counter() - start
    return seconds, sum(cpu.values()), peak_kb / 1024.0, process.returncode


def main() -> None:
    """Build the session, export it in each format, print the figures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--formats", default=",".join(FORMATS))
    parser.add_argument(
        "--no-index", action="store_true", help="no results index: every output file is read whole"
    )
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f} (1 min)")
    with tempfile.TemporaryDirectory(prefix="handle-export-") as tmp:
        session = long_processed_session(Path(tmp), args.frames, index=not args.no_index)
        with_index = "without" if args.no_index else "with"
        print(f"session: {args.frames} frame sets ({SAMPLE.name} cycled), {with_index} its results index")
        for fmt in args.formats.split(","):
            folder = Path(tmp) / fmt  # one folder each: shadow writes a .csv, as csv does
            folder.mkdir()
            seconds, cpu, megabytes, code = run_export(session.path, fmt, folder / f"export.{fmt}")
            verdict = "ok" if seconds < GOAL_SECONDS and megabytes < GOAL_MB and code in (0, 1) else "MISSED"
            print(
                f"{fmt:7s} {seconds:6.2f} s wall  {cpu:6.2f} s CPU  {megabytes:6.1f} MB peak  "
                f"exit {code}  {verdict}  (load {os.getloadavg()[0]:.1f})"
            )
        print(f"load after: {os.getloadavg()[0]:.2f}; goal: < {GOAL_SECONDS:g} s and < {GOAL_MB:g} MB each")


if __name__ == "__main__":
    main()
