"""The project's bundled sample data, regenerated from the synthetic rig.

``scripts/make-sample-data`` calls :func:`write_calibration_data` and
:func:`write_sample_sessions`. Layout produced:

```
calibration_data/
  thesis_rig/            a complete calibration set a session copies: calibration.xml,
                         hand_dimensions.xml, color_thresholds.xml, p1/p2_stereo.xml
  checkerboard/          checkerboard views (9x6 inner corners, 25 mm squares)
    pair_1/cam_1/NNNNNN.jpg  pair_1/cam_2/NNNNNN.jpg   same name = same moment
    pair_2/cam_2/NNNNNN.jpg  pair_2/cam_3/NNNNNN.jpg
    ground_truth.json    the board poses (synthetic truth)
  color_plates/          five views of each colour's sample plate (camera 2)
    <colour>_<finger>/N.jpg   e.g. blue_index/0.jpg ... blue_index/4.jpg;
                         the thumb's colour also marks the wrist fixture
sessions_sample/
  tip-to-tip/  finger-flex/   60 frame sets each, with ground_truth.json
```
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from handle_app.core.synth.glove import GLOVE_COLORS
from handle_app.core.synth.ground_truth import FILE_NAME as TRUTH_FILE
from handle_app.core.synth.ground_truth import GroundTruth, read_ground_truth
from handle_app.core.synth.motions import Motion
from handle_app.core.synth.rig import thesis_rig
from handle_app.core.synth.synthesize import SynthOptions, synthesize_session, synthetic_calibration

SAMPLE_MOTIONS = (Motion.TIP_TO_TIP, Motion.FINGER_FLEX)
SAMPLE_FRAMES = 60
CHECKERBOARD_VIEWS = 45  # the motion cycles pair 1, pair 2, both: 30 views per pair (thesis 6.2)
PLATE_VIEWS = 5 * len(GLOVE_COLORS)

Log = Callable[[str], None]


def _quiet(_message: str) -> None:
    return None


@contextmanager
def _rendered_session(options: SynthOptions) -> Iterator[tuple[Path, GroundTruth]]:
    """A synthetic session of ``options`` in a temporary folder, with its truth."""
    with tempfile.TemporaryDirectory(prefix=f"handle-{options.motion.value}-") as tmp:
        session_path = Path(tmp) / "session"
        synthesize_session(session_path, options)
        yield session_path, read_ground_truth(session_path / TRUTH_FILE)


def write_thesis_rig(directory: Path) -> None:
    """A complete calibration set of the synthetic thesis rig into ``directory``."""
    synthetic_calibration(thesis_rig()).save(directory)


def write_checkerboard_views(directory: Path, *, workers: int | None = None, seed: int = 0) -> None:
    """Checkerboard image pairs for both stereo pairs into ``directory`` (see module doc)."""
    options = SynthOptions(Motion.CHECKERBOARD, CHECKERBOARD_VIEWS, seed=seed, workers=workers)
    with _rendered_session(options) as (session_path, truth):
        for frame in truth.frames:
            name = f"{frame.index:06d}.jpg"
            for pair in frame.objects["checkerboard"]["pairs"]:
                for camera in (pair, pair + 1):
                    target = directory / f"pair_{pair}" / f"cam_{camera}"
                    target.mkdir(parents=True, exist_ok=True)
                    shutil.copyfile(session_path / f"cam_{camera}" / name, target / name)
        shutil.copyfile(session_path / TRUTH_FILE, directory / TRUTH_FILE)


def write_color_plates(directory: Path, *, workers: int | None = None, seed: int = 0) -> None:
    """Five views of each colour's plate, seen by camera 2, into ``directory``."""
    options = SynthOptions(Motion.COLOR_PLATES, PLATE_VIEWS, seed=seed, workers=workers)
    with _rendered_session(options) as (session_path, truth):
        for frame in truth.frames:
            plate = frame.objects["color_plate"]
            color = GLOVE_COLORS[plate["color"]]
            target = directory / f"{color.name}_{color.finger.value}"
            target.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(
                session_path / "cam_2" / f"{frame.index:06d}.jpg", target / f"{plate['orientation']}.jpg"
            )


def write_calibration_data(root: Path, *, workers: int | None = None, log: Log = _quiet) -> None:
    """Regenerate ``calibration_data/`` (replacing what the generator owns there)."""
    root = Path(root)
    for name, writer in (
        ("thesis_rig", write_thesis_rig),
        ("checkerboard", lambda d: write_checkerboard_views(d, workers=workers)),
        ("color_plates", lambda d: write_color_plates(d, workers=workers)),
    ):
        target = root / name
        if target.exists():
            shutil.rmtree(target)
        target.mkdir(parents=True)
        log(f"writing {target}")
        writer(target)


def write_sample_sessions(
    root: Path, *, frames: int = SAMPLE_FRAMES, workers: int | None = None, log: Log = _quiet
) -> None:
    """Regenerate the sample sessions under ``root`` (replacing those it owns)."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    for motion in SAMPLE_MOTIONS:
        target = root / motion.value
        if target.exists():
            shutil.rmtree(target)
        log(f"writing {target}")
        synthesize_session(
            target,
            SynthOptions(
                motion,
                frames,
                workers=workers,
                description=f"Sample session: synthetic {motion.value} motion, {frames} frame sets at 60 fps "
                "(regenerate with scripts/make-sample-data)",
            ),
        )
