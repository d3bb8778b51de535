"""Start-up: from launching the application to a usable window, in a fresh process each run.

Run: ``.venv/bin/python benchmarks/bench_startup.py [--runs 5] [--tab viewer]`` (under Xvfb
or with ``QT_QPA_PLATFORM=offscreen``). Each run starts a new Python process with empty
settings (a temporary ``XDG_CONFIG_HOME``, so the window opens the bundled sample
session, as on a first start) and prints, from the process's launch:

- ``imported``: the application's modules are imported;
- ``window``: the window is built and shown;
- ``usable``: the event loop runs with the window painted (it answers input); goal <= 2 s;
- ``hand``: the sample session's first 3D hand is painted, ``plots``: the trajectory plots
  are made (viewer tab only; the 3D view and the plots are made once the window shows);
- ``stall``: from ``usable`` on, the longest the event loop did not answer (beyond the
  10 ms polling): what the work left for after the window shows costs the user.

With ``--tab calibration|thresholds|recording`` it also prints ``live``: the first live
camera images painted (the synthetic cameras' loop comes from its cache, or is rendered).
"Cold" here is a new process with the operating system's file cache as it is, and the
package's bytecode compiled (as ``pip install`` does; the benchmark compiles it first, since
``PYTHONDONTWRITEBYTECODE`` would otherwise make every run compile every module anew,
about 0.3 s that no installed start pays: ``--no-compile`` measures that case); drop the
cache first (``sync; echo 3 > /proc/sys/vm/drop_caches``, as root, on an idle machine) for
a start after a reboot.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

CHILD = r"""
import json, sys, time
launched = float(sys.argv[1]); tab = sys.argv[2]; marks = {}
def mark(name):
    marks.setdefault(name, time.time() - launched)
from handle_app.gui.app import application, build_window
from handle_app.gui.placeholders import TabName
from PySide6.QtCore import QEvent, QObject, QTimer
mark("imported")
app = application()
window = build_window(tab=TabName(tab))
class Painted(QObject):
    seen = False
    def eventFilter(self, watched, event):
        if event.type() == QEvent.Type.Paint:
            Painted.seen = True
        return False
painted = Painted()
window.installEventFilter(painted)
window.show()
mark("window")
page = window.page(TabName(tab)) if hasattr(window, "page") else window.pages[TabName(tab)]  # or older code
deadline = time.time() + 120
last = [0.0]
def poll():
    now = time.time()
    if Painted.seen:
        mark("usable")
    if "usable" in marks and last[0]:
        marks["stall"] = max(marks.get("stall", 0.0), now - last[0] - 0.01)
    last[0] = now if "usable" in marks else 0.0
    gl = getattr(window.viewer, "gl_view", None)
    if tab == "viewer" and gl is not None and getattr(gl, "painted_frame", None) is not None:
        mark("hand")
    if tab == "viewer" and getattr(window.viewer, "views_built", True):
        mark("plots")
    if tab != "viewer" and getattr(page, "live", False):
        mark("live")
    done = ("hand" in marks and "plots" in marks) if tab == "viewer" else ("live" in marks)
    if done or time.time() > deadline:
        print(json.dumps(marks)); window.close(); app.quit()
    else:
        QTimer.singleShot(10, poll)
QTimer.singleShot(0, poll)
app.exec()
"""


def main() -> None:
    """Start the application ``--runs`` times and print the medians."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument(
        "--tab", default="viewer", choices=["viewer", "calibration", "thresholds", "recording"]
    )
    parser.add_argument(
        "--no-compile", action="store_true", help="do not compile the package's bytecode first"
    )
    args = parser.parse_args()
    if not args.no_compile:
        import compileall  # noqa: PLC0415
        from pathlib import Path  # noqa: PLC0415

        import handle_app  # noqa: PLC0415

        compileall.compile_dir(Path(handle_app.__file__).parent, quiet=1)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}"
    )
    runs: list[dict[str, float]] = []
    for run in range(args.runs):
        with tempfile.TemporaryDirectory() as config:
            env = {**os.environ, "XDG_CONFIG_HOME": config}
            if "DISPLAY" not in env:  # no X server: Qt's offscreen platform (else Qt's own choice)
                env.setdefault("QT_QPA_PLATFORM", "offscreen")
            launched = time.time()
            out = subprocess.run(
                [sys.executable, "-c", CHILD, repr(launched), args.tab],
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
        marks = json.loads(out.stdout.strip().splitlines()[-1])
        runs.append(marks)
        print(f"run {run + 1}: " + ", ".join(f"{k} {v:.2f} s" for k, v in marks.items()))
    names = [k for k in runs[0] if all(k in r for r in runs)]
    print("median: " + ", ".join(f"{k} {statistics.median(r[k] for r in runs):.2f} s" for k in names))
    print(f"load after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
