"""Viewer redraw time per frame change on a processed 60-frame session (goal: under 50 ms).

Opens the viewer tab under the current display (run it under Xvfb:
``xvfb-run -a -s "-screen 0 1600x1000x24" .venv/bin/python benchmarks/bench_viewer.py``),
processes a copy of the sample session with the core pipeline (or, with
``--truth-outputs``, writes outputs from its ground truth), then times frame changes:
model update plus a forced repaint of the images and the GL view (``grab()``), first
pass (images decoded) and second pass (LRU-cached images) over all 60 frame sets.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "xcb")
ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "sessions_sample" / "tip-to-tip"


def _processed_copy(folder: Path, *, truth_outputs: bool) -> Path:
    from handle_app.core.session import Session  # noqa: PLC0415

    path = folder / "tip-to-tip"
    shutil.copytree(SAMPLE, path)
    session = Session.open(path)
    if truth_outputs:
        sys.path.insert(0, str(ROOT / "tests"))
        from helpers.truth_outputs import write_truth_outputs  # noqa: PLC0415

        write_truth_outputs(session)
    else:
        from handle_app.core.pipeline.runner import ProcessingOptions, process_session  # noqa: PLC0415

        process_session(session, ProcessingOptions(workers=1))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--truth-outputs", action="store_true", help="outputs from ground truth, not the pipeline"
    )
    parser.add_argument("--tab", choices=["cameras", "pairs"], default="cameras", help="image tab shown")
    args = parser.parse_args()

    from handle_app.gui.app import application  # noqa: PLC0415
    from handle_app.gui.session_model import SessionModel  # noqa: PLC0415
    from handle_app.gui.viewer.viewer_tab import ViewerTab  # noqa: PLC0415

    app = application()
    with tempfile.TemporaryDirectory(prefix="bench-viewer-") as tmp:
        path = _processed_copy(Path(tmp), truth_outputs=args.truth_outputs)
        model = SessionModel()
        model.open(path)
        tab = ViewerTab(model)
        tab.resize(1500, 900)
        tab.camera_views.setCurrentIndex(0 if args.tab == "cameras" else 1)
        tab.show()
        for _ in range(20):
            app.processEvents()
            time.sleep(0.01)
        print(f"session {path.name}: {len(model.frames)} frame sets, {model.processed_count} processed")
        for label in ("first pass (decode)", "second pass (cached)"):
            times = []
            for position in range(len(model.frames)):
                start = time.perf_counter()
                model.set_position(position)
                tab.camera_views.grab()
                tab.gl_view.grabFramebuffer()
                tab.trajectories.grab()
                app.processEvents()
                times.append((time.perf_counter() - start) * 1000.0)
            print(
                f"{label:22s} mean {statistics.mean(times):6.1f} ms  max {max(times):6.1f} ms  "
                f"(n={len(times)}, {args.tab} tab)"
            )
        tab.close()


if __name__ == "__main__":
    main()
