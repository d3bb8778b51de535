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


def _assert_goals(name: str, out: Path, frame_sets: int = 4) -> None:
    scenario = dataclasses.replace(SCENARIOS[name], frame_sets=frame_sets)
    s = process_and_score(write_session(out, scenario), HANDLE_APP)
    assert s.exit_code in (0, 1), s.stderr_tail
    assert s.eligible > 0
    assert s.labelled_pct >= 95.0, s
    assert s.wrong_pct <= 1.0, s
    assert s.labelled_invisible == 0, s


def test_a_left_hand_meets_the_goals(tmp_path: Path) -> None:
    """The rig's hand mirrored (thumb and w1 on the base frame's -Y). Main 229941e: 30 % labelled,
    51 % of its labels wrong (w1 and w3 swapped, the fingers labelled from a wrong RU centre)."""
    _assert_goals("vga-600-flat-scalene-left", tmp_path)


def test_a_left_fist_scores_as_its_right_twin(tmp_path: Path) -> None:
    """The fist on an isosceles fixture, mirrored, with the same sensor noise: what the right one
    gets (with seed 11, 49 % labelled right, 46 % left, 4 frame sets; main 229941e: no base frame
    and 0 % labelled for the left one)."""
    scores = {}
    for name in ("vga-600-fist-isosceles", "vga-600-fist-isosceles-left"):
        scenario = dataclasses.replace(SCENARIOS[name], frame_sets=4, seed=11)  # the same noise
        scores[name] = process_and_score(write_session(tmp_path, scenario), HANDLE_APP)
    right, left = scores.values()
    assert left.base_frame_found == right.base_frame_found > 0
    assert left.labelled_pct >= right.labelled_pct - 5.0, (left, right)
    assert left.wrong_pct <= 1.0 and left.labelled_invisible == 0, left


def test_flat_hand_meets_the_goals(tmp_path: Path) -> None:
    """Thesis cameras, hand at 600 mm, a scalene fixture of other sides than ours (50, 25.2, 41.6 mm).
    Main d4275d7 failed it (0 % labelled: the fixture triangle was fixed, w1 and w3 merged in
    camera 2); main 97f6438 labels 100 %."""
    _assert_goals("vga-600-flat-scalene", tmp_path)


def test_tilted_hand_meets_the_goals(tmp_path: Path) -> None:
    """The hand pronated 35 degrees and turned 15 (the same fixture). Main 97f6438 failed it: frame
    set 0 had no base frame (the wrist markers on one image row, w1 and w3 merged in camera 3)."""
    _assert_goals("vga-600-tilted-scalene", tmp_path)


def test_fist_meets_the_goals(tmp_path: Path) -> None:
    """A fist (isosceles fixture): its three wrist markers on one image row, camera 1 seeing w2
    behind w3, camera 3 w1 behind w3; the fingers curled, DIPs and tips hidden. Main 229941e:
    39 % labelled, base frame in 5 of 10 frame sets (pair (2, 3) could not match w2; every PIP
    left unlabelled as "2 labellings fit about equally well"); h-labels: 97 %, 10 of 10."""
    _assert_goals("vga-600-fist-isosceles", tmp_path, frame_sets=10)


def test_far_hand_meets_the_goals(tmp_path: Path) -> None:
    """The hand at 880 mm on 640x480 cameras: finger and thumb tips are 3-10 px regions. Main
    e4a21a4: 92 % labelled, tips refused as too small after the two medians (1-3 px left of
    them); h-far: 100 %, segmented without the medians where they wear markers away."""
    _assert_goals("vga-880-flat-scalene", tmp_path, frame_sets=10)


def test_near_pinch_on_sxga_cameras_meets_the_goals(tmp_path: Path) -> None:
    """The pinch at 430 mm on 1280x960 cameras: in frame sets 3 and 4 the index DIP hides the
    tip from camera 2 (79-80 % of it) and camera 3 sees the tip's fragment (11 % of its
    area) or not the DIP. Main d3253f8 labelled the tip in frame set 3, which only camera 1
    sees whole, 1.8 mm off from camera 2's blob of the DIP and the fragment, and lost the
    DIP (99.1 % labelled, one label of a marker not visible); h-visible: 100 %, none."""
    _assert_goals("sxga-430-pinch-isosceles", tmp_path, frame_sets=10)
