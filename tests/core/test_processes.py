"""Core worker pools: workers start with the pipeline's modules already imported."""

from __future__ import annotations

import sys

from handle_app.core.processes import FORKSERVER_PRELOAD, process_pool


def imported_here(names: tuple[str, ...]) -> list[bool]:
    """Which of ``names`` this process has imported (run in a worker)."""
    return [name in sys.modules for name in names]


def test_workers_start_with_the_preloaded_modules() -> None:
    # this module does not import the image stage: a worker has it from the forkserver
    with process_pool(1) as pool:
        assert pool.submit(imported_here, FORKSERVER_PRELOAD).result(timeout=120) == [True]
