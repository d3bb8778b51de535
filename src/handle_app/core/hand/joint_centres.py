"""Joint centres from a finger's labelled markers (thesis 4.4, solved exactly).

The glove puts each marker at ``joint centre + (joint radius + marker radius) * n``
where ``n`` is the dorsal unit normal of the joint (thesis 4.4):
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
thumb's prior flexion axis (:data:`DEFAULT_THUMB_AXIS_BASE`, or the session's own),
made perpendicular to the chain.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from handle_app.core.hand.anatomy import Finger
from handle_app.core.hand.vec3 import Vec3, cross, dot, rows, scale, sub, unit, vec3

MAX_ITERATIONS = 100
CONVERGED_MM = 1e-6


DEFAULT_THUMB_AXIS_BASE: tuple[float, float, float] = (0.0, math.sqrt(0.5), -math.sqrt(0.5))
"""The prior thumb flexion axis in the base frame until the session gives its own.

Anatomy, not any one hand: with the thumb along the forearm its nail faces half
radially, half dorsally (pronated about 45 degrees against the palm), so its flexion
axis (positive flexion palmar) lies half way between radial +Y and palmar -Z. The hand
stage replaces it by the mean axis fitted where the session's thumb is bent
(:class:`~handle_app.core.hand.tracking.AxisTrack`).
"""


def neutral_thumb_axis_base() -> np.ndarray:
    """(3,) :data:`DEFAULT_THUMB_AXIS_BASE` as an array."""
    return np.array(DEFAULT_THUMB_AXIS_BASE)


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
    axis, fitted = _flexion_axis(
        finger,
        rows(np.asarray(markers, dtype=np.float64)),
        vec3(np.asarray(ru_centre, dtype=np.float64)),
        base2ref,
        min_plane_spread=min_plane_spread,
        thumb_prior_base=thumb_prior_base,
    )
    return np.array(axis), fitted


PlaneFit = tuple[float, Vec3]
"""A plane through markers: the second singular value of their centred (k, 3) matrix
and the unit right singular vector of the smallest (the plane's normal, sign as the
decomposition gives it)."""


def _plane_points(finger: Finger, points: list[Vec3]) -> list[Vec3]:
    """The markers whose plane is the finger's flexion plane (module doc)."""
    if finger is Finger.THUMB and len(points) == 4:
        return points[1:]  # the CMC marker is off the plane of the MCP, IP and tip markers
    return points


def _plane_fits(planes: list[list[Vec3]]) -> list[PlaneFit | None]:
    """The :data:`PlaneFit` of every point list of three or more points (None for
    fewer): one ``np.linalg.svd`` call per number of points for all (a stacked
    decomposition costs about what one does, and gives each the same numbers)."""
    fits: list[PlaneFit | None] = [None] * len(planes)
    by_size: dict[int, list[int]] = {}
    centred: list[list[Vec3]] = []
    for n, plane in enumerate(planes):
        k = len(plane)
        mx, my, mz = (sum(c) / k for c in zip(*plane, strict=True)) if k else (0.0, 0.0, 0.0)
        centred.append([(x - mx, y - my, z - mz) for x, y, z in plane])
        if k >= 3:
            by_size.setdefault(k, []).append(n)
    for members in by_size.values():
        _, s, vt = np.linalg.svd(np.array([centred[n] for n in members]))
        for n, singular, vectors in zip(members, s.tolist(), vt.tolist(), strict=True):
            ax, ay, az = vectors[2]
            fits[n] = (singular[1], (ax, ay, az))
    return fits


def _flexion_axis(
    finger: Finger,
    points: list[Vec3],
    root: Vec3,
    base2ref: np.ndarray,
    *,
    min_plane_spread: float,
    thumb_prior_base: np.ndarray | None,
    fit: PlaneFit | None = None,
) -> tuple[Vec3, bool]:
    """:func:`flexion_axis` of the markers ``points`` and the RU centre ``root`` (a few
    3-vectors: plain floats (vec3) beat numpy calls); ``fit`` is the
    :func:`_plane_fits` of its :func:`_plane_points` where the caller has it."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = base2ref[:3, :3].tolist()
    if finger is Finger.THUMB:
        prior_base = neutral_thumb_axis_base() if thumb_prior_base is None else thumb_prior_base
        ux, uy, uz = unit(vec3(np.asarray(prior_base, dtype=np.float64)))
        prior = (
            r00 * ux + r01 * uy + r02 * uz,
            r10 * ux + r11 * uy + r12 * uz,
            r20 * ux + r21 * uy + r22 * uz,
        )
    else:
        prior = (r01, r11, r21)  # the base frame's Y
    plane_points = _plane_points(finger, points)
    direction = unit(sub(points[-1], root))
    if len(plane_points) >= 3:
        k = len(plane_points)
        second, axis_v = fit if fit is not None else _plane_fits([plane_points])[0]  # type: ignore[misc]
        if second / math.sqrt(k) >= min_plane_spread:  # the markers' spread off a line
            sign = dot(axis_v, prior)
            if finger is Finger.THUMB:
                segments = [sub(b, a) for a, b in pairwise(plane_points)]
                bend = sum(dot(cross(unit(u), unit(v)), axis_v) for u, v in pairwise(segments))
                if abs(bend) > 0.1:
                    sign = bend
            return (axis_v if sign >= 0.0 else scale(axis_v, -1.0)), True
    return unit(sub(prior, scale(direction, dot(prior, direction)))), False


_NAN3: Vec3 = (math.nan, math.nan, math.nan)


def _fixed_point(
    thumb: bool, markers: list[Vec3], offsets: list[float], root: Vec3, axis: Vec3
) -> tuple[list[Vec3], int]:
    """The joint centres of ``markers`` by the module doc's fixed-point iteration, and
    the iterations it took.

    Each step takes the dorsal unit normal at every centre, ``direction x axis`` with
    the direction the bisector of the incoming and outgoing bone (the fingertip and a
    chain's last centre, no outgoing bone known: the incoming bone; the thumb's CMC:
    its outgoing bone, the metacarpal), and puts the centre at ``marker - offset *
    normal``. Written out on plain floats: the iteration runs some thirty steps per
    frame set, and function calls per vector operation were most of its cost.
    """
    m = len(markers)
    ax, ay, az = axis
    # the special directions: which bones make each joint's direction (module doc)
    plan: list[tuple[int, int]] = []  # (incoming bone, outgoing bone or -1)
    for k in range(m):
        if k == 3:
            plan.append((k, -1))
        elif thumb and k == 0:
            plan.append((k + 1 if k + 1 < m else k, -1))
        else:
            plan.append((k, k + 1 if k + 1 < m else -1))

    def step(points: list[Vec3]) -> tuple[list[Vec3], float]:
        """The centres for the normals of ``points`` and how far the farthest moved."""
        # each ``x / length`` below is vec3.unit written out (a zero vector gives NaNs)
        bones: list[Vec3] = []
        px, py, pz = root
        for qx, qy, qz in points:
            x, y, z = qx - px, qy - py, qz - pz
            length = math.sqrt(x * x + y * y + z * z)
            bones.append((x / length, y / length, z / length) if length != 0.0 else _NAN3)
            px, py, pz = qx, qy, qz
        out: list[Vec3] = []
        change = 0.0
        for (first, second), (mx, my, mz), offset, (px, py, pz) in zip(
            plan, markers, offsets, points, strict=True
        ):
            dx, dy, dz = bones[first]
            if second >= 0:
                ox, oy, oz = bones[second]
                x, y, z = dx + ox, dy + oy, dz + oz
                length = math.sqrt(x * x + y * y + z * z)
                dx, dy, dz = (x / length, y / length, z / length) if length != 0.0 else _NAN3
            x, y, z = dy * az - dz * ay, dz * ax - dx * az, dx * ay - dy * ax
            length = math.sqrt(x * x + y * y + z * z)
            nx, ny, nz = (x / length, y / length, z / length) if length != 0.0 else _NAN3
            cx, cy, cz = mx - nx * offset, my - ny * offset, mz - nz * offset
            out.append((cx, cy, cz))
            dx, dy, dz = cx - px, cy - py, cz - pz
            change = _moved(math.sqrt(dx * dx + dy * dy + dz * dz), change)
        return out, change

    advance = _complete_chain_step(thumb, markers, offsets, root, axis) if m == 4 else step
    centres, _ = advance(markers)  # thesis 4.4 start: normals from the marker chain itself
    iterations = 0
    for iterations in range(1, MAX_ITERATIONS + 1):  # noqa: B007
        centres, change = advance(centres)
        if change < CONVERGED_MM:
            break
    return centres, iterations


def _moved(distance: float, change: float) -> float:
    """The largest move so far, ``change``, updated with one centre's ``distance`` (a
    NaN never converges: infinity)."""
    if math.isnan(distance):
        return math.inf
    return distance if distance > change else change


def _complete_chain_step(
    thumb: bool, markers: list[Vec3], offsets: list[float], root: Vec3, axis: Vec3
) -> Callable[[list[Vec3]], tuple[list[Vec3], float]]:
    """:func:`_fixed_point`'s step for four markers, written out (the same operations).

    ``b``: the unit bones arriving at each centre; ``d``: a joint's direction (the
    bisector ``unit(b_in + b_out)``, the CMC of the thumb its outgoing bone, the tip
    its incoming bone); ``n``: the unit normal ``d x axis``. A zero vector's unit is
    NaN, as :func:`~handle_app.core.hand.vec3.unit` makes it.
    """
    ax, ay, az = axis
    rx, ry, rz = root
    (m0x, m0y, m0z), (m1x, m1y, m1z), (m2x, m2y, m2z), (m3x, m3y, m3z) = markers
    o0, o1, o2, o3 = offsets
    sqrt, nan = math.sqrt, math.nan

    def step(points: list[Vec3]) -> tuple[list[Vec3], float]:
        (c0x, c0y, c0z), (c1x, c1y, c1z), (c2x, c2y, c2z), (c3x, c3y, c3z) = points
        # the bones
        x, y, z = c0x - rx, c0y - ry, c0z - rz
        k = sqrt(x * x + y * y + z * z)
        b0x, b0y, b0z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = c1x - c0x, c1y - c0y, c1z - c0z
        k = sqrt(x * x + y * y + z * z)
        b1x, b1y, b1z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = c2x - c1x, c2y - c1y, c2z - c1z
        k = sqrt(x * x + y * y + z * z)
        b2x, b2y, b2z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = c3x - c2x, c3y - c2y, c3z - c2z
        k = sqrt(x * x + y * y + z * z)
        b3x, b3y, b3z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        # the directions: at the thumb's CMC the outgoing bone (the metacarpal), at the
        # tip the incoming one, elsewhere the bisector
        if thumb:
            d0x, d0y, d0z = b1x, b1y, b1z
        else:
            x, y, z = b0x + b1x, b0y + b1y, b0z + b1z
            k = sqrt(x * x + y * y + z * z)
            d0x, d0y, d0z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = b1x + b2x, b1y + b2y, b1z + b2z
        k = sqrt(x * x + y * y + z * z)
        d1x, d1y, d1z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = b2x + b3x, b2y + b3y, b2z + b3z
        k = sqrt(x * x + y * y + z * z)
        d2x, d2y, d2z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        # the normals and centres
        x, y, z = d0y * az - d0z * ay, d0z * ax - d0x * az, d0x * ay - d0y * ax
        k = sqrt(x * x + y * y + z * z)
        n0x, n0y, n0z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = d1y * az - d1z * ay, d1z * ax - d1x * az, d1x * ay - d1y * ax
        k = sqrt(x * x + y * y + z * z)
        n1x, n1y, n1z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = d2y * az - d2z * ay, d2z * ax - d2x * az, d2x * ay - d2y * ax
        k = sqrt(x * x + y * y + z * z)
        n2x, n2y, n2z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        x, y, z = b3y * az - b3z * ay, b3z * ax - b3x * az, b3x * ay - b3y * ax
        k = sqrt(x * x + y * y + z * z)
        n3x, n3y, n3z = (x / k, y / k, z / k) if k != 0.0 else (nan, nan, nan)
        e0 = (m0x - n0x * o0, m0y - n0y * o0, m0z - n0z * o0)
        e1 = (m1x - n1x * o1, m1y - n1y * o1, m1z - n1z * o1)
        e2 = (m2x - n2x * o2, m2y - n2y * o2, m2z - n2z * o2)
        e3 = (m3x - n3x * o3, m3y - n3y * o3, m3z - n3z * o3)
        # the farthest move (a NaN never converges)
        x, y, z = e0[0] - c0x, e0[1] - c0y, e0[2] - c0z
        k0 = sqrt(x * x + y * y + z * z)
        x, y, z = e1[0] - c1x, e1[1] - c1y, e1[2] - c1z
        k1 = sqrt(x * x + y * y + z * z)
        x, y, z = e2[0] - c2x, e2[1] - c2y, e2[2] - c2z
        k2 = sqrt(x * x + y * y + z * z)
        x, y, z = e3[0] - c3x, e3[1] - c3y, e3[2] - c3z
        k3 = sqrt(x * x + y * y + z * z)
        change = math.inf if math.isnan(k0 + k1 + k2 + k3) else max(k0, k1, k2, k3)
        return [e0, e1, e2, e3], change

    return step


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
    return fingers_joint_centres(
        {finger: markers},
        {finger: offsets},
        ru_centre,
        base2ref,
        min_plane_spread=min_plane_spread,
        thumb_prior_base=thumb_prior_base,
    )[finger]


def fingers_joint_centres(
    markers: Mapping[Finger, np.ndarray],
    offsets: Mapping[Finger, np.ndarray],
    ru_centre: np.ndarray,
    base2ref: np.ndarray,
    *,
    min_plane_spread: float = 1.5,
    thumb_prior_base: np.ndarray | None = None,
) -> dict[Finger, FingerCentres]:
    """:func:`finger_joint_centres` of several fingers of one hand at once (their
    plane fits in one decomposition): finger -> its (m, 3) ``markers`` and (4,)
    ``offsets`` in, finger -> its centres out (same order).

    Raises:
        ValueError: a chain of no or more than four markers.
    """
    root = vec3(np.asarray(ru_centre, dtype=np.float64))
    chains: dict[Finger, list[Vec3]] = {}
    for finger, labelled in markers.items():
        chains[finger] = rows(np.asarray(labelled, dtype=np.float64))
        if not 1 <= len(chains[finger]) <= 4:
            raise ValueError(f"{finger.value}: {len(chains[finger])} markers; a chain has 1 to 4")
    fits = _plane_fits([_plane_points(finger, points) for finger, points in chains.items()])
    out: dict[Finger, FingerCentres] = {}
    for (finger, points), fit in zip(chains.items(), fits, strict=True):
        offsets_v: list[float] = np.asarray(offsets[finger], dtype=np.float64)[: len(points)].tolist()
        axis, fitted = _flexion_axis(
            finger,
            points,
            root,
            base2ref,
            min_plane_spread=min_plane_spread,
            thumb_prior_base=thumb_prior_base,
            fit=fit,
        )
        centres, iterations = _fixed_point(finger is Finger.THUMB, points, offsets_v, root, axis)
        out[finger] = FingerCentres(
            finger, np.array(centres).reshape(-1, 3), np.array(axis), fitted, iterations
        )
    return out


__all__ = [
    "DEFAULT_THUMB_AXIS_BASE",
    "FingerCentres",
    "finger_joint_centres",
    "fingers_joint_centres",
    "flexion_axis",
    "neutral_thumb_axis_base",
]
