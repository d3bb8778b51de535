"""A calibration reports its real steps with progress counts, and stops between them when asked."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from handle_app.core.calibration.checkerboard import BoardSpec, detect_folder
from handle_app.core.calibration.rig import calibrate_rig, pair_folders
from handle_app.core.calibration.stereo_pair import calibrate_pair_folders, pair_units
from handle_app.core.errors import CancelledError
from handle_app.core.progress import Steps

ROOT = Path(__file__).resolve().parents[3]
BOARD_VIEWS = ROOT / "calibration_data" / "checkerboard"
BOARD = BoardSpec(9, 6, 25.0)


class Recorded:
    """The callbacks of one run: every (done, total) and every step named."""

    def __init__(self, *, stop_at: str | None = None) -> None:
        self.counts: list[tuple[int, int]] = []
        self.named: list[str] = []
        self.stop_at = stop_at

    def stop(self) -> bool:
        return self.stop_at is not None and any(self.stop_at in n for n in self.named)


def _steps(recorded: Recorded) -> Steps:
    return Steps(
        "the calibration",
        progress=lambda done, total: recorded.counts.append((done, total)),
        stop_requested=recorded.stop,
        step=recorded.named.append,
    )


def test_a_pair_reports_detection_calibration_and_checks_up_to_its_planned_total() -> None:
    recorded = Recorded()
    left, right = pair_folders(BOARD_VIEWS, 1)
    result = calibrate_pair_folders(left, right, board=BOARD, label="pair 1", steps=_steps(recorded))
    assert result.ok
    views = len(list(left.glob("*.jpg")))
    totals = {total for _done, total in recorded.counts}
    assert totals == {pair_units(views)}  # planned once, at the start
    dones = [done for done, _total in recorded.counts]
    assert dones == sorted(dones) and dones[-1] == pair_units(views)
    usable = views - sum("not found" in d.reason for d in result.dropped)
    assert recorded.named == [
        f"finding the board in pair_1/cam_1 ({views} images)",
        f"finding the board in pair_1/cam_2 ({views} images)",
        f"pair 1: both cameras' intrinsics from {usable} views",
        "pair 1: the pair's rotation and translation",
        "pair 1: joint refinement",
        "pair 1: checks",
    ]


def test_the_rig_plans_both_pairs_and_its_check_at_the_start() -> None:
    recorded = Recorded()
    result = calibrate_rig(BOARD_VIEWS, board=BOARD, steps=_steps(recorded))
    assert result.ok, result.failure()
    first_total = recorded.counts[0][1]
    assert all(total == first_total for _done, total in recorded.counts)
    assert recorded.counts[-1] == (first_total, first_total)
    assert any(n.startswith("pair 2: checks") for n in recorded.named)
    assert recorded.named[-1] == "camera 2 in both pairs: does it agree with itself?"


@pytest.mark.parametrize("stop_at", ["pair_1/cam_2", "pair 1: joint refinement", "pair 2: checks"])
def test_a_cancelled_calibration_stops_at_the_next_step_and_writes_nothing(
    stop_at: str, tmp_path: Path
) -> None:
    folder = tmp_path / "views"
    shutil.copytree(BOARD_VIEWS, folder)
    before = sorted(p.relative_to(folder) for p in folder.rglob("*"))
    recorded = Recorded(stop_at=stop_at)
    with pytest.raises(CancelledError, match="the calibration was cancelled; nothing was written"):
        calibrate_rig(folder, board=BOARD, steps=_steps(recorded))
    assert stop_at in recorded.named[-1]  # the step asked for began; nothing after it ran
    assert sorted(p.relative_to(folder) for p in folder.rglob("*")) == before


def test_detection_stops_between_images() -> None:
    detected: list[int] = []
    steps = Steps(
        progress=lambda done, _total: detected.append(done), stop_requested=lambda: len(detected) > 3
    )
    with pytest.raises(CancelledError):
        detect_folder(BOARD_VIEWS / "pair_1" / "cam_1", BOARD, steps=steps)
    assert detected[-1] == 3  # planned (0), then three images
