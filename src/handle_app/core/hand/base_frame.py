"""The base frame of thesis 4.6.1 from the three labelled wrist-fixture markers.

Conventions: ``../shared/session-format.md`` ("The wrist fixture and the base frame").
"""

from __future__ import annotations

import numpy as np

from handle_app.core.hand.anatomy import WRIST_MARKERS
from handle_app.core.hand.vec3 import add, cross, dot, scale, sub, unit, vec3
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.transforms import rigid


def base_frame_from_fixture(markers: dict[str, np.ndarray], dims: HandDimensions) -> np.ndarray:
    """(4, 4) base2ref rebuilt from labelled wrist markers, as thesis 4.4 and 4.6.1 do.

    The reference point is the foot of the perpendicular from ``w3`` onto ``w1 w2``;
    Z = dorsal towards ``w3``, X normal to the triangle towards the hand, Y = Z x X; the
    origin is moved ``wrist_offset`` along X and ``ru radius + wrist marker radius``
    along -Z to the RU joint centre. (Plain floats: it runs once per frame set, on three
    3-vectors, where numpy's per-call cost is most of the time.)
    """
    w1, w2, w3 = (vec3(np.asarray(markers[n], dtype=np.float64)) for n in WRIST_MARKERS)
    base = unit(sub(w1, w2))
    foot = add(w2, scale(base, dot(sub(w3, w2), base)))
    z = unit(sub(w3, foot))
    x = cross(base, z)
    y = cross(z, x)
    origin = sub(
        add(foot, scale(x, dims.wrist_offset)),
        scale(z, (dims.wrist_diameter + dims.wrist_marker_diameter) / 2.0),
    )
    return rigid(np.array([x, y, z]).T, np.array(origin))
