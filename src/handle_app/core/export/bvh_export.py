"""BVH (Biovision hierarchy, for Blender and MotionBuilder): the hand as a skeleton.

Hierarchy (lengths in mm, the reference camera's axes at rest)::

    ROOT wrist_ru                 the radioulnar wrist joint; 6 channels
      JOINT thumb_base            at the wrist: turns the thumb's first bone (RU -> CMC)
        JOINT thumb_cmc
          JOINT thumb_mcp
            JOINT thumb_ip
              End Site            the thumb tip
      JOINT index_base            at the wrist: turns the index metacarpal (RU -> MCP)
        JOINT index_mcp
          JOINT index_pip
            JOINT index_dip
              End Site            the index tip
      ... middle, ring, little as index

Each joint's rotation turns the bone that leaves it. **Offsets** are the session's
bone lengths: the median over the session of each bone's measured length (joint
centre to joint centre), or ``hand_dimensions.xml``'s length for a bone never
reconstructed. The **rest pose** (every rotation zero) has the base frame's axes as
the reference frame's, each finger's metacarpal along its median direction in the
base frame and its phalanges straight on.

**Rotations** come from the DH description: a bone's global orientation is the frame
whose X runs along the bone (joint centre to joint centre, as the DH chain's reaching
frames place them) and whose Z is the DH frame's Z axis the bone turns about (its
flexion axis, thesis eq. 4.7); the root's is the base frame (thesis 4.6.1). Each
joint's channel values are its rotation relative to its parent, as Euler angles in
degrees: ``CHANNELS ... Zrotation Yrotation Xrotation``, applied in that order
(``R = Rz(z) Ry(y) Rx(x)``, intrinsic), unwrapped over time. The root also carries
``Xposition Yposition Zposition``: the RU centre in mm.

A fixed skeleton cannot follow a bone whose measured length changes from frame to
frame; the export reports how far the rebuilt joint centres lie from the output's
(:attr:`BvhExport.max_error_mm`). BVH has no missing values: a joint with no data in
a sample holds its last value (its first, at the start), and the side table marks it
``-1`` (filled values ``1``).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from handle_app.core.export.results import BONE_KEYS, SessionResults
from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT
from handle_app.core.session.hand_dimensions import HandDimensions
from handle_app.core.session.trajectories import JOINT_KEYS

ROOT_NAME = f"{WRIST}_{WRIST_JOINT}"
ROOT_CHANNELS = "Xposition Yposition Zposition Zrotation Yrotation Xrotation"
JOINT_CHANNELS = "Zrotation Yrotation Xrotation"
EULER_ORDER = "ZYX"  # scipy: intrinsic, R = Rz Ry Rx, the channel order above


def bvh_joint_names() -> tuple[str, ...]:
    """The 21 BVH joints in channel order: the root, then each finger's base and joints."""
    names = [ROOT_NAME]
    for finger in FINGERS:
        names.append(f"{finger.value}_base")
        names.extend(f"{finger.value}_{joint}" for joint in finger.joints)
    return tuple(names)


BVH_JOINTS = bvh_joint_names()


@dataclass(frozen=True)
class BvhExport:
    """A BVH document and what it could not do.

    Attributes:
        text: the document.
        marks: (n, 21) per joint of :data:`BVH_JOINTS`: 0 from the session, 1 filled,
            -1 no data (held).
        max_error_mm: largest distance between a joint centre rebuilt from the written
            channels and the output's, over every sample where both exist.
        median_error_mm: the median of the same distances.
    """

    text: str
    marks: np.ndarray
    max_error_mm: float
    median_error_mm: float


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _frames(x: np.ndarray, z_hint: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations with X along ``x`` and Z the part of ``z_hint`` normal to it."""
    x = _unit(x)
    z = _unit(z_hint - np.sum(z_hint * x, axis=-1, keepdims=True) * x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def _median_unit(vectors: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """(3,) the normalised component-wise median of the finite rows of (m, 3) ``vectors``."""
    finite = vectors[np.isfinite(vectors).all(axis=1)]
    if len(finite) == 0:
        return fallback
    return _unit(np.median(finite, axis=0))


def _chain_points(finger_index: int) -> list[int]:
    """Columns of :data:`JOINT_KEYS` of RU and the finger's joint centres and tip."""
    finger = FINGERS[finger_index]
    return [JOINT_KEYS.index(f"{WRIST}.{WRIST_JOINT}")] + [
        JOINT_KEYS.index(f"{finger.value}.{joint}") for joint in finger.marker_joints
    ]


def _hold(values: np.ndarray, missing: np.ndarray) -> np.ndarray:
    """``values`` (n, ...) with the samples where (n,) ``missing`` held from the last one
    before (the first one after, at the start); all zeros where nothing exists."""
    if missing.all():
        return np.zeros_like(values)
    index = np.where(~missing, np.arange(len(missing)), -1)
    index = np.maximum.accumulate(index)
    first = int(np.flatnonzero(~missing)[0])
    index[index < 0] = first
    return values[index]


def _write_hierarchy(out: io.StringIO, offsets: np.ndarray) -> None:
    """HIERARCHY section; ``offsets`` (5, 4, 3) per finger the rest offsets of its 4 bones."""
    out.write(f"HIERARCHY\nROOT {ROOT_NAME}\n{{\n\tOFFSET 0.000000 0.000000 0.000000\n")
    out.write(f"\tCHANNELS 6 {ROOT_CHANNELS}\n")
    for f, finger in enumerate(FINGERS):
        names = [f"{finger.value}_base", *(f"{finger.value}_{j}" for j in finger.joints)]
        joint_offsets = [np.zeros(3), *offsets[f, :3]]
        depth = 1
        for name, offset in zip(names, joint_offsets, strict=True):
            tabs = "\t" * depth
            out.write(f"{tabs}JOINT {name}\n{tabs}{{\n")
            out.write(f"{tabs}\tOFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}\n")
            out.write(f"{tabs}\tCHANNELS 3 {JOINT_CHANNELS}\n")
            depth += 1
        tabs = "\t" * depth
        tip = offsets[f, 3]
        out.write(f"{tabs}End Site\n{tabs}{{\n{tabs}\tOFFSET {tip[0]:.6f} {tip[1]:.6f} {tip[2]:.6f}\n")
        out.write(f"{tabs}}}\n")
        for level in range(depth - 1, 0, -1):
            out.write("\t" * level + "}\n")
    out.write("}\n")


def bvh_export(results: SessionResults, dims: HandDimensions) -> BvhExport:
    """The BVH of ``results`` (module doc); ``dims`` gives lengths of bones never measured.

    Raises:
        ValueError: ``results`` were loaded without the kinematics (``kinematics=True``).
    """
    if results.root_rotation is None or results.bone_axes is None:
        raise ValueError("the BVH export needs the kinematics; load the results with kinematics=True")
    n = results.samples
    root_rot = results.root_rotation  # (n, 3, 3) base -> ref
    root_ok = np.isfinite(root_rot).all(axis=(1, 2)) & np.isfinite(results.joints[:, 0]).all(axis=1)
    base2ref_t = np.where(root_ok[:, None, None], root_rot, np.nan).transpose(0, 2, 1)
    joints_filled = results.filled_mask("joints", len(JOINT_KEYS))
    axes_filled = results.filled_mask("bone_axes", len(BONE_KEYS))

    offsets = np.zeros((len(FINGERS), 4, 3))
    global_rot = np.full((n, len(BVH_JOINTS), 3, 3), np.nan)
    global_rot[:, 0] = root_rot
    marks = np.zeros((n, len(BVH_JOINTS)), dtype=np.int8)
    marks[results.filled_mask("root_rotation", 1)[:, 0] | joints_filled[:, 0], 0] = 1
    bone = 0
    for f, finger in enumerate(FINGERS):
        points = results.joints[:, _chain_points(f)]  # (n, 5, 3)
        vectors = points[:, 1:] - points[:, :-1]  # (n, 4, 3) the finger's bones
        lengths = np.linalg.norm(vectors, axis=2)
        in_base = np.einsum("nij,nkj->nki", base2ref_t, vectors)  # (n, 4, 3) base-frame coordinates
        direction = _median_unit(in_base[:, 0] / lengths[:, :1], np.array([1.0, 0.0, 0.0]))
        axes = results.bone_axes[:, bone : bone + 4]  # (n, 4, 3)
        axes_base = np.einsum("nij,nkj->nki", base2ref_t, axes)
        for k, name in enumerate(finger.bones):
            measured = lengths[:, k][np.isfinite(lengths[:, k])]
            length = float(np.median(measured)) if len(measured) else dims.bone_length(finger, name)
            offsets[f, k] = length * direction
            rest_axis = _median_unit(axes_base[:, k], np.array([0.0, 1.0, 0.0]))
            rest = _frames(direction, rest_axis)  # (3, 3)
            now = _frames(vectors[:, k], axes[:, k])  # (n, 3, 3)
            column = 1 + 4 * f + k
            global_rot[:, column] = now @ rest.T
            marks[joints_filled[:, _chain_points(f)[k + 1]] | axes_filled[:, bone + k], column] = 1
        bone += 4

    missing = ~np.isfinite(global_rot).all(axis=(2, 3))  # (n, 21)
    marks[missing] = -1
    for column in range(len(BVH_JOINTS)):
        global_rot[:, column] = _hold(global_rot[:, column], missing[:, column])
    root_position = _hold(results.joints[:, 0], missing[:, 0])
    global_rot[:, missing.all(axis=0)] = np.eye(3)
    parents = [0] + [0 if k == 0 else 1 + 4 * f + k - 1 for f in range(len(FINGERS)) for k in range(4)]
    local = np.einsum("nkji,nkjl->nkil", global_rot[:, parents], global_rot)  # parent^T @ own
    local[:, 0] = global_rot[:, 0]
    from scipy.spatial.transform import Rotation  # noqa: PLC0415  (only a BVH export needs scipy)

    euler = Rotation.from_matrix(local.reshape(-1, 3, 3)).as_euler(EULER_ORDER, degrees=True)
    euler = np.unwrap(euler.reshape(n, len(BVH_JOINTS), 3), period=360.0, axis=0)
    channels = np.concatenate([root_position, euler.reshape(n, -1)], axis=1)  # (n, 66)
    channels = np.round(channels, 6)

    out = io.StringIO()
    _write_hierarchy(out, offsets)
    out.write(f"MOTION\nFrames: {n}\nFrame Time: {1.0 / results.rate:.8f}\n")
    for row in channels.tolist():
        out.write(" ".join(f"{v:.6f}" for v in row))
        out.write("\n")
    max_error, median_error = _reproduction_error(channels, offsets, results, missing)
    return BvhExport(out.getvalue(), marks, max_error, median_error)


def bvh_joint_centres(channels: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(n, 21, 3) RU, then each finger's joint centres and tip, rebuilt from (n, 66) channels.

    ``offsets`` (5, 4, 3) are the rest offsets of each finger's bones (the hierarchy's).
    Order: :data:`JOINT_KEYS`.
    """
    n = len(channels)
    from scipy.spatial.transform import Rotation  # noqa: PLC0415  (only a BVH export needs scipy)

    rotations = Rotation.from_euler(EULER_ORDER, channels[:, 3:].reshape(-1, 3), degrees=True)
    local = rotations.as_matrix().reshape(n, len(BVH_JOINTS), 3, 3)
    out = np.zeros((n, len(JOINT_KEYS), 3))
    root_position = channels[:, :3]
    out[:, JOINT_KEYS.index(f"{WRIST}.{WRIST_JOINT}")] = root_position
    for f in range(len(FINGERS)):
        rotation = local[:, 0]
        position = root_position
        columns = _chain_points(f)
        for k in range(4):
            rotation = rotation @ local[:, 1 + 4 * f + k]
            position = position + rotation @ offsets[f, k]
            out[:, columns[k + 1]] = position
    return out


def _reproduction_error(
    channels: np.ndarray, offsets: np.ndarray, results: SessionResults, missing: np.ndarray
) -> tuple[float, float]:
    rebuilt = bvh_joint_centres(channels, offsets)
    errors = np.linalg.norm(rebuilt - results.joints, axis=2)  # (n, 21)
    posed = np.ones_like(errors, dtype=bool)
    for f in range(len(FINGERS)):
        columns = _chain_points(f)
        for k in range(4):  # a centre is posed only if every joint up the chain had data
            chain = missing[:, [0] + [1 + 4 * f + i for i in range(k + 1)]].any(axis=1)
            posed[:, columns[k + 1]] &= ~chain
    posed[:, 0] &= ~missing[:, 0]
    valid = errors[np.isfinite(errors) & posed]
    if len(valid) == 0:
        return float("nan"), float("nan")
    return float(valid.max()), float(np.median(valid))
