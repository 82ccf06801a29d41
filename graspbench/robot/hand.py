"""The LWA4's three-finger hand: joint names, opening range and finger preshapes.

The hand (a simplified Schunk SDH, see ``assets/lwa4_mjcf/README.md``) has two fingers and a thumb
that oppose each other in the palm's x–z plane. Each has a proximal and a distal hinge about the palm
y axis; positive angles close (fingers move towards −x, the thumb towards +x). A preshape keeps the
distal links parallel to the approach axis (palm z), so the finger pads face each other squarely,
and centres the opening on the approach axis (through ``grasp_site``).

The *aperture* is the free width between the pads: the distance between the thumb pad site and the
midpoint of the two finger pad sites, measured perpendicular to the approach axis.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from graspbench.errors import AssetError, ConfigError, UnknownNameError
from graspbench.paths import lwa4_dir

HAND_JOINTS: tuple[str, ...] = (
    "finger1_proximal",
    "finger1_distal",
    "finger2_proximal",
    "finger2_distal",
    "thumb_proximal",
    "thumb_distal",
)
"""Hand joint names in qpos order (they follow ``joint7`` in the LWA4 model)."""

HAND_TIP_SITES: tuple[str, ...] = ("finger1_tip", "finger2_tip", "thumb_tip")
"""Pad sites near the tips of finger 1, finger 2 and the thumb."""

APERTURE_RANGE_M: tuple[float, float] = (0.0, 0.14)
"""Smallest and largest preshape aperture [m]."""


@dataclass(frozen=True)
class HandGeometry:
    """Finger dimensions in the palm frame, as compiled from ``lwa4.xml``.

    Attributes:
        finger_knuckle_x: x of the finger knuckles (both fingers) [m].
        thumb_knuckle_x: x of the thumb knuckle [m].
        proximal_length: knuckle to distal hinge [m].
        finger_pad_x: x offset of a finger pad site in its distal frame [m] (negative: inner side).
        thumb_pad_x: x offset of the thumb pad site in its distal frame [m] (positive: inner side).
        joint_range: ``(6, 2)`` joint limits of the hand joints [rad].
        knuckle_z: z of the knuckles in the palm frame [m].
        grasp_z: z of ``grasp_site`` in the palm frame [m].
    """

    finger_knuckle_x: float
    thumb_knuckle_x: float
    proximal_length: float
    finger_pad_x: float
    thumb_pad_x: float
    joint_range: np.ndarray
    knuckle_z: float = 0.0745
    grasp_z: float = 0.15


@functools.cache
def hand_geometry() -> HandGeometry:
    """Read the finger dimensions from the compiled LWA4 model (cached)."""
    path = lwa4_dir() / "lwa4.xml"
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:
        raise AssetError(f"cannot compile {path}: {exc}") from exc
    f1 = model.body("finger1_proximal").pos
    f2 = model.body("finger2_proximal").pos
    th = model.body("thumb_proximal").pos
    lengths = [model.body(f"{n}_distal").pos[2] for n in ("finger1", "finger2", "thumb")]
    if not (np.isclose(f1[0], f2[0]) and np.allclose(lengths, lengths[0])):
        raise AssetError(f"hand of {path} is not symmetric: knuckles {f1}, {f2}, proximal lengths {lengths}")
    joint_range = np.array([model.joint(name).range for name in HAND_JOINTS])
    joint_range.setflags(write=False)
    return HandGeometry(
        finger_knuckle_x=float(f1[0]),
        thumb_knuckle_x=float(th[0]),
        proximal_length=float(lengths[0]),
        finger_pad_x=float(model.site("finger1_tip").pos[0]),
        thumb_pad_x=float(model.site("thumb_tip").pos[0]),
        joint_range=joint_range,
        knuckle_z=float(f1[2]),
        grasp_z=float(model.site("grasp_site").pos[2]),
    )


def hand_qpos_for_aperture(aperture_m: float) -> np.ndarray:
    """Preshape whose pad opening equals ``aperture_m``, centred on the approach axis.

    Args:
        aperture_m: Free width between the thumb pad and the finger pads [m], within
            :data:`APERTURE_RANGE_M`.

    Returns:
        ``(6,)`` hand joint values [rad] in :data:`HAND_JOINTS` order.

    Raises:
        ConfigError: if ``aperture_m`` is not finite or outside :data:`APERTURE_RANGE_M`.
    """
    a = float(aperture_m)
    lo, hi = APERTURE_RANGE_M
    if not np.isfinite(a) or not lo <= a <= hi:
        raise ConfigError(f"hand aperture {a!r} m outside the valid range [{lo}, {hi}] m")
    g = hand_geometry()
    # Finger pad at x = +a/2:  knuckle_x - L sin(q) + pad_x = a/2  (finger hinge about -y).
    q_finger = np.arcsin((g.finger_knuckle_x + g.finger_pad_x - 0.5 * a) / g.proximal_length)
    # Thumb pad at x = -a/2:   knuckle_x + L sin(q) + pad_x = -a/2 (thumb hinge about +y).
    q_thumb = np.arcsin((-0.5 * a - g.thumb_knuckle_x - g.thumb_pad_x) / g.proximal_length)
    # The distal hinge undoes the proximal one, so the distal links stay parallel to palm z.
    return np.array([q_finger, -q_finger, q_finger, -q_finger, q_thumb, -q_thumb])


def distal_hinge_z(q_hand: np.ndarray) -> float:
    """Lowest distal-hinge height [m] along palm z of a preshape: where the fingers turn parallel.

    An object surface facing the palm must stay beyond this height, or the proximal links,
    which splay outwards from the knuckles, cut into it.
    """
    g = hand_geometry()
    q = np.asarray(q_hand, dtype=float)
    return float(g.knuckle_z + g.proximal_length * np.min(np.cos(q[[0, 2, 4]])))


def closed_hand_qpos() -> np.ndarray:
    """Preshape at the smallest aperture (pads touching) ``(6,)`` [rad]."""
    return hand_qpos_for_aperture(APERTURE_RANGE_M[0])


def open_hand_qpos() -> np.ndarray:
    """Preshape at the largest aperture ``(6,)`` [rad]."""
    return hand_qpos_for_aperture(APERTURE_RANGE_M[1])


def aperture_of(model: mujoco.MjModel, data: mujoco.MjData, prefix: str = "") -> float:
    """Current pad opening of the hand, from site positions in ``data``.

    ``data`` must hold up-to-date kinematics (``mj_kinematics`` or ``mj_forward`` was run).

    Args:
        model: A model holding the LWA4 hand.
        data: Its data.
        prefix: Name prefix of the hand's elements when the robot was attached with one.

    Returns:
        Distance [m] between the thumb pad site and the midpoint of the two finger pad sites,
        perpendicular to the approach axis (z axis of ``grasp_site``).
    """
    p1, p2, pt = (data.site_xpos[_site_id(model, prefix + name)] for name in HAND_TIP_SITES)
    z = data.site_xmat[_site_id(model, prefix + "grasp_site")].reshape(3, 3)[:, 2]
    v = 0.5 * (p1 + p2) - pt
    return float(np.linalg.norm(v - np.dot(v, z) * z))


def _site_id(model: mujoco.MjModel, name: str) -> int:
    try:
        return int(model.site(name).id)
    except KeyError as exc:
        raise UnknownNameError("site", name, (model.site(i).name for i in range(model.nsite))) from exc
