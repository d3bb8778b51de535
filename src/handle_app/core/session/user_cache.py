"""Where handle-app keeps what it remembers between runs: the user's cache, never a session."""

from __future__ import annotations

import os
from pathlib import Path


def user_cache_dir(name: str) -> Path:
    """``$XDG_CACHE_HOME/handle-app/NAME`` (``~/.cache/handle-app/NAME`` by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "handle-app" / name
