"""Joint frames of a kinematic tree in numpy, over many configurations at once.

:func:`build_chain` factors MuJoCo's ``mj_kinematics`` of a compiled model per hinge or slide
joint; :class:`Fk` poses every frame for a batch of configurations (arm frames for all of them,
finger frames only where asked). Used by :class:`~graspbench.world.prefilter.CollisionPrefilter`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from graspbench import spatial
from graspbench.errors import ConfigError

__all__ = ["Chain", "Fk", "build_chain"]

_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_SLIDE = int(mujoco.mjtJoint.mjJNT_SLIDE)


@dataclass(frozen=True)
class Chain:
    """Frames of the kinematic tree: frame 0 is the world, every other frame follows one joint.

    ``F_f = F_parent[f] @ K[f] @ Z(q[qcol[f]] - q0[f])``, Z a rotation about (hinge) or a
    translation along (slide) z; body b is at ``F_body_frame[b] @ body_L[b]`` (body_frame -1:
    mocap bodies and their subtrees). Parents come before children.
    """

    parent: np.ndarray
    K: np.ndarray
    slide: np.ndarray
    qcol: np.ndarray
    q0: np.ndarray
    body_frame: np.ndarray
    body_L: np.ndarray

    @property
    def n(self) -> int:
        return int(self.parent.size)


def _axis_frame(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z axis is the unit vector along ``axis``."""
    z = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], axis=-1)


def build_chain(m: mujoco.MjModel, qcol_of_joint: dict[int, int]) -> Chain:
    """The frames of a compiled model, MuJoCo's ``mj_kinematics`` factored per joint."""
    parent, Ks, slide, qcol, q0 = [-1], [np.eye(4)], [False], [-1], [0.0]
    body_frame = np.full(m.nbody, -1, dtype=int)
    body_L = np.tile(np.eye(4), (m.nbody, 1, 1))
    body_frame[0] = 0
    for b in range(1, m.nbody):
        pb = int(m.body_parentid[b])
        if m.body_mocapid[b] >= 0 or body_frame[pb] < 0:
            continue
        T = body_L[pb] @ spatial.make_T(spatial.quat_to_R(m.body_quat[b]), m.body_pos[b])
        f = int(body_frame[pb])
        for j in range(int(m.body_jntadr[b]), int(m.body_jntadr[b]) + int(m.body_jntnum[b])):
            kind = int(m.jnt_type[j])
            if kind not in (_HINGE, _SLIDE):
                raise ConfigError(f"collision prefilter: joint {m.joint(j).name!r} is not a hinge or a slide")
            if j not in qcol_of_joint:
                raise ConfigError(
                    f"collision prefilter: joint {m.joint(j).name!r} is neither an arm nor a hand joint"
                )
            A = spatial.make_T(_axis_frame(np.asarray(m.jnt_axis[j], dtype=float)), np.zeros(3))
            if kind == _HINGE:  # rotation about the axis through the joint's anchor
                anchor = spatial.translation(m.jnt_pos[j])
                K, L = T @ anchor @ A, spatial.inv_T(A) @ spatial.inv_T(anchor)
            else:
                K, L = T @ A, spatial.inv_T(A)
            parent.append(f)
            Ks.append(K)
            slide.append(kind == _SLIDE)
            qcol.append(qcol_of_joint[j])
            q0.append(float(m.qpos0[m.jnt_qposadr[j]]))
            f, T = len(parent) - 1, L
        body_frame[b], body_L[b] = f, T
    return Chain(
        parent=np.array(parent),
        K=np.array(Ks),
        slide=np.array(slide),
        qcol=np.array(qcol),
        q0=np.array(q0),
        body_frame=body_frame,
        body_L=body_L,
    )


class Fk:
    """Frames of many configurations, stored per frame with configurations last: rotations
    (F, 3, 3, n), origins (F, 3, n). Arm frames are computed for all; the frames in ``lazy``
    (the fingers) only for the configurations passed to :meth:`ensure`."""

    def __init__(self, chain: Chain, qT: np.ndarray, eager: np.ndarray, lazy: np.ndarray) -> None:
        n = qT.shape[1]
        self.chain, self.qT, self.lazy = chain, qT, lazy
        self.R = np.empty((chain.n, 3, 3, n))
        self.p = np.empty((chain.n, 3, n))
        self.R[0] = np.eye(3)[:, :, None]
        self.p[0] = 0.0
        self.n = n
        for f in eager.tolist():
            self._step(f, slice(None))
        self.filled = np.full(n, lazy.size == 0)

    def _step(self, f: int, cols: np.ndarray | slice) -> None:
        ch = self.chain
        pf, K = int(ch.parent[f]), ch.K[f]
        m = self.n if isinstance(cols, slice) else cols.size
        if pf == 0:
            Rk = np.broadcast_to(K[:3, :3, None], (3, 3, m))
            pk = np.broadcast_to(K[:3, 3, None], (3, m))
        else:
            Rp = self.R[pf][..., cols]
            Rk = np.matmul(K[:3, :3].T, Rp)  # Rk[i] = K^T @ Rp[i]: the (R_parent @ K) rows
            pk = self.p[pf][..., cols] + K[:3, 3] @ Rp
        delta = self.qT[ch.qcol[f], cols] - ch.q0[f]
        if ch.slide[f]:
            self.R[f][..., cols] = Rk
            self.p[f][..., cols] = pk + Rk[:, 2] * delta
            return
        c, s = np.cos(delta), np.sin(delta)
        Rf = np.empty((3, 3, m))
        Rf[:, 0] = c * Rk[:, 0] + s * Rk[:, 1]
        Rf[:, 1] = c * Rk[:, 1] - s * Rk[:, 0]
        Rf[:, 2] = Rk[:, 2]
        self.R[f][..., cols] = Rf
        self.p[f][..., cols] = pk

    def ensure(self, rows: np.ndarray) -> None:
        """Compute the lazy frames at these configurations (if not done yet)."""
        new = rows[~self.filled[rows]]
        if new.size:
            for f in self.lazy.tolist():
                self._step(f, new)
            self.filled[new] = True

    def points(self, frames: np.ndarray, t: np.ndarray) -> np.ndarray:
        """World points (M, 3, n) of local points t (M, 3) fixed in frames (M,), all configurations
        (lazy frames among ``frames`` are computed first: a parallel jaw's sliding fingers are units
        of their own)."""
        if self.lazy.size and not self.filled.all() and np.isin(frames, self.lazy).any():
            self.ensure(np.arange(self.n))
        return self.p[frames] + np.einsum("ml,milN->miN", t, self.R[frames])
