"""ModulePreloader: modules imported on its thread, each step run on the GUI thread in order."""

from __future__ import annotations

import sys
import threading

from handle_app.gui.preload import ModulePreloader


def test_modules_are_imported_then_each_step_runs_on_the_gui_thread(qtbot) -> None:
    preloader = ModulePreloader()
    steps: list[tuple[str, bool, bool]] = []
    sys.modules.pop("colorsys", None)

    def step(name: str) -> None:
        steps.append((name, "colorsys" in sys.modules, threading.current_thread() is threading.main_thread()))

    preloader.load(["colorsys"], lambda: step("first"))
    preloader.load(["handle_app.no_such_module"], lambda: step("second"))  # failed: the step still runs
    qtbot.waitUntil(lambda: len(steps) == 2, timeout=10000)
    assert steps == [("first", True, True), ("second", True, True)]
