"""What the synthetic rig renders: primitives in the reference camera frame.

Every position is in millimetres in the reference (middle, camera 2) camera frame,
the OpenCV camera frame: X right, Y down, Z forward along the optical axis.
Albedos are linear RGB in [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


@dataclass(frozen=True)
class MarkerId:
    """Which glove marker a sphere is: ``finger`` is a finger name or ``wrist``.

    ``joint`` is ``cmc mcp ip tip`` (thumb), ``mcp pip dip tip`` (other fingers) or
    ``w1 w2 w3`` (wrist fixture), as in the session format.
    """

    finger: str
    joint: str


@dataclass(frozen=True, eq=False)
class Sphere:
    """A sphere; a marker where ``marker`` is set.

    Attributes:
        centre: (3,) mm.
        radius: mm.
        albedo: (3,) linear RGB.
        marker: the glove marker this sphere is, or None for another object.
        color: the marker colour's name (e.g. ``"red"``), where it is a marker.
    """

    centre: np.ndarray
    radius: float
    albedo: np.ndarray
    marker: MarkerId | None = None
    color: str | None = None


@dataclass(frozen=True, eq=False)
class Capsule:
    """A capsule (cylinder with hemispherical caps) from ``p0`` to ``p1``, both (3,) mm."""

    p0: np.ndarray
    p1: np.ndarray
    radius: float
    albedo: np.ndarray


@dataclass(frozen=True, eq=False)
class Box:
    """An oriented box: ``box2ref`` (4, 4) maps box coordinates to the reference frame.

    The box spans ``-half_extents .. +half_extents`` (3,) mm in its own frame.
    """

    box2ref: np.ndarray
    half_extents: np.ndarray
    albedo: np.ndarray


class QuadTexture(Enum):
    """How a quad is coloured."""

    UNIFORM = "uniform"
    CHECKERBOARD = "checkerboard"


@dataclass(frozen=True, eq=False)
class Quad:
    """A flat rectangle in the XY plane of its own frame, lit on both sides.

    Attributes:
        quad2ref: (4, 4) maps quad coordinates to the reference frame; the quad spans
            ``0 .. size[0]`` in X and ``0 .. size[1]`` in Y.
        size: (width, height) mm.
        texture: uniform ``albedo``, or a checkerboard of ``square`` mm squares whose
            square (0, 0) is ``albedo`` and the others alternate with ``albedo_alt``.
    """

    quad2ref: np.ndarray
    size: tuple[float, float]
    albedo: np.ndarray
    texture: QuadTexture = QuadTexture.UNIFORM
    square: float = 0.0
    albedo_alt: np.ndarray = field(default_factory=lambda: np.ones(3))


def _unit(vector: list[float]) -> np.ndarray:
    array = np.asarray(vector, dtype=np.float64)
    return array / np.linalg.norm(array)


@dataclass(frozen=True)
class Light:
    """A further directional light (see :class:`Lighting`).

    Attributes:
        direction: (3,) unit vector pointing from the scene towards the light.
        intensity: diffuse intensity.
        color: (3,) linear-RGB tint of the light (1, 1, 1 is white).
    """

    direction: np.ndarray
    intensity: float
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)


WHITE_LIGHT = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Lighting:
    """A directional light plus ambient light, optionally tinted, plus further lights.

    The default is mostly diffuse, like the daylight of the thesis's lab (5.1.4): a
    strong directional light would darken one side of every marker below the value
    threshold and pull its centroid towards the light. A surface of albedo ``a`` whose
    normal makes Lambert factors ``lambert_k`` with the lights shows
    ``a * (ambient * ambient_color + intensity * color * lambert_0 + sum_k ...)``.

    Attributes:
        direction: (3,) unit vector pointing from the scene towards the light.
        intensity: diffuse intensity.
        ambient: ambient intensity.
        color: (3,) linear-RGB tint of the directional light.
        ambient_color: (3,) linear-RGB tint of the ambient light.
        extra: further directional lights.
    """

    direction: np.ndarray = field(default_factory=lambda: _unit([0.3, -0.8, -0.5]))
    intensity: float = 0.5
    ambient: float = 0.55
    color: tuple[float, float, float] = WHITE_LIGHT
    ambient_color: tuple[float, float, float] = WHITE_LIGHT
    extra: tuple[Light, ...] = ()

    @property
    def is_plain(self) -> bool:
        """White light and no further lights (the renderer's fast path)."""
        return self.color == WHITE_LIGHT and self.ambient_color == WHITE_LIGHT and not self.extra

    def lights(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Every directional light as (3,) direction and (3,) linear-RGB intensity."""
        main = (np.asarray(self.direction, dtype=np.float64), self.intensity * np.asarray(self.color))
        return [main] + [
            (np.asarray(light.direction, dtype=np.float64), light.intensity * np.asarray(light.color))
            for light in self.extra
        ]

    def ambient_rgb(self) -> np.ndarray:
        """(3,) linear-RGB ambient intensity."""
        return self.ambient * np.asarray(self.ambient_color, dtype=np.float64)


@dataclass
class Scene:
    """Everything one frame set shows, in the reference camera frame."""

    spheres: list[Sphere] = field(default_factory=list)
    capsules: list[Capsule] = field(default_factory=list)
    boxes: list[Box] = field(default_factory=list)
    quads: list[Quad] = field(default_factory=list)
    lighting: Lighting = field(default_factory=Lighting)
