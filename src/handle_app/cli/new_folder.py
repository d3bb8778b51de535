"""A command that makes a new folder removes it again when it fails."""

from __future__ import annotations

import shutil
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def removed_on_failure(path: Path, *, keep: Callable[[], bool] | None = None) -> Iterator[None]:
    """Remove what the block made at ``path`` if it raises (KeyboardInterrupt included).

    ``path`` must be absent or an empty folder before (the commands check that first):
    absent, it is removed; empty, it is emptied again. Nothing that was there before is
    touched. Where ``keep()`` (asked when the block fails) is true the folder stays as
    it is: a recording that holds frames.
    """
    path = Path(path)
    existed = path.is_dir()
    try:
        yield
    except BaseException:
        if not (keep is not None and keep()) and path.is_dir() and not path.is_symlink():
            if existed:
                for entry in path.iterdir():
                    if entry.is_dir() and not entry.is_symlink():
                        shutil.rmtree(entry, ignore_errors=True)
                    else:
                        entry.unlink(missing_ok=True)
            else:
                shutil.rmtree(path, ignore_errors=True)
        raise
