"""Collision checking of arm configurations in a :class:`~graspbench.world.scene.World`.

A configuration is free when MuJoCo's collision pipeline finds no contact that involves the robot
or the object it holds (see the collision bits in :mod:`graspbench.world.scene`): arm and hand
against table, torso, fixtures, objects and receiver, arm self-collision, and in held mode the
held object against everything but the hand.

``is_free`` runs ``mj_kinematics`` + ``mj_collision`` on one MjData; ``free_mask`` evaluates many
configurations on MuJoCo's threaded batch (``mujoco.batch.Batch``), in chunks.
"""

from __future__ import annotations

import mujoco
import mujoco.batch
import numpy as np
import numpy.typing as npt

from graspbench.errors import ConfigError
from graspbench.robot.arm import N_ARM
from graspbench.world.scene import World


class CollisionChecker:
    """Single and batched collision queries on one world.

    Args:
        world: The compiled scene. The checker reads its current mocap poses, hand configuration
            and held-object state at every call.
        chunk: Number of configurations evaluated per batched call.
        nthread: Threads of the batch (0: all cores).
    """

    def __init__(self, world: World, chunk: int = 2048, nthread: int = 0) -> None:
        if chunk <= 0:
            raise ConfigError(f"collision chunk must be positive, got {chunk}")
        self.world = world
        self.chunk = int(chunk)
        self.nthread = int(nthread)
        self._batch: mujoco.batch.Batch | None = None
        self._batch_version = -1
        self.n_checks = 0

    # ---------------------------------------------------------------- single
    def is_free(self, q: npt.ArrayLike, q_hand: npt.ArrayLike | None = None) -> bool:
        """True if arm configuration ``q`` (7,) [rad] is collision-free.

        Args:
            q: Arm joint values [rad].
            q_hand: Finger joint values; if given they become the world's hand configuration.
        """
        w = self.world
        d = w.data  # holds the current mocap poses and hand configuration: nothing to copy
        if q_hand is not None:
            d.qpos[w.hand_qpos_adr] = q_hand
        d.qpos[:N_ARM] = q
        mujoco.mj_kinematics(w.model, d)
        mujoco.mj_collision(w.model, d)
        self.n_checks += 1
        return d.ncon == 0

    def contacts(self, q: npt.ArrayLike) -> list[tuple[str, str, float]]:
        """The contacts at ``q``: (geom 1 name or body name, geom 2 ..., distance [m]) for debugging."""
        self.is_free(q)
        m, d = self.world.model, self.world.data
        out = []
        for c in d.contact[: d.ncon]:
            names = []
            for g in (c.geom1, c.geom2):
                name = m.geom(g).name or f"{m.body(m.geom_bodyid[g]).name}/geom{g}"
                names.append(name)
            out.append((names[0], names[1], float(c.dist)))
        return out

    # ---------------------------------------------------------------- batched
    def _ensure_batch(self) -> mujoco.batch.Batch:
        if self._batch is None:
            self._batch = mujoco.batch.Batch(self.world.model, self.chunk, nthread=self.nthread)
            self._qpos = self._batch.bind("qpos")
            self._mocap_pos = self._batch.bind("mocap_pos")
            self._mocap_quat = self._batch.bind("mocap_quat")
            # Outputs are copied only for fields bound before the call: bind ncon now.
            self._ncon = self._batch.bind("ncon")
            self._batch_version = -1
        if self._batch_version != self.world.version:
            self._batch.set_models(self.world.model)
            self._batch_version = self.world.version
        return self._batch

    def free_mask(self, Q: npt.ArrayLike, q_hand: npt.ArrayLike | None = None) -> np.ndarray:
        """Collision-free mask of many arm configurations.

        Args:
            Q: Arm configurations (N, 7) [rad].
            q_hand: Finger joint values, shared (n_hand,) or per configuration (N, n_hand); the
                world's current hand configuration if omitted.

        Returns:
            Bool array (N,), True where the configuration is free.
        """
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != N_ARM:
            raise ConfigError(f"Q must have shape (N, {N_ARM}), got {Q.shape}")
        n = Q.shape[0]
        out = np.zeros(n, dtype=bool)
        if n == 0:
            return out
        w = self.world
        hand = w.data.qpos[w.hand_qpos_adr] if q_hand is None else np.asarray(q_hand, dtype=float)
        per_config_hand = hand.ndim == 2
        if per_config_hand and hand.shape[0] != n:
            raise ConfigError(f"q_hand has {hand.shape[0]} rows for {n} configurations")
        batch = self._ensure_batch()
        self._mocap_pos[:] = w.data.mocap_pos
        self._mocap_quat[:] = w.data.mocap_quat
        if not per_config_hand:
            self._qpos[:, w.hand_qpos_adr] = hand
        for start in range(0, n, self.chunk):
            stop = min(start + self.chunk, n)
            k = stop - start
            self._qpos[:k, :N_ARM] = Q[start:stop]
            if per_config_hand:
                self._qpos[:k, w.hand_qpos_adr] = hand[start:stop]
            ids = None if k == self.chunk else np.arange(k)
            batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_POS)
            out[start:stop] = self._ncon[:k] == 0
        self.n_checks += n
        return out
