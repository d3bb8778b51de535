"""Joint centres from a finger's labelled markers (thesis 4.4, solved exactly).

The glove puts each marker at ``joint centre + (joint radius + marker radius) * n``
where ``n`` is the dorsal unit normal of the joint (:mod:`handle_app.core.hand.skeleton`):
perpendicular to the bisector of the incoming and outgoing bone and to the finger's
flexion axis; at the fingertip perpendicular to the distal bone; at the thumb's CMC
perpendicular to the metacarpal. Thesis 4.4 approximates the centres by turning a
frame at the *markers* by half the marker chain's angle. Here the relation is inverted
exactly with a fixed-point iteration: start from the thesis's approximation, compute
the bones from the current centres, the normals from the bones, the centres from the
markers and normals, and repeat until the centres move less than 1e-6 mm (the offsets
are small against the bones, so this converges in a few steps).

The flexion axis ``a`` of a finger is the normal of the plane its markers lie in: all
four for index to little (the finger is planar and every normal lies in its plane),
the MCP, IP and tip markers for the thumb (its CMC marker is off that plane when the
MCP is abducted). It is oriented so positive flexion turns a bone palmar (about
``+a``): for index to little towards the base frame's +Y (radial), for the thumb by
its bend (thesis 4.2.1 constraint 2: the thumb MCP is always flexed) or, nearly straight,
by the prior axis. A chain too short or too straight for a plane (its markers less than
``min_plane_spread`` mm off a line) uses the prior axis: base +Y (fingers) or the
thumb's neutral flexion axis, made perpendicular to the chain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.pose import rotation_x, rotation_y, rotation_z
from handle_app.core.hand.skeleton import THUMB_BASE_DEG
from handle_app.core.hand.vec3 import Vec3, add, cross, dot, norm, rows, scale, sub, unit, vec3

MAX_ITERATIONS = 100
CONVERGED_MM = 1e-6


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def neutral_thumb_axis_base() -> np.ndarray:
    """(3,) the thumb's flexion axis with every joint at zero, base frame (the prior).

    The thumb frame at the CMC of :mod:`handle_app.core.hand.skeleton` (yaw 30, palmar
    pitch 10, roll -45 degrees): its Y axis.
    """
    yaw, pitch, roll = np.radians(THUMB_BASE_DEG)
    return (rotation_z(yaw) @ rotation_y(pitch) @ rotation_x(roll))[:, 1]


@dataclass(frozen=True, eq=False)
class FingerCentres:
    """The approximated joint centres of one finger's labelled prefix.

    Attributes:
        finger: the finger.
        centres: (m, 3) mm, reference frame, wrist outwards (``Finger.marker_joints[:m]``).
        axis: (3,) unit flexion axis used.
        axis_from_plane: whether the axis was fitted to the markers (else the prior).
        iterations: fixed-point iterations until convergence.
    """

    finger: Finger
    centres: np.ndarray
    axis: np.ndarray
    axis_from_plane: bool
    iterations: int


def flexion_axis(
    finger: Finger,
    markers: np.ndarray,
    ru_centre: np.ndarray,
    base2ref: np.ndarray,
    *,
    min_plane_spread: float = 1.5,
    thumb_prior_base: np.ndarray | None = None,
) -> tuple[np.ndarray, bool]:
    """(3,) unit flexion axis of the finger, reference frame, and whether it was fitted.

    ``markers`` is (m, 3), wrist outwards; see the module doc for the rule.
    """
    m = np.asarray(markers, dtype=np.float64).reshape(-1, 3)
    R = base2ref[:3, :3]
    points = rows(m)  # a few 3-vectors: plain floats (vec3) beat numpy calls
    if finger is Finger.THUMB:
        prior_base = neutral_thumb_axis_base() if thumb_prior_base is None else thumb_prior_base
        prior = vec3(R @ _unit(np.asarray(prior_base, dtype=np.float64)))
        plane_points = points[1:] if len(points) == 4 else points
    else:
        prior = vec3(R[:, 1])
        plane_points = points
    direction = unit(sub(points[-1], vec3(np.asarray(ru_centre, dtype=np.float64).reshape(3))))
    if len(plane_points) >= 3:
        k = len(plane_points)
        mean = vec3(sum(c) / k for c in zip(*plane_points, strict=True))
        _, s, vt = np.linalg.svd(np.array([sub(p, mean) for p in plane_points]))
        spread = float(s[1]) / math.sqrt(k)
        if spread >= min_plane_spread:
            axis = vt[2]
            axis_v = vec3(axis)
            sign = dot(axis_v, prior)
            if finger is Finger.THUMB:
                segments = [sub(b, a) for a, b in pairwise(plane_points)]
                bend = sum(dot(cross(unit(u), unit(v)), axis_v) for u, v in pairwise(segments))
                if abs(bend) > 0.1:
                    sign = bend
            return (axis if sign >= 0.0 else -axis), True
    return np.array(unit(sub(prior, scale(direction, dot(prior, direction))))), False


def _normals(finger: Finger, centres: list[Vec3], root: Vec3, axis: Vec3) -> list[Vec3]:
    """The m dorsal unit normals at the m ``centres`` (skeleton's rule), for the current centres.

    At joint ``k`` the normal is ``direction x axis``, the direction the bisector of
    the incoming and outgoing bone; the fingertip and a chain's last centre (no
    outgoing bone known) use the incoming bone, the thumb's CMC its outgoing bone (the
    metacarpal). Plain floats (:mod:`~handle_app.core.hand.vec3`): this runs a few
    dozen times per frame set on at most five vectors.
    """
    m = len(centres)
    chain = [root, *centres]
    bones = [unit(sub(chain[k + 1], chain[k])) for k in range(m)]  # bone k arrives at centre k
    out: list[Vec3] = []
    for k in range(m):
        u_in = bones[k]
        u_out = bones[k + 1] if k + 1 < m else None
        if k == 3:  # the fingertip
            direction = u_in
        elif finger is Finger.THUMB and k == 0:
            direction = u_out if u_out is not None else u_in
        else:
            direction = u_in if u_out is None else unit(add(u_in, u_out))
        out.append(unit(cross(direction, axis)))
    return out


def finger_joint_centres(
    finger: Finger,
    markers: np.ndarray,
    offsets: np.ndarray,
    ru_centre: np.ndarray,
    base2ref: np.ndarray,
    *,
    min_plane_spread: float = 1.5,
    thumb_prior_base: np.ndarray | None = None,
) -> FingerCentres:
    """Joint centres of the finger's labelled prefix (module doc).

    Args:
        finger: the finger.
        markers: (m, 3) labelled marker centres, mm, reference frame, wrist outwards
            (1 <= m <= 4; a prefix of ``Finger.marker_joints``).
        offsets: (4,) marker-to-centre distances (``assignment.marker_offsets``).
        ru_centre: (3,) RU joint centre.
        base2ref: (4, 4) base frame.

    Where the chain ends before the tip, the last joint's outgoing bone is unknown and
    taken as straight on (its centre is then off by up to ``offset * sin(flexion/2)``).
    """
    m = np.asarray(markers, dtype=np.float64).reshape(-1, 3)
    root = np.asarray(ru_centre, dtype=np.float64).reshape(3)
    if not 1 <= len(m) <= 4:
        raise ValueError(f"{finger.value}: {len(m)} markers; a chain has 1 to 4")
    r = np.asarray(offsets, dtype=np.float64)[: len(m)]
    axis, fitted = flexion_axis(
        finger, m, root, base2ref, min_plane_spread=min_plane_spread, thumb_prior_base=thumb_prior_base
    )
    markers_v = rows(m)
    root_v, axis_v = vec3(root), vec3(axis)
    offsets_v = [float(v) for v in r]

    def centres_for(normals: list[Vec3]) -> list[Vec3]:
        return [sub(p, scale(n, o)) for p, n, o in zip(markers_v, normals, offsets_v, strict=True)]

    # thesis 4.4 start: normals from the marker chain itself
    centres = centres_for(_normals(finger, markers_v, root_v, axis_v))
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007
        updated = centres_for(_normals(finger, centres, root_v, axis_v))
        steps = [norm(sub(a, b)) for a, b in zip(updated, centres, strict=True)]
        change = math.inf if any(math.isnan(v) for v in steps) else max(steps)  # NaN never converges
        centres = updated
        if change < CONVERGED_MM:
            break
    return FingerCentres(finger, np.array(centres).reshape(-1, 3), axis, fitted, iterations)


__all__ = ["FingerCentres", "finger_joint_centres", "flexion_axis", "neutral_thumb_axis_base"]
