"""Forward kinematics of the hand's DH chains (the inverse of :mod:`handle_app.core.hand.dh`).

``frame_1`` (the wrist) follows the base frame; each finger's chain follows ``frame_1``.
Which joint a frame's origin lies on is given by tables 4.10/4.11
(:data:`handle_app.core.hand.dh.FINGER_FRAMES` / ``THUMB_FRAMES``): a frame that
*reaches* a joint ends on it; an *aiming* frame (first DOF of a 2-DOF joint) stays on
the previous one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handle_app.core.errors import ProcessingError
from handle_app.core.hand.anatomy import WRIST, WRIST_JOINT, Finger
from handle_app.core.hand.dh import FrameKind, frame_specs
from handle_app.core.session.output import BaseFrame, DHFrame, dh_matrices

JointName = tuple[str, str]
"""(finger name or ``wrist``, joint name): ``("index", "pip")``, ``("wrist", "ru")``."""


def _base2ref(base_frame: BaseFrame | np.ndarray) -> np.ndarray:
    if isinstance(base_frame, BaseFrame):
        return base_frame.base2ref
    T = np.asarray(base_frame, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"base frame must be (4, 4), is {T.shape}")
    return T


def frame1_to_ref(base_frame: BaseFrame | np.ndarray, wrist_chain: list[DHFrame]) -> np.ndarray:
    """(4, 4) pose of the wrist's ``frame_1`` in the reference frame."""
    if len(wrist_chain) != 1 or wrist_chain[0].number != 1:
        numbers = ", ".join(f"frame_{f.number}" for f in wrist_chain) or "none"
        raise ProcessingError(f"the wrist's DH chain must be exactly frame_1, has {numbers}")
    return _base2ref(base_frame) @ wrist_chain[0].matrix()


def chain_poses(
    finger: Finger, frame1: np.ndarray, chain: list[DHFrame], matrices: np.ndarray | None = None
) -> list[np.ndarray]:
    """(4, 4) pose in the reference frame of every frame of the finger's ``chain``
    (``matrices``: the chain's (n, 4, 4) :func:`dh_matrices` where the caller has them)."""
    specs = frame_specs(finger)
    if len(chain) > len(specs):
        raise ProcessingError(f"{finger.value}: DH chain has {len(chain)} frames, table allows {len(specs)}")
    for spec, frame in zip(specs, chain, strict=False):
        if frame.number != spec.number:
            raise ProcessingError(
                f"{finger.value}: DH chain has frame_{frame.number} where frame_{spec.number} belongs; "
                f"a chain starts at frame_2 and its frames are consecutive"
            )
    T = np.asarray(frame1, dtype=np.float64)
    poses = []
    for matrix in dh_matrices(chain) if matrices is None else matrices:
        T = T @ matrix
        poses.append(T)
    return poses


@dataclass(frozen=True, eq=False)
class HandKinematics:
    """The forward kinematics of one configuration, each pose computed once.

    Attributes:
        frame1: (4, 4) pose of the wrist's ``frame_1`` in the reference frame; None
            without a wrist chain (then ``poses`` is empty).
        poses: finger -> the (4, 4) reference-frame pose of every frame of its chain
            (:func:`chain_poses`), for each finger with a non-empty chain.
        centres: (finger, joint) -> (3,) mm, ref frame (:func:`joint_centres_from_dh`).
    """

    frame1: np.ndarray | None
    poses: dict[Finger, list[np.ndarray]]
    centres: dict[JointName, np.ndarray]


def hand_kinematics(
    base_frame: BaseFrame | np.ndarray,
    wrist_chain: list[DHFrame],
    chains: dict[Finger, list[DHFrame]],
) -> HandKinematics:
    """Every chain's poses and the joint centres they reach (:func:`joint_centres_from_dh`).

    Raises:
        ProcessingError: a chain that does not follow tables 4.9-4.11.
    """
    base2ref = _base2ref(base_frame)
    centres: dict[JointName, np.ndarray] = {(WRIST, WRIST_JOINT): base2ref[:3, 3].copy()}
    if not wrist_chain:
        return HandKinematics(None, {}, centres)
    frame1 = frame1_to_ref(base2ref, wrist_chain)
    all_poses: dict[Finger, list[np.ndarray]] = {}
    matrices = dh_matrices([f for chain in chains.values() for f in chain])  # one array for all chains
    at = 0
    for finger, chain in chains.items():
        if not chain:
            continue
        poses = all_poses[finger] = chain_poses(finger, frame1, chain, matrices[at : at + len(chain)])
        at += len(chain)
        joints = finger.marker_joints
        for spec, pose in zip(frame_specs(finger), poses, strict=False):
            if spec.kind is FrameKind.REACH:
                centres[(finger.value, joints[spec.target])] = pose[:3, 3].copy()
    return HandKinematics(frame1, all_poses, centres)


def joint_centres_from_dh(
    base_frame: BaseFrame | np.ndarray,
    wrist_chain: list[DHFrame],
    chains: dict[Finger, list[DHFrame]],
) -> dict[JointName, np.ndarray]:
    """Joint centres rebuilt from DH parameters: (finger, joint) -> (3,) mm, ref frame.

    Includes ``("wrist", "ru")`` (the base frame's origin) and, per finger, every joint
    its chain reaches. With no wrist chain only the RU centre is returned.

    Raises:
        ProcessingError: a chain that does not follow tables 4.9-4.11.
    """
    return hand_kinematics(base_frame, wrist_chain, chains).centres


__all__ = [
    "HandKinematics",
    "JointName",
    "chain_poses",
    "frame1_to_ref",
    "hand_kinematics",
    "joint_centres_from_dh",
]
