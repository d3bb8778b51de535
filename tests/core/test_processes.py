"""Core worker pools: workers start with the pipeline's modules already imported, and
the main script run once by the forkserver, not by every worker."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from handle_app.core.processes import FORKSERVER_PRELOAD, process_pool


def imported_here(names: tuple[str, ...]) -> list[bool]:
    """Which of ``names`` this process has imported (run in a worker)."""
    return [name in sys.modules for name in names]


def test_workers_start_with_the_preloaded_modules() -> None:
    # this module does not import the image stage: a worker has it from the forkserver
    with process_pool(1) as pool:
        assert all(pool.submit(imported_here, FORKSERVER_PRELOAD).result(timeout=120))


MAIN_SCRIPT = """
import os, sys, time
from pathlib import Path

# every process that runs this file as a script or as __mp_main__ says so
Path(sys.argv[1] if __name__ == "__main__" else os.environ["RUNS_LOG"]).open("a").write(
    f"{__name__} {os.getpid()}\\n"
)


def pid(_: int) -> int:
    time.sleep(0.2)  # both workers take a task
    return os.getpid()


if __name__ == "__main__":
    os.environ["RUNS_LOG"] = sys.argv[1]
    from handle_app.core.processes import process_pool

    with process_pool(2) as pool:
        print(len(set(pool.map(pid, range(4)))))
"""


def test_the_main_script_runs_once_in_the_forkserver_not_in_each_worker(tmp_path: Path) -> None:
    script = tmp_path / "main_script.py"
    script.write_text(textwrap.dedent(MAIN_SCRIPT))
    log = tmp_path / "runs.log"
    done = subprocess.run(
        [sys.executable, str(script), str(log)], capture_output=True, text=True, timeout=300, check=True
    )
    assert done.stdout.split() == ["2"]  # two workers ran the tasks
    runs = [line.split()[0] for line in log.read_text().splitlines()]
    assert runs == ["__main__", "__mp_main__"]  # the script itself, then the forkserver alone
