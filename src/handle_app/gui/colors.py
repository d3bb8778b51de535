"""Display colours of the fingers: the glove's marker colours (sRGB), shared by every view."""

from __future__ import annotations

from handle_app.core.hand.anatomy import WRIST, Finger
from handle_app.core.synth.glove import FINGER_COLORS, WRIST_COLOR, srgb_encode

UNASSIGNED_RGB = (0.85, 0.85, 0.85)
BONE_RGB = (0.78, 0.74, 0.70)


def finger_rgb(finger: str) -> tuple[float, float, float]:
    """(r, g, b) in [0, 1] of ``finger`` (a finger name or ``wrist``; anything else: grey)."""
    if finger == WRIST:
        color = WRIST_COLOR
    elif finger in {f.value for f in Finger}:
        color = FINGER_COLORS[Finger(finger)]
    else:
        return UNASSIGNED_RGB
    r, g, b = (float(c) for c in srgb_encode(color.albedo))
    return (r, g, b)


def short_label(finger: str, name: str) -> str:
    """``I.pip``, ``T.tip``, ``w1``: a marker's label drawn over the images."""
    if finger == WRIST:
        return name
    return f"{finger[:1].upper()}.{name}"
