"""Joint angles and fingertip distances of a reconstructed hand, for analysis and export.

Everything is computed from the DH description (forward kinematics of
:mod:`handle_app.core.hand.kinematics`), so it works on output files read back from
disk, the thesis's included. Angles are degrees, labels :attr:`Dof.label`
(``index.pip.flexion``), signs as :mod:`handle_app.core.hand.pose`: flexion positive
palmar, abduction positive radial (thumb: away from the palm).

Definitions:

- **PIP, DIP** (index to little) and the **thumb IP**: the signed angle between the
  bones meeting at the hinge, about its flexion axis (fingers: ``-Z`` of DH frame 3,
  thesis 4.6.2's MCP flexion axis; thumb: the normal of its MCP-IP-tip plane).
- **MCP** (index to little): the proximal phalanx in the metacarpal's frame: X along
  RU -> MCP, Z the dorsal direction of DH frame 2 made perpendicular to X;
  abduction about Z, then flexion about the abducted flexion axis (the skeleton's
  ``Rz(abduction) Ry(flexion)``).
- **thumb MCP**: the same with the metacarpal CMC -> MCP and the flexion axis fitted to
  the thumb's distal joints: abduction is ``asin(-axis . X)``, exact without knowing the
  metacarpal's roll. A thumb bent less than ``MIN_BEND`` at both joints has no plane to
  fit; its axis is then a prior (``thumb_prior_base``, by default the anatomical
  :data:`~handle_app.core.hand.joint_centres.DEFAULT_THUMB_AXIS_BASE`) in the base
  frame, made perpendicular to the proximal phalanx (the abduction then assumes the
  prior's roll).
- **wrist** (thesis 4.6.2): radioulnar deviation is ``theta_1`` (the middle MCP's yaw in
  the base frame), flexion ``-theta_2`` of the middle finger's chain (its pitch). They
  include the subject's neutral direction of the middle metacarpal (5 degrees of yaw in
  the synthetic hand); pass ``neutral`` (for instance :func:`joint_angles` of a rest
  pose) to measure from a recorded neutral pose instead.
- the **thumb CMC** angles need a neutral frame of the thumb's metacarpal, which the
  markers do not give; they are not reported.

A joint whose bones the chain does not reach is left out of the result.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from handle_app.core.hand.anatomy import FINGERS, WRIST, WRIST_JOINT, Finger
from handle_app.core.hand.joint_centres import neutral_thumb_axis_base
from handle_app.core.hand.kinematics import HandKinematics, hand_kinematics
from handle_app.core.hand.limits import JOINT_DOFS, DofKind
from handle_app.core.session.output import HandConfiguration

MIN_BEND = math.radians(10.0)
"""Thumb bends under this do not define its flexion plane."""


def _unit(v: np.ndarray) -> np.ndarray:
    return v / math.sqrt(v.dot(v))  # np.linalg.norm's own sum, without its dispatch


def _norm(v: np.ndarray) -> float:
    return math.sqrt(v.dot(v))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``np.cross`` of two (3,) vectors, the same products and differences (the same
    bits), without its axis handling (most of its time on 3-vectors)."""
    u0, u1, u2 = u.tolist()
    v0, v1, v2 = v.tolist()
    return np.array((u1 * v2 - u2 * v1, u2 * v0 - u0 * v2, u0 * v1 - u1 * v0))


_LABELS: dict[tuple[Finger | None, str, DofKind], str] = {
    (d.finger, d.joint, d.kind): d.label for d in JOINT_DOFS
}
"""(finger, joint, kind) -> :attr:`Dof.label` of every DOF of the model."""


def _hinge(u_in: np.ndarray, u_out: np.ndarray, axis: np.ndarray) -> float:
    return math.degrees(math.atan2(float(np.dot(_cross(u_in, u_out), axis)), float(np.dot(u_in, u_out))))


def _two_dof(
    x_m: np.ndarray, axis: np.ndarray, z_ref: np.ndarray | None, u1: np.ndarray
) -> tuple[float, float]:
    """(flexion, abduction) in degrees of bone ``u1`` after a 2-DOF joint.

    ``x_m`` is the incoming bone; either ``z_ref`` (a dorsal reference) or, if None, the
    (3,) flexion ``axis`` alone fixes the frame.
    """
    if z_ref is not None:
        z_m = _unit(z_ref - float(np.dot(z_ref, x_m)) * x_m)
        y_m = _cross(z_m, x_m)
        a = axis - float(np.dot(axis, z_m)) * z_m
        w = _unit(_cross(_unit(a), z_m))
    else:
        s = float(np.clip(-np.dot(axis, x_m), -1.0, 1.0))
        c = math.sqrt(max(1.0 - s * s, 1e-12))
        y_m = (axis + s * x_m) / c
        z_m = _cross(x_m, y_m)
        w = c * x_m + s * y_m
    abduction = math.degrees(math.atan2(float(np.dot(w, y_m)), float(np.dot(w, x_m))))
    flexion = math.degrees(math.atan2(-float(np.dot(u1, z_m)), float(np.dot(u1, w))))
    return flexion, abduction


def _kinematics(config: HandConfiguration) -> HandKinematics | None:
    """The configuration's forward kinematics; None without a base frame or wrist chain."""
    if config.base_frame is None or not config.wrist_chain:
        return None
    return hand_kinematics(config.base_frame, config.wrist_chain, config.chains)


def joint_angles(
    config: HandConfiguration,
    *,
    neutral: Mapping[str, float] | None = None,
    thumb_prior_base: np.ndarray | None = None,
) -> dict[str, float]:
    """Joint angles (degrees) of ``config`` by :attr:`Dof.label` (module doc).

    ``neutral`` maps labels to angles subtracted from the result (a recorded neutral
    pose); ``thumb_prior_base`` is the (3,) prior thumb axis in the base frame for a
    nearly straight thumb (default :data:`~handle_app.core.hand.joint_centres.DEFAULT_THUMB_AXIS_BASE`).
    """
    kinematics = _kinematics(config)
    if kinematics is None:
        return {}
    return _joint_angles(config, kinematics, neutral=neutral, thumb_prior_base=thumb_prior_base)


def _joint_angles(
    config: HandConfiguration,
    kinematics: HandKinematics,
    *,
    neutral: Mapping[str, float] | None = None,
    thumb_prior_base: np.ndarray | None = None,
) -> dict[str, float]:
    assert config.base_frame is not None and kinematics.frame1 is not None  # by _kinematics
    prior_base = neutral_thumb_axis_base() if thumb_prior_base is None else np.asarray(thumb_prior_base)
    out: dict[str, float] = {}
    centres = kinematics.centres
    ru = centres[(WRIST, WRIST_JOINT)]
    F, A = DofKind.FLEXION, DofKind.ABDUCTION
    out[_LABELS[(None, WRIST_JOINT, A)]] = math.degrees(config.wrist_chain[0].theta)
    middle = config.chains.get(Finger.MIDDLE, [])
    if middle:
        out[_LABELS[(None, WRIST_JOINT, F)]] = -math.degrees(middle[0].theta)

    for finger in FINGERS:
        chain = config.chains.get(finger, [])
        names = [n for n in finger.marker_joints if (finger.value, n) in centres]
        points = [ru] + [centres[(finger.value, n)] for n in names]
        bones = [_unit(points[k + 1] - points[k]) for k in range(len(points) - 1)]
        if finger is Finger.THUMB:
            if len(bones) < 3:
                continue
            meta, prox = bones[1], bones[2]
            axis: np.ndarray | None = None
            if len(bones) == 4 and _norm(_cross(prox, bones[3])) > math.sin(MIN_BEND):
                axis = _unit(_cross(prox, bones[3]))
            elif _norm(_cross(meta, prox)) > math.sin(MIN_BEND):
                c = _cross(meta, prox)
                axis = _unit(c - float(np.dot(c, prox)) * prox)
            if axis is None:
                # too straight for its plane: the prior thumb axis, made
                # perpendicular to the phalanx
                prior = config.base_frame.base2ref[:3, :3] @ prior_base
                axis = _unit(prior - float(np.dot(prior, prox)) * prox)
            flexion, abduction = _two_dof(meta, axis, None, prox)
            out[_LABELS[(finger, "mcp", F)]] = flexion
            out[_LABELS[(finger, "mcp", A)]] = abduction
            if len(bones) == 4:
                out[_LABELS[(finger, "ip", F)]] = _hinge(prox, bones[3], axis)
            continue
        if len(chain) < 3:
            continue
        poses = kinematics.poses[finger]
        axis = -poses[1][:3, 2]
        flexion, abduction = _two_dof(bones[0], axis, poses[0][:3, 2], bones[1])
        out[_LABELS[(finger, "mcp", F)]] = flexion
        out[_LABELS[(finger, "mcp", A)]] = abduction
        for k, joint in ((2, "pip"), (3, "dip")):
            if len(bones) > k:
                out[_LABELS[(finger, joint, F)]] = _hinge(bones[k - 1], bones[k], axis)
    if neutral:
        out = {label: value - float(neutral.get(label, 0.0)) for label, value in out.items()}
    return out


def fingertip_distances(config: HandConfiguration) -> dict[str, float]:
    """Thumb tip to each fingertip, mm: ``"thumb.tip-index.tip"`` -> distance.

    Only pairs whose chains reach both tips are given.
    """
    kinematics = _kinematics(config)
    return {} if kinematics is None else _fingertip_distances(kinematics)


def _fingertip_distances(kinematics: HandKinematics) -> dict[str, float]:
    centres = kinematics.centres
    thumb = centres.get((Finger.THUMB.value, "tip"))
    if thumb is None:
        return {}
    out = {}
    for finger in FINGERS[1:]:
        tip = centres.get((finger.value, "tip"))
        if tip is not None:
            out[f"thumb.tip-{finger.value}.tip"] = float(np.linalg.norm(tip - thumb))
    return out


def angles_and_distances(
    config: HandConfiguration, kinematics: HandKinematics | None = None
) -> tuple[dict[str, float], dict[str, float]]:
    """:func:`joint_angles` and :func:`fingertip_distances` of ``config`` (default
    arguments), its forward kinematics computed once (a results index row); pass
    ``kinematics`` where the caller has computed them (:func:`hand_kinematics` of ``config``)."""
    if kinematics is None:
        kinematics = _kinematics(config)
    if kinematics is None:
        return {}, {}
    return _joint_angles(config, kinematics), _fingertip_distances(kinematics)


__all__ = ["angles_and_distances", "fingertip_distances", "joint_angles"]
