"""Opening a processed session in the viewer, and the CLI's check and export, on long sessions.

Goals (issue 13): a processed 3,600-frame-set session shows its first frame set in
the viewer within 2 s, a 108,000-frame-set one within 5 s. Run it under Xvfb::

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python benchmarks/bench_open.py

It makes the sessions once in ``--workdir`` (kept for the next run; a 108,000-frame
session is 324,000 hard links and 108,000 output files, about 1.1 GB): the sample
session processed, extended with :mod:`long_session` (hard-linked images, its
outputs repeated with their own frame numbers) and given the results index that
processing writes. Each measurement is a cold start of the open in a fresh process
(the interpreter and Qt started, the viewer tab shown, no session open yet):

- "first frame set": from ``SessionModel.open`` until every part of the viewer
  has painted the first frame set (images decoded, 3D view, plot marker) with the
  trajectories from the index;
- with ``--without-index`` also the same with the index deleted first: the first
  frame set as soon, the plots filling in while the files are read;
- ``handle-app check`` and ``handle-app export`` wall time (each a new process);
  ``check`` three times: the first in the session (every image's header read: the
  image headers remembered in the user's cache deleted first), again (the headers
  remembered, one ``stat`` per image), and again with the session's files evicted
  from the page cache (``posix_fadvise(DONTNEED)`` on each file: their data is read
  from disk again; inodes and folder entries the kernel may keep cached).

The OS page cache is otherwise warm (the files were just made or read): the machine
is shared, so the benchmark does not drop the whole cache. Each time comes with the CPU time it
took (the process's own; on a loaded machine the wall time is longer by the share
of the cores the process got).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from handle_app.core.session import Session

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sessions_sample" / "tip-to-tip"
WINDOW = (1500, 900)
TIMEOUT_S = 600.0
READY = ".bench-open-ready"


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def _source(workdir: Path) -> Path:
    from handle_app.core.pipeline.runner import ProcessingOptions, process_session  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415

    path = workdir / "source"
    if not (path / READY).exists():
        shutil.rmtree(path, ignore_errors=True)
        shutil.copytree(SAMPLE, path, ignore=shutil.ignore_patterns("output", ".output-*"))
        process_session(Session.open(path), ProcessingOptions(workers=1))
        (path / READY).touch()
    return path


def _long(workdir: Path, source_path: Path, frame_sets: int) -> Path:
    """A processed session of ``frame_sets`` frame sets with the index processing writes."""
    from handle_app.core.pipeline.results_index import ResultsIndex  # noqa: PLC0415
    from handle_app.core.session import Session  # noqa: PLC0415

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from long_session import long_session, replicate_outputs  # noqa: PLC0415

    path = workdir / f"long-{frame_sets}"
    if (path / READY).exists():
        if ResultsIndex.load(path / "output") is None:  # made by an older version: its index anew
            _write_long_index(Session.open(source_path), Session.open(path), frame_sets)
        return path
    shutil.rmtree(path, ignore_errors=True)
    started = time.perf_counter()
    source = Session.open(source_path)
    target = long_session(source_path, path, frame_sets)
    replicate_outputs(source, target)
    _write_long_index(source, target, frame_sets)
    (path / READY).touch()
    print(f"  made {path.name} in {time.perf_counter() - started:.0f} s", flush=True)
    return path


def _write_long_index(source: Session, target: Session, frame_sets: int) -> None:
    """The index processing writes for ``target``: the source's rows repeated as its outputs are."""
    import numpy as np  # noqa: PLC0415

    from handle_app.core.pipeline.results_index import (  # noqa: PLC0415
        ResultsIndex,
        output_stamps,
        refresh_results_index,
    )

    original = ResultsIndex.load(source.output_folder)
    if original is None:  # an index of an older version: read the source's files again
        refresh_results_index(source)
        original = ResultsIndex.load(source.output_folder)
    assert original is not None, "processing wrote no results index"
    rows = np.arange(frame_sets) % len(original)
    index = original.select(rows)
    index.frames[:] = np.arange(frame_sets)
    index.timestamps[:] = [fs.timestamp for fs in target.frame_sets()]
    stamps = output_stamps(target.output_folder)
    assert stamps.frames.tolist() == list(range(frame_sets))
    index.sizes[:], index.mtimes_ns[:] = stamps.sizes, stamps.mtimes_ns
    index.save(target.output_folder)  # a new file: a hard-linked copy's original stays as it is


def _child(path: Path) -> None:
    """Open ``path`` in a viewer tab; print the times as JSON."""
    from PySide6.QtCore import QEventLoop, QTimer  # noqa: PLC0415

    from handle_app.gui.app import application  # noqa: PLC0415
    from handle_app.gui.session_model import SessionModel  # noqa: PLC0415
    from handle_app.gui.viewer.viewer_tab import ViewerTab  # noqa: PLC0415

    app = application()
    model = SessionModel()
    tab = ViewerTab(model)
    tab.resize(*WINDOW)
    tab.show()
    for _ in range(20):
        app.processEvents()
        time.sleep(0.01)
    watchdog = QTimer()
    watchdog.start(10)

    def wait(done: object) -> float:
        while not done():  # type: ignore[operator]
            app.processEvents(QEventLoop.ProcessEventsFlag.WaitForMoreEvents)
            if time.perf_counter() - start > TIMEOUT_S:
                raise SystemExit(f"{path}: not shown within {TIMEOUT_S} s")
        return time.perf_counter() - start

    start = time.perf_counter()
    cpu_start = time.process_time()
    model.open(path)
    opened = time.perf_counter() - start
    first = wait(lambda: model.current_frame is not None and tab.shows(model.current_frame))
    first_cpu = time.process_time() - cpu_start
    processed_at_first = model.processed_count
    complete = wait(lambda: not model.loading_results)
    result = {
        "frame_sets": len(model.frames),
        "model_open_s": opened,
        "first_frame_s": first,
        "first_frame_cpu_s": first_cpu,
        "processed_at_first": processed_at_first,
        "plots_complete_s": complete,
        "processed": model.processed_count,
    }
    watchdog.stop()
    tab.close()
    tab.camera_views.loader.shutdown()
    print(json.dumps(result))


def _run_child(path: Path) -> dict[str, float]:
    output = subprocess.run(
        [sys.executable, __file__, "--child", str(path)], capture_output=True, text=True, check=True
    ).stdout
    return dict(json.loads(output.strip().splitlines()[-1]))


def _cli_seconds(*args: str) -> tuple[float, float]:
    """Wall and CPU seconds of ``handle-app ARGS``."""
    started = time.perf_counter()
    before = os.times()
    subprocess.run(
        [str(Path(sys.executable).with_name("handle-app")), *args], capture_output=True, check=False
    )
    after = os.times()
    cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
    return time.perf_counter() - started, cpu


def _forget_headers(path: Path) -> None:
    """Delete what ``check`` remembers of the images (each camera folder's cache file)."""
    from handle_app.core.session.image_census import headers_cache_file  # noqa: PLC0415

    for folder in path.glob("cam_*"):
        headers_cache_file(folder).unlink(missing_ok=True)


def _evict(path: Path) -> int:
    """Drop the data of every file under ``path`` from the page cache (each inode once)."""
    seen: set[tuple[int, int]] = set()
    for folder, _dirs, names in os.walk(path):
        for name in names:
            file = os.path.join(folder, name)
            info = os.stat(file, follow_symlinks=False)
            if (info.st_dev, info.st_ino) in seen or not os.path.isfile(file):
                continue
            seen.add((info.st_dev, info.st_ino))
            fd = os.open(file, os.O_RDONLY | os.O_NONBLOCK)
            try:
                os.posix_fadvise(fd, 0, 0, os.POSIX_FADV_DONTNEED)
            finally:
                os.close(fd)
    return len(seen)


def _report_check(path: Path) -> None:
    """``handle-app check`` first, again, and again with the files out of the page cache."""
    _forget_headers(path)
    first, first_cpu = _cli_seconds("check", str(path))
    again, again_cpu = _cli_seconds("check", str(path))
    _evict(path)
    cold, cold_cpu = _cli_seconds("check", str(path))
    print(
        f"{'':>7} handle-app check: first {first:.2f} s ({first_cpu:.2f} s CPU; every header read), "
        f"again {again:.2f} s ({again_cpu:.2f} s CPU; headers remembered), "
        f"files out of the page cache {cold:.2f} s ({cold_cpu:.2f} s CPU) [{_load()}]",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--frames", type=int, nargs="+", default=[3600, 108_000])
    parser.add_argument("--workdir", type=Path, default=Path(tempfile.gettempdir()) / "handle-app-bench-open")
    parser.add_argument("--without-index", action="store_true", help="also open with the index deleted")
    parser.add_argument("--cli-only", action="store_true", help="measure check and export only (no viewer)")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.child)
        return
    print(_load(), flush=True)
    args.workdir.mkdir(parents=True, exist_ok=True)
    source = _source(args.workdir)
    for frame_sets in args.frames:
        path = _long(args.workdir, source, frame_sets)
        if args.cli_only:
            _report_check(path)
            continue
        result = _run_child(path)
        print(
            f"{frame_sets:>7} frame sets: first frame set shown {result['first_frame_s']:.2f} s "
            f"({result['first_frame_cpu_s']:.2f} s CPU; model open {result['model_open_s']:.2f} s; "
            f"{result['processed_at_first']} processed frame sets plotted at once)",
            flush=True,
        )
        _report_check(path)
        export_csv = str(args.workdir / f"export-{frame_sets}.csv")
        export, export_cpu = _cli_seconds("export", str(path), "--output", export_csv)
        print(f"{'':>7} handle-app export {export:.2f} s ({export_cpu:.2f} s CPU)", flush=True)
        if args.without_index:
            (path / "output" / ".results-index.npz").unlink()
            result = _run_child(path)
            print(
                f"{'':>7} without the index: first frame set shown {result['first_frame_s']:.2f} s, "
                f"plots complete {result['plots_complete_s']:.1f} s (the index written back)",
                flush=True,
            )
    print(_load())


if __name__ == "__main__":
    main()
