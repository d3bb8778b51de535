"""Per-stage timing of the pipeline, summarised as the thesis's tables 6.1-6.3."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import StrEnum


class Stage(StrEnum):
    """A timed step, grouped as the thesis's tables 6.1-6.3 group them."""

    DECODE = "JPEG decoding"
    IMAGE = "Image processing"
    STEREO = "Stereo reconstruction"
    HAND = "Hand pose reconstruction"
    OUTPUT = "Output writing"


@dataclass
class StageTimes:
    """Seconds per stage for one frame set (stages that ran several times are summed)."""

    seconds: dict[Stage, float] = field(default_factory=dict)

    def add(self, stage: Stage, seconds: float) -> None:
        """Add ``seconds`` to ``stage``."""
        self.seconds[stage] = self.seconds.get(stage, 0.0) + seconds

    @contextmanager
    def measure(self, stage: Stage) -> Iterator[None]:
        """Time the ``with`` block into ``stage``."""
        start = time.perf_counter()
        try:
            yield
        finally:
            self.add(stage, time.perf_counter() - start)


@dataclass
class RunningStats:
    """Mean and standard deviation without keeping the samples (Welford)."""

    count: int = 0
    mean: float = 0.0
    _m2: float = 0.0

    def add(self, value: float) -> None:
        """Add one sample."""
        self.count += 1
        delta = value - self.mean
        self.mean += delta / self.count
        self._m2 += delta * (value - self.mean)

    @property
    def std(self) -> float:
        """Sample standard deviation (0 for fewer than two samples)."""
        return math.sqrt(self._m2 / (self.count - 1)) if self.count > 1 else 0.0


@dataclass
class TimingSummary:
    """Per-stage statistics over a run, in milliseconds per frame set."""

    stages: dict[Stage, RunningStats] = field(default_factory=dict)

    def add(self, times: StageTimes) -> None:
        """Add one frame set's times."""
        for stage, seconds in times.seconds.items():
            self.stages.setdefault(stage, RunningStats()).add(seconds * 1000.0)

    def table(self) -> str:
        """A table like thesis tables 6.1-6.3: operation, mean, standard deviation (ms)."""
        lines = [f"{'Operation':<28}{'Mean time (ms)':>16}{'Std. deviation (ms)':>22}"]
        for stage in Stage:
            stats = self.stages.get(stage)
            if stats is not None and stats.count:
                lines.append(f"{stage.value:<28}{stats.mean:>16.4f}{'+-' + format(stats.std, '.4f'):>22}")
        return "\n".join(lines)
