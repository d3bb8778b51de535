"""Rendering a synthetic loop reports its progress and stops when asked."""

from __future__ import annotations

from pathlib import Path

import pytest

from handle_app.core.capture.synthetic import loop_cache_name, prerender_loop
from handle_app.core.errors import SynthError
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.sensor import NOISE_SIGMA


def test_progress_is_reported_per_frame_set(tmp_path: Path) -> None:
    seen: list[tuple[int, int]] = []
    loop = prerender_loop("tip-to-tip", 2, cache_dir=tmp_path, progress=lambda d, t: seen.append((d, t)))
    assert loop.n_frames == 2 and seen == [(1, 2), (2, 2)]
    assert (tmp_path / loop_cache_name(Motion.TIP_TO_TIP, 2, 0, NOISE_SIGMA)).is_file()


def test_a_stopped_rendering_raises_and_caches_nothing(tmp_path: Path) -> None:
    with pytest.raises(SynthError, match="stopped after 1 of 3"):
        prerender_loop("tip-to-tip", 3, cache_dir=tmp_path, stop_requested=lambda: True)
    assert not list(tmp_path.iterdir())
