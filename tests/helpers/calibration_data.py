"""Calibration inputs cut from synthetic sessions: per-pair checkerboard folders, plate folders.

Rendering is the slow part of the calibration tests, so each synthetic session is
rendered once per test process (:func:`shared_session`) into a pytest temporary
folder and shared by the modules that need it.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from handle_app.core.synth.glove import GLOVE_COLORS
from handle_app.core.synth.ground_truth import read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session

PAIR_CAMERAS = {1: (1, 2), 2: (2, 3)}
BOARD_FRAMES = 24
"""Checkerboard frame sets: 16 views for each pair (8 of them seen by all three cameras)."""
PLATE_FRAMES = 25
"""Colour-plate frame sets: five colours at five orientations."""

_SESSIONS: dict[tuple[str, int, int], Path] = {}


def shared_session(
    factory: pytest.TempPathFactory, motion: Motion, frames: int, *, seed: int = 0, workers: int = 2
) -> Path:
    """A synthetic session of ``motion``, rendered once per test process."""
    key = (motion.value, frames, seed)
    if key not in _SESSIONS:
        path = factory.mktemp(f"synth-{motion.value}") / "session"
        synthesize_session(path, SynthOptions(motion, frames, seed=seed, workers=workers))
        _SESSIONS[key] = path
    return _SESSIONS[key]


def extract_pair_folders(session: Path, out: Path) -> Path:
    """Copy the board views into the rig layout ``out/pair_P/cam_C/NNNNNN.jpg``.

    A view goes to each pair its ground truth names (``objects.checkerboard.pairs``).
    """
    truth = read_ground_truth(session / "ground_truth.json")
    for frame in truth.frames:
        name = f"{frame.index:06d}.jpg"
        for pair in frame.objects["checkerboard"]["pairs"]:
            for camera in PAIR_CAMERAS[pair]:
                target = out / f"pair_{pair}" / f"cam_{camera}"
                target.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(session / f"cam_{camera}" / name, target / name)
    return out


def extract_plate_folders(session: Path, out: Path, *, camera: int = 2) -> Path:
    """Copy one camera's colour-plate images into ``out/<colour>_<finger>/NNNNNN.jpg``."""
    truth = read_ground_truth(session / "ground_truth.json")
    for frame in truth.frames:
        color = frame.objects["color_plate"]["color"]
        target = out / f"{color}_{GLOVE_COLORS[color].finger.value}"
        target.mkdir(parents=True, exist_ok=True)
        name = f"{frame.index:06d}.jpg"
        shutil.copyfile(session / f"cam_{camera}" / name, target / name)
    return out
