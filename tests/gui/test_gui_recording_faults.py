"""The recording tab's fault list and camera-mapping panel."""

from __future__ import annotations

import shutil
from pathlib import Path

from handle_app.core.capture.calibration import DEFAULT_CALIBRATION
from handle_app.core.capture.camera_mapping import CameraMapping, read_camera_mapping
from handle_app.core.capture.faults import CameraFault, FaultKind
from handle_app.core.capture.source import SourceInfo
from handle_app.gui.recording.camera_mapping_panel import CameraMappingPanel
from handle_app.gui.recording.fault_list import FaultList


def test_faults_are_listed_by_camera_and_time_and_updated_when_they_end(qtbot) -> None:
    faults = FaultList()
    qtbot.addWidget(faults)
    stall = CameraFault(
        2, FaultKind.STALL, 1000.0, 2.01, "camera 2 (/dev/video2) delivered no frame for 0.5 s"
    )
    faults.show_faults((stall,))
    assert faults.table.rowCount() == 1
    assert [faults.table.item(0, c).text() for c in range(4)] == ["2", "2.01", "stall", "ongoing"]
    assert "1 ongoing" in faults.title()
    ended = CameraFault(2, FaultKind.STALL, 1000.0, 2.01, stall.message, duration=1.5)
    faults.show_faults((ended,))
    assert faults.table.item(0, 3).text() == "1.50 s" and faults.title() == "Camera faults: 1"
    faults.show_faults(())
    assert faults.table.rowCount() == 0 and faults.title() == "Camera faults: none"


def _infos() -> dict[int, SourceInfo]:
    return {
        c: SourceInfo(
            f"/dev/video{2 * c}",
            stable_name=f"/dev/v4l/by-path/usb-0:{c}-video-index0",
            bus="usb-1",
            driver="ov534",
        )
        for c in (1, 2, 3)
    }


def test_the_mapping_panel_swaps_neighbours_and_saves_with_the_calibration(qtbot, tmp_path: Path) -> None:
    panel = CameraMappingPanel()
    qtbot.addWidget(panel)
    panel.show_sources(_infos(), swappable=True)
    assert "usb-0:2-video-index0" in panel.labels[2].text() and "ov534" in panel.labels[2].text()
    asked: list[CameraMapping] = []
    panel.swap_requested.connect(asked.append)
    panel.swaps[(2, 3)].click()
    (mapping,) = asked
    assert mapping.devices[2].endswith("usb-0:3-video-index0") and mapping.devices[3].endswith(
        "usb-0:2-video-index0"
    )
    folder = tmp_path / "rig"
    shutil.copytree(DEFAULT_CALIBRATION, folder)
    assert panel.save(folder) is not None
    saved = read_camera_mapping(folder)
    assert saved is not None and saved.devices[1].endswith("usb-0:1-video-index0")
    assert panel.saved_mapping(folder) is None  # its cameras are not plugged in here: said so
    assert "camera 1 (/dev/v4l/by-path/usb-0:1-video-index0)" in panel.status.text()
    assert panel.saved_mapping(tmp_path) is None and "no camera mapping is saved" in panel.status.text()


def test_synthetic_cameras_cannot_be_swapped(qtbot) -> None:
    panel = CameraMappingPanel()
    qtbot.addWidget(panel)
    panel.show_sources({c: SourceInfo("synthetic:solid") for c in (1, 2, 3)}, swappable=False)
    assert not panel.swaps[(1, 2)].isEnabled() and not panel.save_button.isEnabled()
    assert panel.swap(1, 2) is None
