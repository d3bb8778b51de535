"""The live hand while recording: three synthetic cameras at 60 fps into a session, and the hand
reconstructed from the newest frame set (``core.pipeline.live_hand``) at the same time.

Run: ``.venv/bin/python benchmarks/bench_live_hand.py [--seconds 60] [--loop-frames 60]``.
Prints the live hand's rate (results per second, goal >= 30), its latency (capture to
result), the share of complete hands, the frame sets skipped (latest-wins), and the
recorder's counters per camera (goal: 0 dropped, 0 discarded), with the CPU the recording
process used. The loop is rendered once and cached (``~/.cache/handle-app/synthetic``).

With ``--gui`` (run it under ``xvfb-run``: the 3D view needs GLX) the application's
recording tab does it all: three live views, the live hand drawn in the viewer's 3D view,
the recording; it prints the 3D view's pictures per second besides.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from handle_app.core.capture.recorder import Recorder, RecorderOptions, RecordingReport
from handle_app.core.capture.synthetic import default_cache_dir, prerender_loop, synthetic_cameras
from handle_app.core.pipeline.live_hand import LiveHand
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.synth.synthesize import synthetic_calibration


def _cpu_seconds() -> float:
    times = os.times()
    return times.user + times.system


def main() -> None:
    """Record ``--seconds`` with the live hand running and print the numbers."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--loop-frames", type=int, default=60)
    parser.add_argument("--motion", default="tip-to-tip")
    parser.add_argument("--gui", action="store_true", help="through the application's recording tab")
    parser.add_argument(
        "--no-live-hand", action="store_true", help="with --gui: the live hand off (a baseline)"
    )
    args = parser.parse_args()
    if args.gui:
        gui_benchmark(args.seconds, args.loop_frames, args.motion, live_hand=not args.no_live_hand)
        return
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f}"
    )
    loop = prerender_loop(
        args.motion, args.loop_frames, cache_dir=default_cache_dir(), workers=os.cpu_count() or 1
    )
    calibration = synthetic_calibration(thesis_rig())
    rates: list[float] = []
    complete = results = 0
    with tempfile.TemporaryDirectory() as tmp:
        recorder = Recorder(synthetic_cameras(loop), options=RecorderOptions())
        with recorder:
            # as in the recording tab: the live hand runs from when the cameras open
            with LiveHand.for_recorder(calibration, recorder) as live:
                while not live.stats().running and live.stats().error is None:
                    time.sleep(0.05)
                recorder.start_session(Path(tmp) / "bench_session", calibration)
                processed0 = live.stats().processed
                cpu0, wall0 = _cpu_seconds(), time.monotonic()
                last = None
                while time.monotonic() - wall0 < args.seconds and recorder.fault is None:
                    time.sleep(0.5)
                    stats = live.stats()
                    rates.append(stats.rate)
                    if stats.error:
                        break
                    latest = live.latest()
                    if latest is not None and latest is not last:
                        results += 1
                        complete += latest.configuration.model_complete
                        last = latest
                wall = time.monotonic() - wall0
                final = live.stats()
                cpu = _cpu_seconds() - cpu0
            report = recorder.stop_session()
    processed = final.processed - processed0
    print(f"load after: {os.getloadavg()[0]:.2f}")
    print(
        f"live hand: {processed} frame sets in {wall:.1f} s = {processed / wall:.1f} per s "
        f"(median of the 2 s rate {statistics.median(rates) if rates else 0:.1f}, lowest "
        f"{min(rates[4:] or rates or [0]):.1f}); latency {final.latency * 1e3:.0f} ms; "
        f"skipped {final.skipped}; stale {final.stale}; held back {final.held} times; failed {final.failed}; "
        f"error {final.error}"
    )
    print(f"complete hands in the results sampled: {complete} of {results}")
    _print_report(report)
    print(f"CPU: {cpu / wall:.2f} cores in the recording process (the live hand's workers not counted)")


def _print_report(report: RecordingReport) -> None:
    print(f"recorded {report.seconds:.1f} s: {report.frame_sets} frame sets, {report.complete} complete")
    for camera_id, cam in sorted(report.cameras.items()):
        print(f"camera {camera_id}: captured {cam.frames}, dropped {cam.dropped}, discarded {cam.discarded}")


def gui_benchmark(seconds: float, loop_frames: int, motion: str, *, live_hand: bool = True) -> None:
    """The recording tab records for ``seconds`` with the live hand on; print what it drew."""
    from PySide6.QtCore import QEventLoop, QTimer  # noqa: PLC0415  (the GUI only here)

    from handle_app.core.session import Session  # noqa: PLC0415
    from handle_app.core.synth.motions import Motion  # noqa: PLC0415
    from handle_app.gui.app import application  # noqa: PLC0415
    from handle_app.gui.live.live_cameras import SyntheticSpec, prerendered_loop  # noqa: PLC0415
    from handle_app.gui.recording.recording_tab import RecordingTab  # noqa: PLC0415
    from handle_app.gui.session_model import SessionModel  # noqa: PLC0415
    from handle_app.gui.workers import ErrorSink, WorkerPool  # noqa: PLC0415

    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, load {os.getloadavg()[0]:.2f} (through the GUI)"
    )
    app = application()
    pool = WorkerPool(ErrorSink())
    spec = SyntheticSpec(Motion.parse(motion), loop_frames, fps=60.0)
    tab = RecordingTab(SessionModel(), pool, loop_provider=prerendered_loop, spec=spec)
    tab.live_hand.enabled.setChecked(live_hand)

    def wait(until: float) -> None:
        """Run the event loop until ``until`` (monotonic s)."""
        loop = QEventLoop()
        QTimer.singleShot(max(1, int((until - time.monotonic()) * 1000)), loop.quit)
        loop.exec()

    with tempfile.TemporaryDirectory() as tmp:
        calibration = Session.create(Path(tmp) / "calibration", synthetic_calibration(thesis_rig())).path
        tab.folder_edit.setText(str(Path(tmp) / "recordings"))
        tab.set_calibration(calibration)
        tab.resize(1500, 950)
        tab.show()
        deadline = time.monotonic() + 300
        while not tab.live and time.monotonic() < deadline:
            wait(time.monotonic() + 0.2)
        tab.record_button.click()
        while not tab.recording and time.monotonic() < deadline:
            wait(time.monotonic() + 0.1)
        renders0, shown0, started = tab.live_hand.view.renders, tab.live_hand.results_shown, time.monotonic()
        cpu0 = _cpu_seconds()
        work: list[tuple[float, float]] = []  # the workers' (seconds, CPU seconds) per result, sampled
        workers = 1
        while time.monotonic() - started < seconds:
            wait(min(time.monotonic() + 1.0, started + seconds))
            live = tab.live_hand.live
            if live is not None and (stats := live.stats()).work > 0:
                work.append((stats.work, stats.cpu))
                workers = live.n_workers
        wall = time.monotonic() - started
        cpu = _cpu_seconds() - cpu0
        renders = tab.live_hand.view.renders - renders0
        shown = tab.live_hand.results_shown - shown0
        status = tab.live_hand.status.text()
        tab.record_button.click()
        while tab.last_report is None and time.monotonic() < deadline + seconds:
            wait(time.monotonic() + 0.1)
        report = tab.last_report
        tab.shutdown()
        pool.wait()
    app.processEvents()
    print(f"load after: {os.getloadavg()[0]:.2f}")
    print(
        f"3D view: {renders / wall:.1f} pictures per s, {shown / wall:.1f} new hands per s "
        f"over {wall:.1f} s; last status: {status}"
    )
    if work:
        seconds_per, cpu_per = (statistics.mean(w[k] for w in work) * 1e3 for k in (0, 1))
        print(
            f"live hand workers ({workers}): {seconds_per:.1f} ms per hand, of them {cpu_per:.1f} ms CPU "
            f"(bound: {workers * 1e3 / seconds_per:.0f} hands per s as they ran, {1e3 / cpu_per:.0f} per "
            "free core)"
        )
    print(
        f"CPU: {cpu / wall:.2f} cores in the application's process (recording, views, 3D), "
        f"{cpu / max(renders, 1) * 1e3:.1f} ms per 3D picture all told"
    )
    if report is not None:
        _print_report(report)


if __name__ == "__main__":
    main()
