"""The one palette of the application: a colour per finger and per joint, used by every view.

A finger's colour is the hue of its markers' colour in the session's
``color_thresholds.xml`` (core's :meth:`MarkerColor.display_hue`, which the thresholds
tab's swatches show too), at a saturation and value that read well on screen; the joints of a
finger keep near its hue and get lighter and paler from the hand outwards
(the first joint darkest, ``tip`` palest), so a joint has one colour in the plots, the camera overlays and
the 3D view. The wrist (``ru`` and the fixture markers) is the wrist colour's hue,
paler. Without a session (or thresholds that do not give a finger) a fixed hue per
finger stands in.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass, field

from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, Finger
from handle_app.core.session import ColorThresholds, Session
from handle_app.core.session.color_thresholds import HUE_MAX

RGB = tuple[float, float, float]

UNASSIGNED_RGB: RGB = (0.85, 0.85, 0.85)
BONE_RGB: RGB = (0.78, 0.74, 0.70)
DISTANCE_RGB: RGB = (0.35, 0.35, 0.35)
FALLBACK_HUES = {
    Finger.THUMB.value: 0.0,
    Finger.INDEX.value: 55.0,
    Finger.MIDDLE.value: 120.0,
    Finger.RING.value: 210.0,
    Finger.LITTLE.value: 285.0,
    WRIST: 25.0,
}
"""Hues (degrees) where the session gives none."""
SATURATION, VALUE = 0.85, 0.95
WRIST_SATURATION = 0.35
DARKEST, LIGHTEST = 0.45, 1.0
"""Value of a finger's first and last joint."""
PALEST = 0.45
"""Saturation of a finger's last joint (its first has :data:`SATURATION`)."""
HUE_SPREAD = 40.0
"""Degrees the hue turns from a finger's first joint to its last (joints stay apart in plots)."""


def _display_hue(thresholds: ColorThresholds, finger: Finger | None) -> float | None:
    """Degrees: the colour's display hue (core's, on 0-180) of ``finger`` (None: the wrist's), or None."""
    try:
        color = thresholds.wrist_color if finger is None else thresholds.for_finger(finger)
    except KeyError:
        return None
    hue = color.display_hue()
    return None if hue is None else hue * 360.0 / HUE_MAX


def _rgb(hue_deg: float, saturation: float, value: float) -> RGB:
    r, g, b = colorsys.hsv_to_rgb(hue_deg / 360.0, saturation, value)
    return (r, g, b)


@dataclass(frozen=True)
class Palette:
    """Hue per finger name and ``wrist`` (degrees); colours as (r, g, b) in [0, 1]."""

    hues: dict[str, float] = field(default_factory=lambda: dict(FALLBACK_HUES))
    _colors: dict[tuple[str, str | None], RGB] = field(default_factory=dict, compare=False, repr=False)
    """Colours given so far ((finger, None) for a finger's): every frame change asks for the same."""

    @classmethod
    def of_thresholds(cls, thresholds: ColorThresholds | None) -> Palette:
        """The palette of a session's colour thresholds (fallback hues where they give none)."""
        hues = dict(FALLBACK_HUES)
        if thresholds is not None:
            for finger in FINGERS:
                hue = _display_hue(thresholds, finger)
                if hue is not None:
                    hues[finger.value] = hue
            wrist = _display_hue(thresholds, None)
            if wrist is not None:
                hues[WRIST] = wrist
        return cls(hues)

    @classmethod
    def of_session(cls, session: Session | None) -> Palette:
        """The palette of ``session`` (the fallback without one)."""
        return cls.of_thresholds(session.calibration.color_thresholds if session is not None else None)

    def finger(self, finger: str) -> RGB:
        """The colour of ``finger`` (a finger name or ``wrist``; anything else: grey)."""
        key = (finger, None)
        if key not in self._colors:
            self._colors[key] = self._finger(finger)
        return self._colors[key]

    def joint(self, finger: str, name: str) -> RGB:
        """The colour of joint (or marker) ``name`` of ``finger``: the finger's hue, lighter outwards."""
        key = (finger, name)
        if key not in self._colors:
            self._colors[key] = self._joint(finger, name)
        return self._colors[key]

    def _finger(self, finger: str) -> RGB:
        if finger == WRIST:
            return _rgb(self.hues[WRIST], WRIST_SATURATION, VALUE)
        if finger not in self.hues:
            return UNASSIGNED_RGB
        return _rgb(self.hues[finger], SATURATION, VALUE)

    def _joint(self, finger: str, name: str) -> RGB:
        if finger == WRIST or finger not in self.hues:
            return self.finger(finger)
        names = Finger(finger).marker_joints
        if name not in names:
            return self.finger(finger)
        share = names.index(name) / max(len(names) - 1, 1)
        hue = (self.hues[finger] + HUE_SPREAD * (share - 0.5)) % 360.0
        value = DARKEST + (LIGHTEST - DARKEST) * share
        saturation = SATURATION + (PALEST - SATURATION) * share
        return _rgb(hue, saturation, value)

    def joint_key(self, key: str) -> RGB:
        """The colour of joint ``finger.joint`` (``index.pip``, ``wrist.ru``)."""
        finger, _, name = key.partition(".")
        return self.joint(finger, name or WRIST_JOINT)


def short_label(finger: str, name: str) -> str:
    """``I.pip``, ``T.tip``, ``w1``: a marker's label drawn over the images."""
    if finger == WRIST:
        return name
    return f"{finger[:1].upper()}.{name}"
