"""Numeric inverse kinematics with mink: random restarts of a damped differential-IK loop.

For arms without a closed form, and as an independent check of the analytic S-R-S solver. Each
restart starts from a joint vector drawn uniformly within the joint limits and repeats one QP step
of mink (a :class:`mink.FrameTask` on ``grasp_site`` under a :class:`mink.ConfigurationLimit`,
solved by daqp) until the pose error is below tolerance. Converged restarts are refined with a few
Gauss-Newton steps on MuJoCo's site Jacobian and an exact rotation error (mink's error reads
rotations below 1e-10 rad as zero), checked against MuJoCo's forward kinematics, kept if within the joint
limits, and deduplicated.
"""

from __future__ import annotations

from dataclasses import dataclass

import mink
import mujoco
import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.robot.arm import N_ARM, Arm
from graspbench.robot.ik_srs import within_limits

DEDUP_TOL = 1e-4
"""Two solutions closer than this in every joint [rad] are one."""

SOLVER = "daqp"


def pose_error(T_a: npt.ArrayLike, T_b: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation [rad] distances between poses (..., 4, 4).

    The angle comes from the chord ``||R_a - R_b||_F = 2 sqrt(2) sin(angle / 2)``, which stays
    accurate near zero (an arccos of the trace cannot resolve angles below ~1e-8 rad).
    """
    A, B = np.asarray(T_a, dtype=float), np.asarray(T_b, dtype=float)
    dp = np.linalg.norm(A[..., :3, 3] - B[..., :3, 3], axis=-1)
    chord = np.linalg.norm(A[..., :3, :3] - B[..., :3, :3], axis=(-2, -1))
    return dp, 2.0 * np.arcsin(np.minimum(chord / (2.0 * np.sqrt(2.0)), 1.0))


def dedup(Q: npt.ArrayLike, tol: float = DEDUP_TOL) -> np.ndarray:
    """Rows of ``Q`` (n, 7) with each cluster (max |Δq| < ``tol`` [rad]) kept once, first occurrence first."""
    Q = np.asarray(Q, dtype=float).reshape(-1, N_ARM)
    keep: list[int] = []
    for i in range(Q.shape[0]):
        if not keep or np.abs(Q[keep] - Q[i]).max(axis=1).min() >= tol:
            keep.append(i)
    return Q[keep]


@dataclass(frozen=True)
class NumericIkStats:
    """What the last :meth:`NumericIK.solve` did.

    Attributes:
        n_restarts: Restarts run.
        n_converged: Restarts that reached the tolerance within the limits (before deduplication).
        n_iters: QP steps taken over all restarts (refinement included).
        max_pos_err: Largest position error [m] of a returned solution (MuJoCo FK), 0 if none.
        max_rot_err: Largest rotation error [rad] of a returned solution, 0 if none.
    """

    n_restarts: int
    n_converged: int
    n_iters: int
    max_pos_err: float
    max_rot_err: float


class NumericIK:
    """mink-based IK of ``grasp_site`` for an :class:`~graspbench.robot.arm.Arm`.

    Args:
        arm: The arm; its model (robot only) is solved with the hand joints held at ``qpos0``.
        lm_damping: Levenberg-Marquardt damping of the frame task during the search.
        refine_iters: Gauss-Newton steps run after convergence to push the error to rounding level.
        stall_iters: A restart is abandoned when its error has not halved over this many steps.
        limit_gain: Gain of the configuration limit in (0, 1] (share of the distance to a limit a
            step may cover).
    """

    def __init__(
        self,
        arm: Arm,
        lm_damping: float = 1e-3,
        refine_iters: int = 3,
        stall_iters: int = 25,
        limit_gain: float = 0.95,
    ) -> None:
        if not (np.isfinite(lm_damping) and lm_damping >= 0.0):
            raise ConfigError(f"lm_damping must be a finite number >= 0, got {lm_damping!r}")
        if refine_iters < 0 or stall_iters <= 0:
            raise ConfigError(
                f"refine_iters must be >= 0 and stall_iters > 0, got {refine_iters}, {stall_iters}"
            )
        self.arm = arm
        self.refine_iters = int(refine_iters)
        self.stall_iters = int(stall_iters)
        self.configuration = mink.Configuration(arm.model)
        self._q_rest = self.configuration.q.copy()  # hand joints stay here
        self.task = mink.FrameTask(
            "grasp_site", "site", position_cost=1.0, orientation_cost=1.0, lm_damping=lm_damping
        )
        self.limits = [mink.ConfigurationLimit(arm.model, gain=limit_gain)]
        self.lm_damping = float(lm_damping)
        self.last_stats = NumericIkStats(0, 0, 0, 0.0, 0.0)

    def _step(self) -> None:
        v = mink.solve_ik(self.configuration, [self.task], 1.0, SOLVER, damping=1e-12, limits=self.limits)
        self.configuration.integrate_inplace(v, 1.0)

    def _exact_error(self, T: np.ndarray) -> np.ndarray:
        """World-frame pose error (6,) of ``grasp_site`` to ``T``: position [m], small rotation [rad]."""
        d = self.configuration.data
        sid = self.arm.grasp_site_id
        R_err = T[:3, :3] @ d.site_xmat[sid].reshape(3, 3).T  # rotation from current to target
        w = 0.5 * np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0], R_err[1, 0] - R_err[0, 1]])
        return np.concatenate([T[:3, 3] - d.site_xpos[sid], w])

    def _refine(self, T: np.ndarray) -> int:
        """Gauss-Newton steps on the arm joints with an error exact to rounding; never makes it worse.

        Returns:
            The number of steps taken.
        """
        cfg = self.configuration
        m, d = cfg.model, cfg.data
        jac = np.zeros((6, m.nv))
        e = self._exact_error(T)
        for k in range(self.refine_iters):
            mujoco.mj_jacSite(m, d, jac[:3], jac[3:], self.arm.grasp_site_id)
            q_old = cfg.q.copy()
            q = q_old.copy()
            q[:N_ARM] += np.linalg.lstsq(jac[:, :N_ARM], e, rcond=None)[0]
            cfg.update(q)
            e_new = self._exact_error(T)
            if np.linalg.norm(e_new) >= np.linalg.norm(e):
                cfg.update(q_old)
                return k + 1
            e = e_new
        return self.refine_iters

    def _error(self) -> tuple[float, float]:
        e = self.task.compute_error(self.configuration)
        return float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))

    def solve(
        self,
        T_world_grasp: npt.ArrayLike,
        n_restarts: int = 32,
        seed: int = 0,
        tol_pos: float = 1e-6,
        tol_rot: float = 1e-6,
        max_iters: int = 200,
    ) -> np.ndarray:
        """Distinct IK solutions found from random restarts.

        Args:
            T_world_grasp: Target pose (4, 4) of ``grasp_site`` in the world.
            n_restarts: Number of random initial joint vectors.
            seed: Seed of the restarts' ``np.random.Generator``.
            tol_pos: Position tolerance [m] for convergence and acceptance.
            tol_rot: Rotation tolerance [rad] for convergence and acceptance.
            max_iters: QP steps per restart before giving up (refinement not counted).

        Returns:
            (n, 7) joint vectors [rad] within the joint limits, deduplicated (max |Δq| >= 1e-4
            between any two), in the order found; empty (0, 7) if no restart converged.

        Raises:
            InvalidPoseError: for a non-finite or non-rigid pose.
            ConfigError: for non-positive restarts, iterations or tolerances.
        """
        T = spatial.validate_T(T_world_grasp, "T_world_grasp")
        if T.shape != (4, 4):
            raise ConfigError(f"T_world_grasp must be one (4, 4) pose, got {T.shape}")
        if n_restarts <= 0 or max_iters <= 0:
            raise ConfigError(f"n_restarts and max_iters must be positive, got {n_restarts}, {max_iters}")
        if not (tol_pos > 0.0 and tol_rot > 0.0):
            raise ConfigError(f"tol_pos and tol_rot must be > 0, got {tol_pos!r}, {tol_rot!r}")
        target = mink.SE3.from_matrix(T)
        self.task.set_target(target)
        lim = self.arm.joint_limits
        rng = np.random.default_rng(seed)
        starts = rng.uniform(lim[:, 0], lim[:, 1], size=(n_restarts, N_ARM))
        found: list[np.ndarray] = []
        n_iters = 0
        for q0 in starts:
            q = self._q_rest.copy()
            q[:N_ARM] = q0
            self.configuration.update(q)
            converged = False
            history: list[float] = []
            for it in range(max_iters):
                try:
                    self._step()
                except mink.NoSolutionFound:
                    break
                n_iters += 1
                ep, er = self._error()
                if ep < tol_pos and er < tol_rot:
                    converged = True
                    break
                history.append(ep + er)
                if it >= self.stall_iters and history[-1] > 0.5 * history[-1 - self.stall_iters]:
                    break
            if not converged:
                continue
            n_iters += self._refine(T)
            found.append(self.configuration.q[:N_ARM].copy())
        Q = np.array(found).reshape(-1, N_ARM)
        if Q.shape[0]:
            T_sol = np.stack([self.arm.fk(q) for q in Q])
            dp, dr = pose_error(T_sol, T)
            Q = Q[(dp < tol_pos) & (dr < tol_rot) & within_limits(Q, lim)]
        n_conv = Q.shape[0]
        Q = dedup(Q)
        if Q.shape[0]:
            dp, dr = pose_error(np.stack([self.arm.fk(q) for q in Q]), T)
            errs = float(dp.max()), float(dr.max())
        else:
            errs = (0.0, 0.0)
        self.last_stats = NumericIkStats(n_restarts, n_conv, n_iters, *errs)
        return Q


def numeric_ik(arm: Arm, T_world_grasp: npt.ArrayLike, **kwargs: float) -> np.ndarray:
    """Shorthand for ``NumericIK(arm).solve(T_world_grasp, **kwargs)``."""
    return NumericIK(arm).solve(T_world_grasp, **kwargs)  # type: ignore[arg-type]
