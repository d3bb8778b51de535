"""Shared fixtures: a small valid session built from the thesis's values; a guard that
no test writes into the bundled samples (``make demo`` may have processed them: the
tests copy them with ``helpers.samples.copy_sample``)."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import cv2
import numpy as np
import pytest

from handle_app.core.session import FrameRecord, Session, frame_file_name, image_census
from helpers.samples import SAMPLES, copy_sample
from helpers.sessions import thesis_calibration

SessionFactory = Callable[..., Session]


def _tree(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder``: relative name -> (size, mtime in ns)."""
    found = {}
    for root, _dirs, names in os.walk(folder):
        for name in names:
            info = os.lstat(os.path.join(root, name))
            found[os.path.relpath(os.path.join(root, name), folder)] = (info.st_size, info.st_mtime_ns)
    return found


@pytest.fixture(scope="session", autouse=True)
def image_headers_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """The image census's cache in the run's temporary folder, not the user's."""
    folder = tmp_path_factory.mktemp("image-headers")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(image_census, "cache_dir", lambda: folder)
        yield folder


@pytest.fixture(scope="session", autouse=True)
def samples_untouched() -> Iterator[None]:
    """Fail the run where a test changed the bundled samples."""
    before = _tree(SAMPLES)
    yield
    after = _tree(SAMPLES)
    changed = sorted(n for n in before.keys() | after.keys() if before.get(n) != after.get(n))
    assert not changed, f"tests changed the bundled samples: {changed[:10]}"


@pytest.fixture
def make_session(tmp_path: Path) -> SessionFactory:
    """Build a valid session of ``frames`` frame sets with tiny real JPEG images."""

    def build(name: str = "session", frames: int = 3) -> Session:
        session = Session.create(tmp_path / name, thesis_calibration(), description="test session")
        image = np.zeros((480, 640, 3), np.uint8)
        ok, jpeg = cv2.imencode(".jpg", image)
        assert ok
        for camera_id, camera_frames in session.frames.items():
            for index in range(frames):
                file = frame_file_name(index)
                (session.camera_folder(camera_id) / file).write_bytes(jpeg.tobytes())
                camera_frames.frames.append(
                    FrameRecord(index, file, 1765620000.0 + (index + 1) / 60.0, sequence=index)
                )
        session.save()
        return session

    return build


@pytest.fixture(scope="session")
def processed_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tip-to-tip sample, all 60 frame sets processed by the pipeline (once per run; for
    the export tests and the readers of output files). Tests must not change it."""
    from handle_app.core.pipeline.runner import ProcessingOptions, process_session

    path = copy_sample("tip-to-tip", tmp_path_factory.mktemp("processed") / "tip")
    process_session(Session.open(path), ProcessingOptions(workers=1))
    return path


@pytest.fixture
def processed(processed_path: Path) -> Session:
    """The processed sample, opened."""
    return Session.open(processed_path)


@pytest.fixture
def processed_copy(processed_path: Path, tmp_path: Path) -> Session:
    """A copy of the processed sample the test may change."""
    target = tmp_path / "tip"
    shutil.copytree(processed_path, target)
    return Session.open(target)


@pytest.fixture(scope="session")
def partly_processed_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The finger-flex sample with frame sets 0-7 of its 60 processed (once per run; for the
    readers and exports of a partly processed session). Tests must not change it."""
    from handle_app.core.pipeline.runner import FrameRange, ProcessingOptions, process_session

    path = copy_sample("finger-flex", tmp_path_factory.mktemp("partly-processed") / "flex")
    process_session(Session.open(path), ProcessingOptions(workers=1, frames=FrameRange(0, 7)))
    return path


@pytest.fixture
def partly_processed_copy(partly_processed_path: Path, tmp_path: Path) -> Path:
    """A copy of the partly processed sample the test may change (modification times kept)."""
    target = tmp_path / "flex"
    shutil.copytree(partly_processed_path, target)
    return target
