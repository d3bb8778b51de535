"""The exact ground truth of a synthetic session: ``SESSION/ground_truth.json``.

A synthetic session carries, beside the files of the session format, one JSON file
with what was rendered. Readers of the session format ignore it. Layout (version 1):

```json
{
  "format": "handle-ground-truth", "version": 1,
  "motion": "tip-to-tip", "seed": 0, "noise_sigma": 2.0, "fps": 60.0,
  "jpeg_quality": 92, "cameras": [1, 2, 3],
  "variant": {...},                              // the rig variant rendered (variants.py), or null
  "frames": [
    {
      "index": 0, "timestamp": 1765620000.016667,
      "pose": {                                  // hand motions only, else null
        "wrist_position": [x, y, z],             // mm, reference camera (camera 2) frame
        "forearm2ref": [[...], [...], [...]],    // base-frame rotation (not one of the 26 DOF)
        "angles_deg": {"wrist.ru.flexion": 3.2, "index.mcp.abduction": -1.0, ...}
      },
      "base2ref": [[...4x4...]],                 // thesis 4.6.1 base frame, null if none
      "joint_centres": {"wrist.ru": [x, y, z], "index.mcp": [...], "index.tip": [...]},
      "markers": [
        {"finger": "index", "joint": "pip", "color": "blue", "centre": [x, y, z],
         "radius": 3.0,
         "pixel": [[u, v], [u, v], [u, v]],      // projected centre, cameras 1, 2, 3
         "coverage": [1.0, 0.93, 0.0],           // visible fraction of the unoccluded disc
         "visible": [true, true, false],
         "radius_px": [3.1, 3.0, 2.9],           // radius of the unoccluded disc, pixels
         "clean": [true, true, false]}           // seen cleanly (see CLEAN_COVERAGE)
      ],
      "objects": {...}                           // motion-specific truth (rod, board, plate)
    }
  ]
}
```

A marker is seen **cleanly** by a camera when at least ``CLEAN_COVERAGE`` of its
unoccluded disc is visible in that image and its disc does not touch the disc of
another marker of its colour that the camera shows any of (projected centres closer
than the two radii plus ``MERGE_GAP_PX``): segmentation can then find it as a blob of
its own. ``radius_px`` is ``sqrt(area / pi)`` of the unoccluded disc (its image also
beyond the image border). Files without ``clean`` (older ones) read it as coverage of
at least ``CLEAN_COVERAGE`` alone.

Positions are millimetres in the reference camera frame; angles are degrees (as in
the session format's XML). Marker names follow the session format (``finger`` is a
finger or ``wrist``, ``joint`` e.g. ``mcp`` or ``w1``); non-glove spheres (the rod's
two balls) use the finger ``rod`` and joints ``a``/``b``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from handle_app.core.errors import SessionFormatError
from handle_app.core.session.xmlio import write_bytes_atomic

FILE_NAME = "ground_truth.json"
CLEAN_COVERAGE = 0.8
"""The visible fraction of its unoccluded disc from which a marker is seen cleanly."""
MERGE_GAP_PX = 1.0
"""Two same-colour discs closer than this (edge to edge, pixels) merge into one blob."""
FORMAT_NAME = "handle-ground-truth"
FORMAT_VERSION = 1


@dataclass(frozen=True, eq=False)
class MarkerTruth:
    """One sphere's truth in one frame set.

    Attributes:
        centre: (3,) mm, reference frame.
        pixel: (3, 2) projected centre in cameras 1, 2, 3.
        coverage: (3,) visible fraction of the sphere's unoccluded image per camera.
        visible: (3,) visible per camera (see the renderer's VISIBLE_FRACTION).
        radius_px: (3,) radius of the unoccluded disc per camera, pixels.
        clean: (3,) seen cleanly per camera (module doc).
    """

    finger: str
    joint: str
    color: str | None
    centre: np.ndarray
    radius: float
    pixel: np.ndarray
    coverage: np.ndarray
    visible: np.ndarray
    radius_px: np.ndarray = field(default_factory=lambda: np.zeros(3))
    clean: np.ndarray = field(default_factory=lambda: np.zeros(3, dtype=bool))

    @property
    def clean_cameras(self) -> int:
        """How many cameras see the marker cleanly."""
        return int(np.count_nonzero(self.clean))

    @property
    def key(self) -> str:
        """``finger.joint``."""
        return f"{self.finger}.{self.joint}"


@dataclass(eq=False)
class FrameTruth:
    """One frame set's truth.

    Attributes:
        angles_deg: joint angle label (``index.pip.flexion``) -> degrees; empty
            where the frame shows no hand.
        joint_centres: ``finger.joint`` -> (3,) mm.
        base2ref: (4, 4) the thesis's base frame, or None.
        objects: motion-specific truth (JSON-ready).
    """

    index: int
    timestamp: float
    markers: list[MarkerTruth] = field(default_factory=list)
    wrist_position: np.ndarray | None = None
    forearm2ref: np.ndarray | None = None
    angles_deg: dict[str, float] = field(default_factory=dict)
    joint_centres: dict[str, np.ndarray] = field(default_factory=dict)
    base2ref: np.ndarray | None = None
    objects: dict[str, Any] = field(default_factory=dict)

    def marker(self, key: str) -> MarkerTruth:
        """The marker ``finger.joint``."""
        for marker in self.markers:
            if marker.key == key:
                return marker
        raise KeyError(key)


@dataclass(eq=False)
class GroundTruth:
    """A synthetic session's whole truth."""

    motion: str
    seed: int
    noise_sigma: float
    fps: float
    jpeg_quality: int
    frames: list[FrameTruth] = field(default_factory=list)
    variant: dict[str, Any] | None = None


def _list(array: np.ndarray | None) -> Any:
    return None if array is None else np.asarray(array, dtype=np.float64).round(9).tolist()


def _frame_json(frame: FrameTruth) -> dict[str, Any]:
    pose = None
    if frame.wrist_position is not None:
        pose = {
            "wrist_position": _list(frame.wrist_position),
            "forearm2ref": _list(frame.forearm2ref),
            "angles_deg": {k: round(v, 9) for k, v in frame.angles_deg.items()},
        }
    return {
        "index": frame.index,
        "timestamp": round(frame.timestamp, 6),
        "pose": pose,
        "base2ref": _list(frame.base2ref),
        "joint_centres": {k: _list(v) for k, v in frame.joint_centres.items()},
        "markers": [
            {
                "finger": m.finger,
                "joint": m.joint,
                "color": m.color,
                "centre": _list(m.centre),
                "radius": m.radius,
                "pixel": _list(m.pixel),
                "coverage": [round(float(c), 4) for c in m.coverage],
                "visible": [bool(v) for v in m.visible],
                "radius_px": [round(float(r), 4) for r in m.radius_px],
                "clean": [bool(c) for c in m.clean],
            }
            for m in frame.markers
        ],
        "objects": frame.objects,
    }


def ground_truth_bytes(truth: GroundTruth) -> bytes:
    """The JSON document of ``truth``."""
    document = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "motion": truth.motion,
        "seed": truth.seed,
        "noise_sigma": truth.noise_sigma,
        "fps": truth.fps,
        "jpeg_quality": truth.jpeg_quality,
        "cameras": [1, 2, 3],
        "variant": truth.variant,
        "frames": [_frame_json(f) for f in truth.frames],
    }
    return json.dumps(document, separators=(",", ":")).encode("utf-8")


def write_ground_truth(path: Path, truth: GroundTruth) -> None:
    """Write ``truth`` atomically as JSON."""
    write_bytes_atomic(Path(path), ground_truth_bytes(truth))


def _array(value: Any) -> np.ndarray | None:
    return None if value is None else np.asarray(value, dtype=np.float64)


def read_ground_truth(path: Path) -> GroundTruth:
    """Read a ground_truth.json."""
    label = Path(path).name
    try:
        document = json.loads(Path(path).read_bytes())
    except FileNotFoundError:
        raise SessionFormatError(label, "is missing: this is not a synthetic session") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SessionFormatError(label, f"is not valid JSON: {exc}") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT_NAME:
        raise SessionFormatError(label, f"is not a {FORMAT_NAME} file")
    if int(document.get("version", 0)) > FORMAT_VERSION:
        raise SessionFormatError(label, f"version {document['version']} is newer than this reader")
    try:
        frames = []
        for item in document["frames"]:
            pose = item.get("pose")
            frames.append(
                FrameTruth(
                    index=int(item["index"]),
                    timestamp=float(item["timestamp"]),
                    markers=[
                        MarkerTruth(
                            finger=m["finger"],
                            joint=m["joint"],
                            color=m.get("color"),
                            centre=np.asarray(m["centre"], dtype=np.float64),
                            radius=float(m["radius"]),
                            pixel=np.asarray(m["pixel"], dtype=np.float64),
                            coverage=np.asarray(m["coverage"], dtype=np.float64),
                            visible=np.asarray(m["visible"], dtype=bool),
                            radius_px=np.asarray(m.get("radius_px", [0.0, 0.0, 0.0]), dtype=np.float64),
                            clean=np.asarray(
                                m["clean"] if "clean" in m else np.asarray(m["coverage"]) >= CLEAN_COVERAGE,
                                dtype=bool,
                            ),
                        )
                        for m in item["markers"]
                    ],
                    wrist_position=_array(pose["wrist_position"]) if pose else None,
                    forearm2ref=_array(pose["forearm2ref"]) if pose else None,
                    angles_deg={k: float(v) for k, v in pose["angles_deg"].items()} if pose else {},
                    joint_centres={
                        k: np.asarray(v, dtype=np.float64) for k, v in item["joint_centres"].items()
                    },
                    base2ref=_array(item.get("base2ref")),
                    objects=item.get("objects") or {},
                )
            )
        return GroundTruth(
            motion=str(document["motion"]),
            seed=int(document["seed"]),
            noise_sigma=float(document["noise_sigma"]),
            fps=float(document["fps"]),
            jpeg_quality=int(document["jpeg_quality"]),
            frames=frames,
            variant=document.get("variant"),
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise SessionFormatError(label, f"is incomplete or malformed ({exc!r})") from None


def degrees(angles_rad: dict[str, float]) -> dict[str, float]:
    """Label -> radians to label -> degrees."""
    return {k: math.degrees(v) for k, v in angles_rad.items()}


def clean_views(
    colors: Sequence[str | None],
    centres_px: np.ndarray,
    radii_px: np.ndarray,
    visible_samples: np.ndarray,
    coverage: np.ndarray,
) -> np.ndarray:
    """Which markers one camera sees cleanly (module doc).

    Args:
        colors: (m,) each marker's colour name.
        centres_px: (m, 2) projected centres.
        radii_px: (m,) radii of the unoccluded discs.
        visible_samples: (m,) how much of each shows in the image (0: none).
        coverage: (m,) visible fraction of each unoccluded disc.

    Returns:
        (m,) bool.
    """
    clean = (np.asarray(coverage) >= CLEAN_COVERAGE) & (np.asarray(radii_px) > 0)
    shown = np.asarray(visible_samples) > 0
    for i in (int(k) for k in np.flatnonzero(clean)):
        for j in (int(k) for k in np.flatnonzero(shown)):
            if j == i or colors[j] != colors[i]:
                continue
            gap = float(np.linalg.norm(centres_px[i] - centres_px[j])) - radii_px[i] - radii_px[j]
            if gap < MERGE_GAP_PX:
                clean[i] = False
                break
    return clean
