"""Processing on sessions of the independent rig (issue 11's goals), and the rig's own contract:
its files read as the format says (OpenCV reads the stereo files, ``handle-app check`` the rest).
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from independent_rig.evaluate import process_and_score
from independent_rig.rig import thesis_rig
from independent_rig.session_writer import SCENARIOS, write_session

HANDLE_APP = str(Path(sys.executable).parent / "handle-app")
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def flat_session(tmp_path_factory: pytest.TempPathFactory) -> Path:
    scenario = dataclasses.replace(SCENARIOS["vga-600-flat-scalene"], frame_sets=4)
    return write_session(tmp_path_factory.mktemp("independent"), scenario)


def test_stereo_files_read_by_opencv_as_the_rig(flat_session: Path) -> None:
    rig = thesis_rig()
    fs = cv2.FileStorage(str(flat_session / "p2_stereo.xml"), cv2.FILE_STORAGE_READ)
    assert int(fs.getNode("image_width").real()) == 640
    np.testing.assert_allclose(fs.getNode("K_left").mat(), rig.cameras[1].K)
    np.testing.assert_allclose(fs.getNode("T").mat().ravel(), rig.pair2_translation)
    # the pair's transform maps camera 2's frame into camera 3's, as the cameras' poses say
    centre_3 = -fs.getNode("R").mat().T @ fs.getNode("T").mat().ravel()
    assert centre_3[0] == pytest.approx(321.8, abs=1.0)


def test_session_passes_check(flat_session: Path) -> None:
    proc = subprocess.run(
        [HANDLE_APP, "check", str(flat_session)], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.mark.xfail(
    strict=False,
    reason="main e766d22 (2026-12-17), 10 frame sets each: flat 0 % labelled, no base frame (the apex w3 "
    "merges with w1 in camera 2 and the region is refused as too eccentric: '1 wrist marker(s) "
    "reconstructed'); tilted 21 % labelled, 38 % of labels wrong (a base frame from a ghost wrist point). "
    "g-stereo + g-hand merged: flat 100 %; tilted 75 % (frame set 0: no base frame, the three wrist "
    "markers lie on one image row and pair (1,2) leaves w1 and w3 unmatched) (x-rig report)",
)
@pytest.mark.parametrize("name", ["vga-600-flat-scalene", "vga-600-tilted-scalene"])
def test_processing_meets_the_goals(name: str, tmp_path: Path) -> None:
    scenario = dataclasses.replace(SCENARIOS[name], frame_sets=4)
    s = process_and_score(write_session(tmp_path, scenario), HANDLE_APP)
    assert s.exit_code in (0, 1), s.stderr_tail
    assert s.eligible > 0
    assert s.labelled_pct >= 95.0, s
    assert s.wrong_pct <= 1.0, s
    assert s.labelled_invisible == 0, s
