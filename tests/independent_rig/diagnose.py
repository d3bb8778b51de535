"""Where the markers of an independent-rig session are lost: per camera, the image stage's
verdict on each marker that camera sees cleanly (found as a blob of its colour, refused and why,
or not segmented at all), and which markers the stereo stage turned into points.

Unlike ``evaluate.py`` (outputs only), this calls processing's own stages (the version installed
in this ``.venv``), to name the stage that loses a marker.
Run: ``PYTHONPATH=tests .venv/bin/python -m independent_rig.diagnose SESSION [FRAME ...]``.
"""

from __future__ import annotations

import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

from handle_app.core.imaging.segmentation import ImagingParameters
from handle_app.core.pipeline.image_stage import FrameStage, ImageTask
from handle_app.core.session.session import Session
from independent_rig.evaluate import CLEAN
from independent_rig.hand import FINGER_MARKER_DIAMETER, WRIST_MARKER_DIAMETER
from independent_rig.rig import Sensor, thesis_rig
from independent_rig.session_writer import COLORS, TRUTH_FILE, WRIST_COLOR

DETAILS: list[str] = []
"""One line per refused marker of the last :func:`diagnose` run."""


def diagnose(folder: Path, frames: list[int] | None = None) -> Counter[str]:
    """Counts of (marker kind, camera, verdict) over the frame sets."""
    truth = json.loads((folder / TRUTH_FILE).read_text())
    rig = thesis_rig(Sensor(truth["scenario"]["sensor"]))
    session = Session.open(folder)
    stage = FrameStage.create(session.calibration, ImagingParameters(), keep_detections=True)
    verdicts: Counter[str] = Counter()
    for fr in truth["frames"]:
        if frames and fr["index"] not in frames:
            continue
        images = {c: (str(folder / f"cam_{c}" / f"{fr['index']:06d}.jpg"), f"cam_{c}") for c in (1, 2, 3)}
        result = stage.run(ImageTask(fr["index"], images))
        assert result.detections is not None
        points = (
            np.array([p.position for p in result.stereo.points]) if result.stereo.points else np.zeros((0, 3))
        )
        for m in fr["markers"]:
            kind = "wrist" if m["finger"] == "wrist" else "finger"
            color = WRIST_COLOR if kind == "wrist" else COLORS[m["finger"]]
            diameter = WRIST_MARKER_DIAMETER if kind == "wrist" else FINGER_MARKER_DIAMETER
            xyz = np.array(m["xyz"])
            clean = 0
            for c, cam in enumerate(rig.cameras):
                if not (m["in_image"][c] and m["unoccluded"][c] >= CLEAN):
                    continue
                clean += 1
                pc = cam.to_cam(xyz[None])
                uv = cam.project(pc)[0]
                r_px = cam.K[0, 0] * diameter / 2.0 / pc[0, 2]
                det = result.detections[c + 1]
                blobs = det.blobs.get(color, [])
                near = [b for b in blobs if np.linalg.norm(b.centroid - uv) <= max(1.5, 0.6 * r_px)]
                if near:
                    b = near[0]
                    same = b.kind.value in (kind, "undecided")  # undecided: told by its depth later
                    verdict = "found" if same else f"found as {b.kind.value}"
                    verdict += "" if same else f" (area {b.area:.0f}, expected {np.pi * r_px**2:.0f})"
                else:
                    rej = [
                        r
                        for r in det.rejected
                        if r.color == color
                        and np.hypot(r.centroid[0] - uv[0], r.centroid[1] - uv[1]) <= r_px + 4
                    ]
                    merged = any(np.linalg.norm(b.centroid - uv) <= r_px * 2.5 for b in blobs)
                    if rej:
                        verdict = "refused: " + rej[0].reason.split(":")[0][:60]
                        r = rej[0]
                        DETAILS.append(
                            f"frame {fr['index']} cam{c + 1} {m['finger']}.{m['joint']}: {r.reason} "
                            f"(area {r.area:.0f}, ecc {r.eccentricity:.2f}, expected {np.pi * r_px**2:.0f})"
                        )
                    elif merged:
                        verdict = "in a blob centred off it (merged?)"
                    else:
                        verdict = "not segmented"
                verdicts[f"{kind} cam{c + 1} {verdict}"] += 1
            if clean >= 2:
                has_point = len(points) and np.min(np.linalg.norm(points - xyz, axis=1)) <= 5.0
                verdicts[f"{kind} (>=2 cams clean) {'3D point' if has_point else 'no 3D point'}"] += 1
    return verdicts


def main(argv: list[str]) -> int:
    folder = Path(argv[0])
    frames = [int(a) for a in argv[1:]] or None
    for key, n in sorted(diagnose(folder, frames).items()):
        print(f"{n:5d}  {key}")
    print("\n".join(DETAILS[:40]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
