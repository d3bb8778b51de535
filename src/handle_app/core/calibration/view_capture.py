"""Storing captured checkerboard views in the rig layout that :func:`calibrate_rig` reads.

A capture is one simultaneous frame set (the recorder's snapshot: camera -> JPEG
file); for each stereo pair asked for, the images of the pair's two cameras are
stored as ``DIR/pair_N/cam_M/NNNNNN.jpg`` under one view number, so that equal file
names were taken together. Nothing is ever overwritten.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from handle_app.core.calibration.checkerboard import list_images
from handle_app.core.calibration.rig import pair_folders
from handle_app.core.errors import CalibrationError
from handle_app.core.session.calibration_index import PAIR_CAMERAS


def view_file_name(number: int) -> str:
    """``000012.jpg``: the images of view ``number``, in every folder of its pairs."""
    return f"{number:06d}.jpg"


def pair_view_counts(directory: Path) -> dict[int, int]:
    """Pair (1, 2) -> views stored for it (images its left camera's folder holds)."""
    counts = {}
    for pair in PAIR_CAMERAS:
        left, _right = pair_folders(Path(directory), pair)
        counts[pair] = len(list_images(left)) if left.is_dir() else 0
    return counts


def next_view_number(directory: Path) -> int:
    """One more than the highest view number stored in any pair folder (0 for none)."""
    numbers = [-1]
    for pair in PAIR_CAMERAS:
        for folder in pair_folders(Path(directory), pair):
            if folder.is_dir():
                numbers += [int(p.stem) for p in folder.glob("*.jpg") if p.stem.isdigit()]
    return max(numbers) + 1


def store_pair_views(directory: Path, images: Mapping[int, Path], pairs: Sequence[int]) -> int:
    """Copy the JPEGs ``images`` (camera -> file) into ``directory`` for ``pairs``; the view number.

    Raises:
        CalibrationError: an unknown pair, a camera of a pair missing from ``images``,
            or a file that cannot be read or written (nothing is left half-stored).
    """
    directory = Path(directory)
    if not pairs:
        raise CalibrationError("no stereo pair chosen to store the view for")
    for pair in pairs:
        if pair not in PAIR_CAMERAS:
            raise CalibrationError(f"stereo pair {pair}: the rig's pairs are 1 and 2")
        missing = [c for c in PAIR_CAMERAS[pair] if c not in images]
        if missing:
            raise CalibrationError(f"pair {pair}: no image of camera {missing[0]} in this capture")
    number = next_view_number(directory)
    name = view_file_name(number)
    written: list[Path] = []
    try:
        data = {c: Path(images[c]).read_bytes() for pair in pairs for c in PAIR_CAMERAS[pair]}
        for pair in pairs:
            for camera, folder in zip(PAIR_CAMERAS[pair], pair_folders(directory, pair), strict=True):
                folder.mkdir(parents=True, exist_ok=True)
                target = folder / name
                with target.open("xb") as handle:
                    written.append(target)
                    handle.write(data[camera])
    except OSError as error:
        for path in written:
            path.unlink(missing_ok=True)
        raise CalibrationError(
            f"{directory}: cannot store the captured view: {error.strerror or error}"
        ) from error
    return number
