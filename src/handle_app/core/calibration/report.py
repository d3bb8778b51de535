"""Plain-text reports of pair and rig calibrations (what the CLI prints, the GUI shows)."""

from __future__ import annotations

import cv2
import numpy as np

from handle_app.core.calibration.rig import RigCalibrationResult
from handle_app.core.calibration.stereo_pair import PairCalibrationResult
from handle_app.core.session.stereo import StereoCalibration


def _camera_lines(name: str, K: np.ndarray, D: np.ndarray, mono_rms: float | None) -> list[str]:
    mono = f", single-camera RMS {mono_rms:.3f} px" if mono_rms is not None else ""
    return [
        f"  {name}: focal length ({K[0, 0]:.3f}, {K[1, 1]:.3f}) px, principal point "
        f"({K[0, 2]:.3f}, {K[1, 2]:.3f}) px{mono}",
        f"  {' ' * len(name)}  distortion k1 {D[0]:+.5f} k2 {D[1]:+.5f} p1 {D[2]:+.5f} p2 {D[3]:+.5f} "
        f"k3 {D[4]:+.5f}",
    ]


def stereo_lines(calibration: StereoCalibration, indent: str = "  ") -> list[str]:
    """Baseline, rotation vector (degrees) and translation of a pair."""
    om = cv2.Rodrigues(calibration.R)[0].ravel()
    T = calibration.T
    return [
        f"{indent}baseline {calibration.baseline:.3f} mm; T ({T[0]:.3f}, {T[1]:.3f}, {T[2]:.3f}) mm; "
        f"rotation vector ({om[0]:.5f}, {om[1]:.5f}, {om[2]:.5f}) rad "
        f"({np.degrees(np.linalg.norm(om)):.3f} deg)",
    ]


def pair_report(result: PairCalibrationResult) -> str:
    """Multi-line report: RMS, per-view errors, dropped views, baseline, intrinsics, checks."""
    lines = [
        f"{result.label}: board {result.board.label}, images {result.image_size[0]}x{result.image_size[1]}"
    ]
    total = len(result.views) + len(result.dropped)
    lines.append(f"  views: {len(result.views)} kept of {total}")
    calibration = result.calibration
    if calibration is not None:
        refined = "joint refinement of intrinsics and extrinsics" if result.refined else "intrinsics fixed"
        lines.append(
            f"  stereo RMS {result.rms:.4f} px ({refined}); epipolar error RMS {result.epipolar_rms:.4f} px, "
            f"max {result.epipolar_max:.4f} px"
        )
        lines += stereo_lines(calibration)
        lines += _camera_lines(
            "left ", calibration.K_left, calibration.D_left, result.left.rms if result.left else None
        )
        lines += _camera_lines(
            "right", calibration.K_right, calibration.D_right, result.right.rms if result.right else None
        )
        lines.append("  per-view reprojection RMS (left / right, px):")
        for view in result.views:
            lines.append(
                f"    {view.index:4d}  {view.left.name} / {view.right.name}: "
                f"{view.left_error:.3f} / {view.right_error:.3f}"
            )
    for message in result.reordered:
        lines.append(f"  re-listed: {message}")
    if result.dropped:
        lines.append("  dropped views:")
        for dropped in result.dropped:
            lines.append(
                f"    {dropped.index:4d}  {dropped.left.name} / {dropped.right.name}: {dropped.reason}"
            )
    for warning in result.warnings:
        lines.append(f"  warning: {warning}")
    for problem in result.problems:
        lines.append(f"  PROBLEM: {problem}")
    lines.append("  result: " + ("passed every check" if result.ok else "FAILED, not written"))
    return "\n".join(lines)


def rig_report(result: RigCalibrationResult) -> str:
    """Both pairs' reports, the middle-camera check and the multiview outcome."""
    parts = [pair_report(result.pairs[pair]) for pair in sorted(result.pairs)]
    lines = ["rig:"]
    if np.all(np.isfinite(result.middle_focal_difference)):
        lines.append(
            f"  camera 2 between the pairs: focal lengths differ by "
            f"{100 * float(result.middle_focal_difference.max()):.3f} %, principal points by "
            f"{result.middle_principal_difference:.2f} px"
        )
    if result.multiview is not None:
        if result.multiview.ok:
            kept = all(result.final.get(p) is result.multiview.pairs.get(p) for p in (1, 2))
            lines.append(
                f"  three-camera refinement: RMS {result.multiview.rms:.4f} px, "
                + ("used for both pairs" if kept else "not used")
            )
            if kept:
                for pair in (1, 2):
                    lines += stereo_lines(result.final[pair], indent=f"  pair {pair}: ")
        else:
            lines.append(f"  three-camera refinement failed: {result.multiview.problem}")
    for warning in result.warnings:
        lines.append(f"  warning: {warning}")
    for problem in result.problems:
        lines.append(f"  PROBLEM: {problem}")
    lines.append("  result: " + ("passed every check" if result.ok else "FAILED, nothing written"))
    return "\n\n".join([*parts, "\n".join(lines)])
