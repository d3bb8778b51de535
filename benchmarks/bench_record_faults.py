"""The recording goals under simulated faults, through ``handle-app record --simulate``.

Run: ``nice .venv/bin/python benchmarks/bench_record_faults.py [--drift-seconds 60]``. Prints, with
the load average:

- ``drift=3:200,jitter=1`` for 60 s: frame sets, complete ones, doubled frames
  (collisions) and frames discarded (the machine could not keep up: not a matching fault);
- ``stall=2@2+1.5``: when the stall was reported after its start, its offset and
  duration, frames of cameras 1 and 3 against the frame sets, and the exit code (1);
- ``fps=2:30``: the exit code (2) and whether a session folder was made (it must not be);
- ``unplug=1@3``: the exit code, the frames kept, and ``handle-app process`` on the session.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import tempfile
from pathlib import Path

from lxml import etree

from handle_app.cli.main import main as cli
from handle_app.core.session import Session

RECORD = ["record", "--source", "synthetic", "--loop-frames", "8"]


def _record(folder: Path, name: str, seconds: float, faults: str) -> tuple[int, Path, str]:
    path = folder / name
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        code = cli([*RECORD, "--seconds", str(seconds), "--simulate", faults, "--output", str(path)])
    return code, path, err.getvalue()


def _report(path: Path) -> etree._Element:
    return etree.parse(str(path / "recording.xml")).getroot()


def main() -> None:
    """Run the four scenarios and print what they give."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--drift-seconds", type=float, default=60.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        code, path, _ = _record(folder, "drift", args.drift_seconds, "drift=3:200,jitter=1")
        session = Session.open(path)
        sets = list(session.frame_sets())
        report = _report(path)
        collisions = sum(int(c.get("collisions", "0")) for c in report.iter("camera"))
        discarded = sum(int(c.get("discarded", "0")) for c in report.iter("camera"))
        print(
            f"drift=3:200,jitter=1 {args.drift_seconds:g} s: exit {code}, {len(sets)} frame sets, "
            f"{sum(s.complete for s in sets)} complete, {collisions} doubled, {discarded} discarded "
            f"(load {os.getloadavg()[0]:.2f})",
            flush=True,
        )

        code, path, err = _record(folder, "stall", 5.0, "stall=2@2+1.5")
        (fault,) = _report(path).iter("fault")
        latency = float(fault.get("reported", "nan")) - float(fault.get("start", "nan"))
        session = Session.open(path)
        frame_sets = len(session.frame_set_indices())
        print(
            f"stall=2@2+1.5: exit {code}, camera {fault.get('camera')} {fault.get('kind')} at "
            f"{fault.get('offset')} s for {fault.get('duration')} s, reported {latency:.3f} s after its "
            f"start; frames of cameras 1/2/3: {[len(session.frames[c].frames) for c in (1, 2, 3)]} of "
            f"{frame_sets} frame sets; terminal: {'fault: camera 2' in err} (load {os.getloadavg()[0]:.2f})",
            flush=True,
        )

        code, path, err = _record(folder, "fps", 2.0, "fps=2:30")
        print(
            f"fps=2:30: exit {code}, session made: {path.exists()}; {err.strip().splitlines()[-1]}",
            flush=True,
        )

        code, path, err = _record(folder, "unplug", 6.0, "unplug=1@3")
        session = Session.open(path)
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            processed = cli(["process", str(path), "--workers", "1"])
        outputs = len(list((path / "output").glob("*.xml")))
        print(
            f"unplug=1@3: exit {code}, frames of cameras 1/2/3: "
            f"{[len(session.frames[c].frames) for c in (1, 2, 3)]}; process exit {processed}, "
            f"{outputs} of {len(session.frame_set_indices())} frame sets written "
            f"(load {os.getloadavg()[0]:.2f})",
            flush=True,
        )


if __name__ == "__main__":
    main()
