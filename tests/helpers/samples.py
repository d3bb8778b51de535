"""Copies of the bundled sample sessions as they are in git, never with what a command left.

``make demo`` processes ``sessions_sample/tip-to-tip`` in place (README's first command),
so the sample may hold ``output/``, a manifest, a lock or a killed run's staging folders
when the tests run. A test copies the sample with :func:`copy_sample`, which leaves all
of that out.
"""

from __future__ import annotations

import shutil
from pathlib import Path

SAMPLES = Path(__file__).resolve().parents[2] / "sessions_sample"
LEFT_BY_COMMANDS = ("output", ".output-*", ".handle-app.lock", "export")


def copy_sample(source: Path | str, target: Path) -> Path:
    """Copy the sample session ``source`` (a path, or a name in sessions_sample/) to ``target``."""
    source = SAMPLES / source if isinstance(source, str) else Path(source)
    shutil.copytree(source, target, ignore=shutil.ignore_patterns(*LEFT_BY_COMMANDS))
    return target
