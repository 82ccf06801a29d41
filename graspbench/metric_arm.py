"""The arm metric m_a: collision-free IK solutions per grasp, batched over grasps × ψ × 8.

m_a(g, T_world_object) counts the joint vectors that put the hand at grasp g on the object at
T_world_object: analytic IK over the arm-angle grid and the 8 global configurations, joint limits
respected, and no collision of arm + hand (at the grasp's preshape) with the world, the object
itself, or the arm itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.robot.arm import Arm
from graspbench.world.collision import CollisionChecker


@dataclass(frozen=True)
class ArmMetric:
    """m_a of G grasps at one object pose, with the solutions behind it.

    Attributes:
        m_a: (G,) number of collision-free IK solutions per grasp.
        q: (n, 7) the collision-free solutions [rad], grouped by grasp.
        grasp_index: (n,) which grasp each solution belongs to.
        n_candidates: IK candidates within joint limits that were collision-checked.
    """

    m_a: np.ndarray
    q: np.ndarray
    grasp_index: np.ndarray
    n_candidates: int

    def solutions(self, g: int) -> np.ndarray:
        """The collision-free solutions (k, 7) of grasp ``g``."""
        return self.q[self.grasp_index == g]


def grasp_poses(T_world_object: npt.ArrayLike, T_object_hand: npt.ArrayLike) -> np.ndarray:
    """World poses (G, 4, 4) of the hand for grasps (G, 4, 4) on an object at one pose (4, 4)."""
    return np.asarray(T_world_object, dtype=float) @ np.asarray(T_object_hand, dtype=float)


def arm_metric(
    arm: Arm,
    checker: CollisionChecker,
    T_world_object: npt.ArrayLike,
    T_object_hand: npt.ArrayLike,
    preshapes: npt.ArrayLike,
    psi: npt.ArrayLike,
) -> ArmMetric:
    """m_a of each grasp with the object at ``T_world_object``.

    The caller places the object (and fixtures) in the checker's world first: the object is then
    an obstacle of the hand as well, as the metric requires.

    Args:
        arm: The arm (IK and joint limits).
        checker: Collision checker of the world in its current state.
        T_world_object: Object pose (4, 4).
        T_object_hand: Grasps (G, 4, 4): hand (``grasp_site``) poses in the object frame.
        preshapes: (G, n_hand) finger joint values of each grasp's preshape [rad].
        psi: Arm-angle grid [rad].

    Returns:
        The counts and the collision-free solutions.
    """
    T_wo = spatial.validate_T(T_world_object, "T_world_object")
    T_oh = np.asarray(T_object_hand, dtype=float).reshape(-1, 4, 4)
    pre = np.asarray(preshapes, dtype=float).reshape(T_oh.shape[0], -1)
    ik = arm.ik_batch(grasp_poses(T_wo, T_oh), psi)
    gi, ci = np.nonzero(ik.ok)
    Q = ik.q[gi, ci]
    free = checker.free_mask(Q, pre[gi]) if Q.shape[0] else np.zeros(0, dtype=bool)
    m_a = np.bincount(gi[free], minlength=T_oh.shape[0]).astype(int)
    return ArmMetric(m_a=m_a, q=Q[free], grasp_index=gi[free], n_candidates=int(Q.shape[0]))


def first_feasible_pose(
    arm: Arm,
    checker: CollisionChecker,
    T_world_object_options: npt.ArrayLike,
    T_object_hand: npt.ArrayLike,
    preshapes: npt.ArrayLike,
    psi: npt.ArrayLike,
    psi_exist: npt.ArrayLike | None = None,
    usable: npt.ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """For each grasp, the first object pose of a list at which it is feasible, and m_a there.

    Used by the goal-pose guesses (the paper's Algorithms 1 and 3): the poses are tried in order
    and a grasp stops at its first feasible one, i.e. the first with a collision-free IK
    solution. Existence is tested on the arm-angle grid ``psi_exist`` (a subset of ``psi``,
    coarser for speed), m_a is then counted on ``psi`` at the pose found. A kinematic pre-pass
    (IK within limits, no collision), computed a block of options at a time for the grasps still
    searching, skips the poses a grasp cannot reach at all. The caller must
    not rely on the object's placement afterwards: this function moves it through the options.

    Args:
        T_world_object_options: (K, 4, 4) candidate object poses in the order to try, the same
            for every grasp; or (G, K, 4, 4), each grasp's own (a goal that places the hand).
        T_object_hand: (G, 4, 4) grasps. preshapes: (G, n_hand).
        psi: Arm-angle grid of m_a [rad]. psi_exist: grid of the existence test (default: psi).
        usable: (G, K) which options each grasp may use (default: all).

    Returns:
        ``(index, m_a)``: (G,) index of the first feasible option (-1 if none) and m_a there (0 if none).
    """
    T_oh = np.asarray(T_object_hand, dtype=float).reshape(-1, 4, 4)
    opts = np.asarray(T_world_object_options, dtype=float)
    shared = opts.ndim != 4
    opts = spatial.validate_T(opts, "goal pose options")
    opts = opts.reshape(-1, 4, 4) if shared else opts.reshape(T_oh.shape[0], -1, 4, 4)
    pre = np.asarray(preshapes, dtype=float).reshape(T_oh.shape[0], -1)
    psi_f = np.asarray(psi, dtype=float)
    psi_e = psi_f if psi_exist is None else np.asarray(psi_exist, dtype=float)
    # When the existence grid is a subset of the metric's, its checks count towards m_a and only
    # the remaining arm angles are checked at the pose found (no candidate is checked twice).
    match = np.isclose(psi_f[:, None], psi_e[None, :], rtol=0.0, atol=1e-9)
    reuse = bool(match.any(axis=0).all())
    if reuse:
        psi_e, psi_rest = psi_f[match.any(axis=1)], psi_f[~match.any(axis=1)]
    K, G = opts.shape[-3], T_oh.shape[0]
    use = np.ones((G, K), dtype=bool) if usable is None else np.asarray(usable, dtype=bool).reshape(G, K)
    index = np.full(G, -1, dtype=int)
    m_a = np.zeros(G, dtype=int)
    if G == 0 or K == 0:
        return index, m_a

    def settle(T_world_object: np.ndarray, cand: np.ndarray, q: np.ndarray, gi: np.ndarray, k: int) -> None:
        """Check the IK solutions ``q`` of grasps ``cand[gi]`` with the object at one pose."""
        checker.world.set_object_pose(T_world_object)
        free = checker.free_mask(q, pre[cand[gi]])
        n_free = np.bincount(gi[free], minlength=cand.size)
        hit_local = np.nonzero(n_free)[0]
        if hit_local.size == 0:
            return
        hit = cand[hit_local]
        if reuse:
            rest = (
                arm_metric(arm, checker, T_world_object, T_oh[hit], pre[hit], psi_rest).m_a
                if psi_rest.size
                else 0
            )
            m_a[hit] = n_free[hit_local] + rest
        else:
            m_a[hit] = arm_metric(arm, checker, T_world_object, T_oh[hit], pre[hit], psi_f).m_a
        index[hit] = k
        todo[hit] = False

    # Kinematic pre-pass, lazily: the IK of a block of options for the grasps still without a
    # feasible pose (most grasps stop at one of the first options), blocks doubling from 4.
    todo = np.ones(G, dtype=bool)
    k0, size = 0, 4
    while k0 < K and todo.any():
        rows = np.nonzero(todo)[0]
        n_block = min(size, K - k0)
        if shared:
            poses = opts[k0 : k0 + n_block][:, None] @ T_oh[rows][None]
        else:
            poses = np.swapaxes(opts[rows, k0 : k0 + n_block], 0, 1) @ T_oh[rows][None]
        ik = arm.ik_batch(poses.reshape(-1, 4, 4), psi_e)
        ok = ik.ok.reshape(n_block, rows.size, -1) & use[rows, k0 : k0 + n_block].T[..., None]
        q_all = ik.q.reshape(n_block, rows.size, ok.shape[-1], -1)
        reach: np.ndarray = np.asarray(ok.any(axis=-1))
        for j in range(n_block):
            k = k0 + j
            local = np.nonzero(todo[rows] & reach[j])[0]
            if local.size == 0:
                continue
            if shared:
                gi_local, ci = np.nonzero(ok[j, local])
                settle(opts[k], rows[local], q_all[j, local[gi_local], ci], gi_local, k)
                continue
            for lo in local:  # each grasp puts the object somewhere else
                (ci,) = np.nonzero(ok[j, lo])
                settle(opts[rows[lo], k], rows[lo : lo + 1], q_all[j, lo, ci], np.zeros(ci.size, int), k)
        k0, size = k0 + n_block, 2 * size
    return index, m_a
