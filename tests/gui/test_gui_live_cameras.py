"""The live cameras start at once on a preview of the synthetic loop and switch to the whole loop."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import pytest

from handle_app.core.capture.synthetic import SyntheticLoop
from handle_app.core.errors import SynthError
from handle_app.core.synth.motions import Motion
from handle_app.gui.live.live_cameras import LiveCameras, SourceChoice, SourceKind, SyntheticSpec
from handle_app.gui.workers import ErrorSink, WorkContext, WorkerPool

SPEC = SyntheticSpec(Motion.TIP_TO_TIP, 12, fps=60.0, preview_frames=2)
SYNTHETIC = SourceChoice(SourceKind.SYNTHETIC, SPEC.label)


@pytest.fixture
def pool() -> Iterator[WorkerPool]:
    pool = WorkerPool(ErrorSink())
    yield pool
    pool.wait()


def _rendering(release: threading.Event | None = None):
    def provider(spec: SyntheticSpec, context: WorkContext) -> SyntheticLoop:
        for done in range(1, spec.frames + 1):
            if release is not None and spec.frames == SPEC.frames:
                while not release.is_set():
                    if context.stop_requested():
                        raise SynthError("rendering the synthetic loop was stopped")
                    time.sleep(0.01)
            context.progress(done, spec.frames)
            time.sleep(0.01)
        return SyntheticLoop.solid(spec.frames)

    return provider


def test_a_preview_plays_first_then_the_whole_loop(qtbot, pool: WorkerPool) -> None:
    cameras = LiveCameras(pool, SPEC, loop_provider=_rendering(), loop_cached=lambda _s: False)
    statuses: list[str] = []
    progress: list[tuple[int, int]] = []
    cameras.status_changed.connect(statuses.append)
    cameras.progress_changed.connect(lambda d, t: progress.append((d, t)))
    with qtbot.waitSignal(cameras.opened, timeout=10000):
        cameras.open(SYNTHETIC)
    assert cameras.previewing and cameras.recorder is not None
    qtbot.waitUntil(lambda: not cameras.previewing and cameras.running and not cameras.busy, timeout=15000)
    assert cameras.sources[1].loop.n_frames == SPEC.frames  # type: ignore[attr-defined]
    assert any("the whole loop" in s and "left" in s for s in statuses)
    assert (SPEC.frames, SPEC.frames) in progress and progress[-1] == (-1, -1)
    cameras.close()


def test_cancelling_the_whole_loop_keeps_the_preview(qtbot, pool: WorkerPool) -> None:
    release = threading.Event()
    cameras = LiveCameras(pool, SPEC, loop_provider=_rendering(release), loop_cached=lambda _s: False)
    with qtbot.waitSignal(cameras.opened, timeout=10000):
        cameras.open(SYNTHETIC)
    qtbot.waitUntil(lambda: cameras.busy, timeout=5000)
    cameras.cancel()
    qtbot.waitUntil(lambda: not cameras.busy, timeout=5000)
    assert cameras.running and cameras.previewing and "cancelled" in cameras.status
    cameras.close()


def test_a_cached_loop_opens_without_a_preview(qtbot, pool: WorkerPool) -> None:
    cameras = LiveCameras(pool, SPEC, loop_provider=_rendering(), loop_cached=lambda _s: True)
    with qtbot.waitSignal(cameras.opened, timeout=10000):
        cameras.open(SYNTHETIC)
    qtbot.waitUntil(lambda: not cameras.busy, timeout=5000)  # the opening worker finishes after
    assert not cameras.previewing
    assert cameras.sources[1].loop.n_frames == SPEC.frames  # type: ignore[attr-defined]
    cameras.close()
