"""A left hand processed as its mirror image, a right hand, and written back as measured.

Biomechanics tools describe a left limb in the right one's conventions by mirroring it
(so that flexion, abduction and their signs mean the same on either side). The hand
stage does the same:

1. the frame set's 3D points are mirrored in the reference frame's YZ plane
   (:data:`MIRROR`: camera X negated; depths, and so the side the cameras see, stay);
2. the mirror image, a right hand, is reconstructed as usual;
3. :func:`left_hand_configuration` maps the result back to the measured hand:

   - markers, unassigned points and joint centres are mirrored back: every position is
     where it was measured, ``w1`` the radial (thumb-side) wrist marker, as the session
     format names them;
   - the base frame: X (normal to the triangle, towards the hand) and Z (``P`` to
     ``w3``, dorsal) mirrored back, ``Y = Z x X`` as the format defines it, so still a
     rotation (thesis 4.6.1: "a right-hand coordinate system", Z dorsal, X towards the
     hand); on a left hand it points ulnar (from ``w1`` to ``w2``);
   - the DH parameters are the mirror image's, unchanged: a left hand's angles mean
     what a right hand's do (flexion palmar positive, abduction radial positive, the
     thumb's away from the palm). Composed with the base frame they place the mirror
     image of the hand in the base frame's XZ plane (through the RU centre): a reader
     wanting the left hand's joint centres from them negates their base-frame Y (or
     reads ``<joint_centers>``, which are the measured ones);
   - ``<hand>left</hand>`` is added as the last child of ``<hand_configuration>``: the
     format lets readers ignore elements they do not know, so they read everything
     else as before. A right hand's file has no ``<hand>`` and is what it always was.

:func:`handedness_of` reads it back. A fixture measured on a left hand
(:func:`left_hand_fixture`) is given in its own base frame, as the format says: ``w1``
on its -Y.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from lxml import etree

from handle_app.core.hand.anatomy import Handedness
from handle_app.core.session.hand_dimensions import MeasuredFixture
from handle_app.core.session.output import BaseFrame, HandConfiguration, LabelledPoint
from handle_app.core.session.xmlio import XmlExtras
from handle_app.core.stereo.points import MarkerPoint

MIRROR = np.diag([-1.0, 1.0, 1.0])
"""(3, 3) the reflection, reference frame, that turns a left hand into a right one (and back)."""
HAND_ELEMENT = "hand"
"""The output's element that names a left hand (``<hand>left</hand>``)."""


def _mirrored(position: np.ndarray) -> np.ndarray:
    p = np.asarray(position, dtype=np.float64)
    return np.array([-p[0], p[1], p[2]])


def mirrored_points(points: list[MarkerPoint]) -> list[MarkerPoint]:
    """``points`` with their positions mirrored by :data:`MIRROR` (everything else kept)."""
    return [dataclasses.replace(p, position=_mirrored(p.position)) for p in points]


def _hand_extras(extras: XmlExtras, hand: Handedness) -> XmlExtras:
    element = etree.Element(HAND_ELEMENT)
    element.text = hand.value
    return XmlExtras(extras.attributes, (*extras.children, etree.tostring(element)))


def left_hand_configuration(mirror_image: HandConfiguration) -> HandConfiguration:
    """The left hand whose ``mirror_image`` (the configuration of the mirrored points) was
    reconstructed: positions and the base frame mirrored back, the DH parameters kept,
    ``<hand>left</hand>`` added (module doc)."""

    def points(items: list[LabelledPoint]) -> list[LabelledPoint]:
        return [dataclasses.replace(p, position=_mirrored(p.position)) for p in items]

    base = mirror_image.base_frame
    if base is not None:
        x, z = _mirrored(base.x_axis), _mirrored(base.z_axis)
        base = BaseFrame(
            origin=_mirrored(base.origin), x_axis=x, y_axis=np.cross(z, x), z_axis=z, extras=base.extras
        )
    return dataclasses.replace(
        mirror_image,
        base_frame=base,
        markers=points(mirror_image.markers),
        unassigned=[_mirrored(p) for p in mirror_image.unassigned],
        joint_centres=points(mirror_image.joint_centres),
        extras=_hand_extras(mirror_image.extras, Handedness.LEFT),
    )


def left_hand_fixture(mirror_image: MeasuredFixture) -> MeasuredFixture:
    """The fixture measured on a left hand from its ``mirror_image``'s labelled markers
    (``w1`` on +Y): the same triangle in the left hand's base frame, every y negated."""
    markers = {name: (x, -y, z) for name, (x, y, z) in mirror_image.markers.items()}
    return dataclasses.replace(mirror_image, markers=markers)


def handedness_of(config: HandConfiguration) -> Handedness:
    """Which hand an output file describes: ``<hand>`` where it has one, else right (the
    session format's hand)."""
    for child in config.extras.children:
        element = etree.fromstring(child)
        if element.tag == HAND_ELEMENT and (element.text or "").strip() in {h.value for h in Handedness}:
            return Handedness((element.text or "").strip())
    return Handedness.RIGHT


__all__ = [
    "HAND_ELEMENT",
    "MIRROR",
    "handedness_of",
    "left_hand_configuration",
    "left_hand_fixture",
    "mirrored_points",
]
