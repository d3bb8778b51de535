"""Small copies of the bundled sample sessions for batch tests (never their output/)."""

from __future__ import annotations

import filecmp
import shutil
from pathlib import Path

from handle_app.core.session import Session

SAMPLES = Path(__file__).resolve().parents[2] / "sessions_sample"


def sample_copy(folder: Path, name: str, *, sample: str = "tip-to-tip", frames: int | None = None) -> Path:
    """The sample ``sample`` copied to ``folder/name`` without results, cut to its first
    ``frames`` frame sets (the images of the others are removed too)."""
    path = folder / name
    shutil.copytree(SAMPLES / sample, path, ignore=shutil.ignore_patterns("output", ".output-*"))
    if frames is not None:
        session = Session.open(path)
        for camera_id, camera_frames in session.frames.items():
            for record in camera_frames.frames[frames:]:
                session.image_path(camera_id, record).unlink()
            del camera_frames.frames[frames:]
        session.save()
    return path


def same_outputs(left: Path, right: Path) -> bool:
    """The two sessions' output/ folders hold the same result files (``NNNNNN.xml``, the
    format's part) with the same bytes. (The results index beside them records each
    file's mtime, so it differs between any two runs.)"""
    a, b = left / "output", right / "output"
    names = sorted(p.name for p in a.glob("*.xml"))
    if names != sorted(p.name for p in b.glob("*.xml")) or not names:
        return False
    _match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    return not mismatch and not errors
