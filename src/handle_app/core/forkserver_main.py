"""Run the main script of the process that starts the forkserver once, in the forkserver.

A worker started by the forkserver runs its parent's main script as ``__mp_main__``
before its first task, unless the forkserver has run it already (multiprocessing
compares the script's path with the ``__main__`` module the worker inherits). For
``handle-app`` that script imports the whole command line: about 0.2 s of CPU per
worker on the project's machines, for every worker of every pool. Python's own
``'__main__'`` preload for the forkserver is meant to do this but never receives the
path (Python 3.11-3.13). The forkserver imports this module (``FORKSERVER_PRELOAD`` in
:mod:`handle_app.core.processes`), which runs the script its parent named in
``MAIN_PATH_VARIABLE`` as that preload would. A script that fails to run here is left
to the workers to run, as without this module. Imported by any other process, it does
nothing.
"""

from __future__ import annotations

import os
import sys
from multiprocessing import process, spawn

from handle_app.core.processes import MAIN_PATH_VARIABLE


def _parents_main_script() -> str | None:
    """The main script's path the parent process named, if this is its forkserver (a
    ``python -c`` interpreter running ``multiprocessing.forkserver``)."""
    parent, _, path = os.environ.get(MAIN_PATH_VARIABLE, "").partition(":")
    in_forkserver = sys.argv[:1] == ["-c"] and "multiprocessing.forkserver" in sys.modules
    if not in_forkserver or parent != str(os.getppid()) or not os.path.isfile(path):
        return None
    return path


def _run_main_script() -> None:
    path = _parents_main_script()
    if path is None:
        return
    current = process.current_process()
    current._inheriting = True  # type: ignore[attr-defined]  # as the forkserver's own preload does
    try:
        spawn.import_main_path(path)
    except Exception:  # each worker then runs the script itself, as without this module
        pass
    finally:
        del current._inheriting  # type: ignore[attr-defined]


_run_main_script()
