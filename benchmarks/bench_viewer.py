"""Viewer redraw time per frame change on a processed 60-frame session (goal: 95th percentile <= 30 ms).

Run it under Xvfb::

    xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python benchmarks/bench_viewer.py

It processes a copy of the sample session with the core pipeline (or, with
``--truth-outputs``, writes outputs from its ground truth), opens the viewer tab at
1500x900 and times frame changes on both image tabs ("cameras" and "pairs"), each
with a fresh model and viewer (cold caches):

- a frame change is the model update plus everything the user waits for: the event
  loop runs until every visible part has painted the new frame set's content, each
  checked by what its last paint showed: every image view its picture (decoded and,
  for pairs, rectified off the GUI thread), the overlay and no "loading"; the 3D view
  the new scene (rendered offscreen and read back); the three trajectory plots the
  new marker; and the window flushed to the X server;
- passes: "forward" (0 to 59, cold cache: decoding and prefetch run while the
  window paints), "again" (the cache now warm), "jumps" (random order: prefetch
  cannot help, most frames are decoded on demand).

It prints mean, median, 95th percentile and max per pass and tab, and the load;
and the CPU time per change (the GUI thread's, and the whole process's: the
workers' decoding and prefetching too), less noisy than wall-clock figures on a
busy machine. ``--profile FILE`` writes a cProfile of the GUI thread's CPU time
(``time.thread_time``) over the timed passes.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import random
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sessions_sample" / "tip-to-tip"
WINDOW = (1500, 900)
TIMEOUT_S = 5.0


def _processed_copy(folder: Path, *, truth_outputs: bool) -> Path:
    from handle_app.core.session import Session  # noqa: PLC0415

    path = folder / "tip-to-tip"
    # not what commands left in the sample (make demo processes it)
    shutil.copytree(SAMPLE, path, ignore=shutil.ignore_patterns("output", ".output-*", ".handle-app.lock"))
    session = Session.open(path)
    if truth_outputs:
        sys.path.insert(0, str(ROOT / "tests"))
        from helpers.truth_outputs import write_truth_outputs  # noqa: PLC0415

        write_truth_outputs(session)
    else:
        from handle_app.core.pipeline.runner import ProcessingOptions, process_session  # noqa: PLC0415

        process_session(session, ProcessingOptions(workers=1))
    return path


def _percentile(values: list[float], share: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(share * (len(ordered) - 1)))]


def _load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--truth-outputs", action="store_true", help="outputs from ground truth, not the pipeline"
    )
    parser.add_argument(
        "--tab", choices=["cameras", "pairs", "both"], default="both", help="image tab(s) to measure"
    )
    parser.add_argument("--profile", type=Path, help="write a cProfile of the GUI thread's CPU time here")
    args = parser.parse_args()
    profiler = cProfile.Profile(time.thread_time) if args.profile else None

    from PySide6.QtCore import QEventLoop, QTimer  # noqa: PLC0415

    from handle_app.gui.app import application  # noqa: PLC0415
    from handle_app.gui.session_model import SessionModel  # noqa: PLC0415
    from handle_app.gui.viewer.viewer_tab import ViewerTab  # noqa: PLC0415

    app = application()
    tabs = ["cameras", "pairs"] if args.tab == "both" else [args.tab]
    print(_load())
    with tempfile.TemporaryDirectory(prefix="bench-viewer-") as tmp:
        path = _processed_copy(Path(tmp), truth_outputs=args.truth_outputs)
        for tab_name in tabs:
            model = SessionModel()
            model.open(path)
            tab = ViewerTab(model)
            tab.resize(*WINDOW)
            tab.camera_views.setCurrentIndex(0 if tab_name == "cameras" else 1)
            tab.show()
            for _ in range(20):
                app.processEvents()
                time.sleep(0.01)
            watchdog = QTimer()  # wakes the waiting loop; a real event wakes it sooner
            watchdog.start(10)

            cpu: list[tuple[float, float]] = []  # (GUI thread, process) ms per change

            def change_to(
                position: int,
                tab: ViewerTab = tab,
                model: SessionModel = model,
                cpu: list[tuple[float, float]] = cpu,
            ) -> float:
                frame = model.frames[position]
                start = time.perf_counter()
                thread_start, process_start = time.thread_time(), time.process_time()
                model.set_position(position)
                while not tab.shows(frame):
                    app.processEvents(QEventLoop.ProcessEventsFlag.WaitForMoreEvents)
                    if time.perf_counter() - start > TIMEOUT_S:
                        raise SystemExit(f"frame set {frame} was not shown within {TIMEOUT_S} s")
                cpu.append(
                    (
                        (time.thread_time() - thread_start) * 1000.0,
                        (time.process_time() - process_start) * 1000.0,
                    )
                )
                return (time.perf_counter() - start) * 1000.0

            views = tab.camera_views.views()
            view = views[0]
            print(
                f"\n{tab_name} tab: {len(model.frames)} frame sets, {model.processed_count} processed; "
                f"{len(views)} image views of {view.width()}x{view.height()} px "
                f"(decoded at 1/{tab.camera_views.reduction()}), "
                f"3D view {tab.gl_view.width()}x{tab.gl_view.height()} px"
            )
            change_to(len(model.frames) - 1)  # leave the first frame set so that frame 0 is a change
            positions = list(range(len(model.frames)))
            jumps = positions[:]
            random.Random(7).shuffle(jumps)
            renders = tab.gl_view.renders
            for label, order in (
                ("forward (cold)", positions),
                ("again (cached)", positions),
                ("jumps", jumps),
            ):
                if label == "jumps":
                    tab.camera_views.loader.cache.clear()
                cpu.clear()
                if profiler is not None:
                    profiler.enable()
                times = [change_to(p) for p in order]
                if profiler is not None:
                    profiler.disable()
                mean, median = statistics.mean(times), statistics.median(times)
                slowest = model.frames[order[times.index(max(times))]]
                gui_cpu, process_cpu = ([c[i] for c in cpu] for i in (0, 1))
                print(
                    f"  {label:15s} mean {mean:5.1f}  median {median:5.1f}  "
                    f"p95 {_percentile(times, 0.95):5.1f}  max {max(times):5.1f} ms "
                    f"(frame set {slowest})  (n={len(times)})\n"
                    f"  {'':15s} CPU per change: GUI thread mean {statistics.mean(gui_cpu):5.1f} "
                    f"p95 {_percentile(gui_cpu, 0.95):5.1f} ms, process mean "
                    f"{statistics.mean(process_cpu):5.1f} p95 {_percentile(process_cpu, 0.95):5.1f} ms"
                )
            print(f"  3D pictures rendered: {tab.gl_view.renders - renders} for {3 * len(positions)} changes")
            watchdog.stop()
            tab.close()
            tab.camera_views.loader.shutdown()
    print("\n" + _load())
    if profiler is not None:
        profiler.dump_stats(args.profile)


if __name__ == "__main__":
    main()
