"""The exact ground truth of a synthetic session: ``SESSION/ground_truth.json``.

A synthetic session carries, beside the files of the session format, one JSON file
with what was rendered. Readers of the session format ignore it. Layout (version 1):

```json
{
  "format": "handle-ground-truth", "version": 1,
  "motion": "tip-to-tip", "seed": 0, "noise_sigma": 2.0, "fps": 60.0,
  "jpeg_quality": 92, "cameras": [1, 2, 3],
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
         "visible": [true, true, false]}
      ],
      "objects": {...}                           // motion-specific truth (rod, board, plate)
    }
  ]
}
```

Positions are millimetres in the reference camera frame; angles are degrees (as in
the session format's XML). Marker names follow the session format (``finger`` is a
finger or ``wrist``, ``joint`` e.g. ``mcp`` or ``w1``); non-glove spheres (the rod's
two balls) use the finger ``rod`` and joints ``a``/``b``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from handle_app.core.errors import SessionFormatError
from handle_app.core.session.xmlio import write_bytes_atomic

FILE_NAME = "ground_truth.json"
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
    """

    finger: str
    joint: str
    color: str | None
    centre: np.ndarray
    radius: float
    pixel: np.ndarray
    coverage: np.ndarray
    visible: np.ndarray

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
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise SessionFormatError(label, f"is incomplete or malformed ({exc!r})") from None


def degrees(angles_rad: dict[str, float]) -> dict[str, float]:
    """Label -> radians to label -> degrees."""
    return {k: math.degrees(v) for k, v in angles_rad.items()}
