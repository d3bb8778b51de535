"""Batch processing speed: many sample-sized sessions against one long session.

Run: ``.venv/bin/python benchmarks/bench_batch.py [--sessions 20] [--workers 2] [--repeat 2]``

Makes, in a temporary folder, ``--sessions`` copies of the bundled samples (60 frame
sets each, alternating tip-to-tip and finger-flex) and one long session with as many
frame sets as all of them together (images hard-linked). Then prints, best of
``--repeat`` runs each (every run on fresh copies, start-up included):

1. ``process`` on the long session (``process_session``, the default pool): the rate
   the goal compares with;
2. ``batch`` over the short sessions with the local pool of plain processes (the
   default engine), and with a local Dask cluster, as a share of (1);
3. the Dask cluster with 1 and with 2 worker processes (scaling on this machine);
4. the per-chunk costs a cluster estimate needs: a chunk's compute time on one
   worker, its task's and its result's pickled sizes, and the hand stage's and
   output's cost per frame set; from them, the rate 8 machines of this kind would
   reach and what would bound it.
"""

from __future__ import annotations

import argparse
import os
import pickle
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from handle_app.core.batch.batch import BatchEngine, BatchOptions, run_batch
from handle_app.core.batch.chunk_worker import ChunkTask, run_chunk
from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.runner import ProcessingOptions, chunked, image_tasks, process_session
from handle_app.core.pipeline.timing import Stage
from handle_app.core.session import Session
from handle_app.core.stereo.parameters import StereoParameters
from long_session import long_session

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = [ROOT / "sessions_sample" / "tip-to-tip", ROOT / "sessions_sample" / "finger-flex"]


def make_lab(folder: Path, count: int) -> Path:
    """``count`` sample sessions (no results) below ``folder/lab``."""
    lab = folder / "lab"
    for i in range(count):
        shutil.copytree(
            SAMPLES[i % 2], lab / f"s{i:03d}", ignore=shutil.ignore_patterns("output", ".output-*", ".lock*")
        )
    return lab


def time_process(folder: Path, frame_sets: int, workers: int | None) -> float:
    """Frame sets per second of one ``process`` run on a fresh long session."""
    target = folder / f"long-{time.monotonic_ns()}"
    session = long_session(SAMPLES[0], target, frame_sets)
    started = time.perf_counter()
    summary = process_session(session, ProcessingOptions(workers=workers))
    seconds = time.perf_counter() - started
    shutil.rmtree(target)
    return summary.frame_sets / seconds


def time_batch(folder: Path, sessions: int, options: BatchOptions) -> tuple[float, int]:
    """Frame sets per second of one batch on fresh copies; and the frame sets processed."""
    work = folder / f"batch-{time.monotonic_ns()}"
    lab = make_lab(work, sessions)
    started = time.perf_counter()
    report = run_batch([lab], options)
    seconds = time.perf_counter() - started
    shutil.rmtree(work)
    if report.finished_with_problems and not all(
        r.status.value in ("complete", "degraded") for r in report.rows
    ):
        raise SystemExit(f"batch failed:\n{report.table()}")
    return report.processed_frame_sets / seconds, report.processed_frame_sets


def chunk_costs(folder: Path) -> dict[str, float]:
    """Per-chunk compute time and sizes, and the hand stage's and output's cost per frame set."""
    target = folder / "costs"
    shutil.copytree(SAMPLES[0], target, ignore=shutil.ignore_patterns("output", ".output-*"))
    session = Session.open(target)
    chunks = list(chunked(image_tasks(session, session.frame_sets())))
    tasks = [ChunkTask(str(target), ImagingParameters(), StereoParameters(), c) for c in chunks]
    run_chunk(tasks[0])  # set the stage up
    started = time.perf_counter()
    results = [run_chunk(t) for t in tasks]
    compute = (time.perf_counter() - started) / len(tasks)
    summary = process_session(session, ProcessingOptions(workers=1))
    hand = summary.timing.stages[Stage.HAND].mean / 1000.0  # the stats hold milliseconds
    output = summary.timing.stages[Stage.OUTPUT].mean / 1000.0
    return {
        "frame sets per chunk": len(chunks[0]),
        "chunk compute s": compute,
        "task bytes": sum(len(pickle.dumps(t)) for t in tasks) / len(tasks),
        "result bytes": sum(len(pickle.dumps(r)) for r in results) / len(results),
        "hand s per frame set": hand,
        "output s per frame set": output,
        "output bytes per frame set": sum(p.stat().st_size for p in (target / "output").iterdir())
        / summary.frame_sets,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory(prefix="handle-app-bench-batch-") as tmp:
        folder = Path(tmp)
        frame_sets = 60 * args.sessions
        single = max(time_process(folder, frame_sets, args.workers) for _ in range(args.repeat))
        print(f"process, one long session of {frame_sets} frame sets: {single:.1f} frame sets/s")
        rows = []
        for engine in (BatchEngine.PROCESSES, BatchEngine.DASK):
            options = BatchOptions(processing=ProcessingOptions(workers=args.workers), engine=engine)
            rate = max(time_batch(folder, args.sessions, options)[0] for _ in range(args.repeat))
            rows.append((engine.value, args.workers, rate))
            print(
                f"batch ({engine.value}, {args.workers} workers), {args.sessions} sessions x 60: "
                f"{rate:.1f} frame sets/s = {100 * rate / single:.0f} % of process"
            )
        for workers in (1, 2):
            options = BatchOptions(processing=ProcessingOptions(workers=workers), engine=BatchEngine.DASK)
            rate = max(time_batch(folder, args.sessions, options)[0] for _ in range(args.repeat))
            plural = "es" if workers > 1 else ""
            print(f"batch (dask), {workers} worker process{plural}: {rate:.1f} frame sets/s")
        costs = chunk_costs(folder)
        print("per chunk and per frame set:")
        for name, value in costs.items():
            print(f"  {name}: {value:.6g}")
        per_frame_compute = costs["chunk compute s"] / costs["frame sets per chunk"]
        cores = 8 * 2
        image_bound = cores / per_frame_compute
        result_kb = costs["result bytes"] / costs["frame sets per chunk"] / 1e3
        hand_bound = cores / max(costs["hand s per frame set"] + costs["output s per frame set"], 1e-9)
        print(
            f"estimate for 8 machines of 2 cores: image stages {image_bound:.0f} frame sets/s if every "
            f"core ran chunks; hand stages and output spread over sessions {hand_bound:.0f} frame sets/s; "
            f"results cross the network at {result_kb:.1f} KB per frame set"
        )
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
