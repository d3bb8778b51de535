"""The live hand panel draws each hand as it arrives, not at a repaint timer's rate."""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from handle_app.core.capture.source import Frame
from handle_app.core.imaging.decode import read_image
from handle_app.core.pipeline.live_hand import LiveHand
from handle_app.core.session import Session
from handle_app.core.synth.sensor import bgr_to_yuyv
from handle_app.gui.live.live_hand_panel import LiveHandPanel

SAMPLE = Path(__file__).resolve().parents[2] / "sessions_sample" / "tip-to-tip"


class _Slots:
    """The sample's first frame sets as YUYV, a new slot every ``interval`` s from the first question."""

    def __init__(self, session: Session, count: int, interval: float) -> None:
        self.sets: list[dict[int, np.ndarray]] = [
            {
                c: bgr_to_yuyv(read_image(session.image_path(c, r), label=f"cam {c}"))
                for c, r in fs.frames.items()
                if r is not None
            }
            for fs in list(session.frame_sets())[:count]
        ]
        self.interval = interval
        self.started: float | None = None  # the clock starts at the first question (the worker is up)

    def __call__(self, after: int, timeout: float) -> tuple[int, Mapping[int, Frame]] | None:
        deadline = time.monotonic() + timeout
        if self.started is None:
            self.started = time.monotonic()
        while (
            newest := min(int((time.monotonic() - self.started) / self.interval), len(self.sets) - 1)
        ) <= after:
            if time.monotonic() >= deadline:
                return None
            time.sleep(0.002)
        return newest, {c: Frame(data, time.time(), newest) for c, data in self.sets[newest].items()}


def _published(live: LiveHand) -> int:
    """Hands handed on so far (one that came after a newer one's is not)."""
    stats = live.stats()
    return stats.processed - stats.stale


def test_each_hand_is_drawn_as_it_arrives_without_the_timer(qtbot) -> None:
    session = Session.open(SAMPLE)
    panel = LiveHandPanel()
    qtbot.addWidget(panel)
    panel.resize(400, 360)
    panel.show()
    live = LiveHand(session.calibration, _Slots(session, 6, interval=0.3))
    panel.start(live)  # nobody calls panel.refresh(): only the arrivals draw
    try:
        qtbot.waitUntil(lambda: _published(live) >= 4 or live.stats().error is not None, timeout=60000)
        assert live.stats().error is None, live.stats()
        qtbot.waitUntil(lambda: panel.shown is live.latest(), timeout=2000)
        assert panel.results_shown >= 3
        assert panel.view.scene.frame == live.latest().slot
        rendered = panel.view.renders
        qtbot.waitUntil(lambda: panel.view.renders > rendered or panel.view.painted_frame == panel.shown.slot)
    finally:
        panel.stop()
    assert panel.live is None
