"""Make a long session for benchmarks from a short one, by hard-linking its images."""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from handle_app.core.session import FrameRecord, Session, frame_file_name


def long_session(source: Path, target: Path, frame_sets: int) -> Session:
    """Copy ``source`` to ``target`` and extend it to ``frame_sets`` frame sets.

    Frame set ``i`` shows the images of the source's frame set ``i % n``; its files
    are hard links (a copy where links are not possible), named by ``i`` as the
    format wants, with timestamps continuing at the source's rate.
    """
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("output", ".output-*", "ground_truth.json"))
    session = Session.open(target)
    for camera_id, frames in session.frames.items():
        originals = list(frames.frames)
        period = (originals[-1].timestamp - originals[0].timestamp) / max(len(originals) - 1, 1)
        folder = session.camera_folder(camera_id)
        records = []
        for index in range(frame_sets):
            original = originals[index % len(originals)]
            name = frame_file_name(index)
            if index >= len(originals):
                try:
                    os.link(folder / original.file, folder / name)
                except OSError:
                    shutil.copyfile(folder / original.file, folder / name)
            records.append(FrameRecord(index, name, originals[0].timestamp + index * period, index))
        frames.frames = records
    session.save()
    return Session.open(target)


def replicate_outputs(source: Session, target: Session) -> int:
    """Give ``target`` (made by :func:`long_session` from ``source``) processed results.

    Frame set ``i`` gets the source's output of frame set ``i % n`` with its own frame
    number and timestamp, as if processing had written it. Returns the files written.
    """
    originals = sorted(source.output_folder.glob("*.xml"))
    if not originals:
        raise SystemExit(f"{source.path}: is not processed; run `handle-app process` on it first")
    texts = [path.read_bytes() for path in originals]
    header = re.compile(rb'<hand_configuration frame="\d+" timestamp="[^"]*"')
    target.output_folder.mkdir(exist_ok=True)
    written = 0
    for frame_set in target.frame_sets():
        text = texts[frame_set.index % len(texts)]
        stamp = f'<hand_configuration frame="{frame_set.index}" timestamp="{frame_set.timestamp:.6f}"'
        (target.output_path(frame_set.index)).write_bytes(header.sub(stamp.encode(), text, count=1))
        written += 1
    return written
