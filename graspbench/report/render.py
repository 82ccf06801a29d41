"""Offscreen pictures of scenes and trials (``MUJOCO_GL=egl`` works without a display)."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import GraspbenchError


def _renderer(model: object, width: int, height: int) -> object:
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # no GL context
        raise GraspbenchError(f"offscreen rendering failed ({exc}); set MUJOCO_GL=egl or osmesa") from exc


def render_world(
    world: object, q: npt.ArrayLike, camera: str = "overview", width: int = 640, height: int = 480
) -> np.ndarray:
    """An RGB image (H, W, 3) of a world with the arm at ``q`` (7,) [rad]."""
    import mujoco

    from graspbench.world.scene import N_ARM, World

    assert isinstance(world, World)
    r = _renderer(world.model, width, height)
    d = world.data
    d.qpos[:N_ARM] = q
    mujoco.mj_forward(world.model, d)
    r.update_scene(d, camera=camera)  # type: ignore[attr-defined]
    img = r.render().copy()  # type: ignore[attr-defined]
    r.close()  # type: ignore[attr-defined]
    return img


def save_png(img: np.ndarray, path: Path) -> Path:
    """Write an RGB array as PNG (atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    plt.imsave(tmp, img)
    os.replace(tmp, path)
    return path


def grid(images: Sequence[np.ndarray], cols: int) -> np.ndarray:
    """Tile equally sized images row by row."""
    h, w, c = images[0].shape
    rows = (len(images) + cols - 1) // cols
    out = np.full((rows * h, cols * w, c), 255, dtype=images[0].dtype)
    for i, im in enumerate(images):
        r, k = divmod(i, cols)
        out[r * h : (r + 1) * h, k * w : (k + 1) * w] = im
    return out


def render_default_scene(out: Path, object_name: str = "master_chef_can") -> Path:
    """A PNG of the default scene: the arm at its home posture and an object on the table."""
    from graspbench.experiment.trial import StudySettings
    from graspbench.planning.pipeline import home_configuration
    from graspbench.robot.arm import load_arm
    from graspbench.world.collision import CollisionChecker
    from graspbench.world.scene import World, WorldSpec

    settings = StudySettings()
    world = World(WorldSpec(object=object_name, fixture="none", scene=settings.scene))
    arm = load_arm(settings.robot)
    checker = CollisionChecker(world)
    q_home = home_configuration(arm, checker, spatial.make_T(np.diag([1.0, -1.0, -1.0]), settings.ready_pos))
    world.set_object_pose(
        spatial.translation([0.55, -0.35, settings.scene.table_top_z + settings.scene.clearance])
    )
    imgs = [render_world(world, q_home, cam) for cam in ("overview", "front")]
    return save_png(grid(imgs, 2), out)


def render_trial(
    settings: object, key: object, out: Path, selections: Sequence[str] = ("avg", "worst")
) -> Path:
    """A PNG of one trial: for each selection, the arm at the grasp (start) and at the goal.

    Rows are the selections (by default the best grasp by the averaged m_ag and the worst),
    columns the start (grasping the object) and the goal (placing or pouring) states.
    """
    import zlib

    from graspbench import metric
    from graspbench.experiment.trial import _bench, sample_instance

    arm, b = _bench(settings, key)  # type: ignore[arg-type]
    inst = sample_instance(settings, key, arm, b)  # type: ignore[arg-type]
    if inst is None:
        raise GraspbenchError(f"trial {key} has no feasible instance to render")
    w = b.world
    rng = np.random.default_rng(0)
    images = []
    for sel in selections:
        g = metric.select(sel, inst.start.m_a, inst.m_a_goal, b.m_g, rng=rng)
        if g is None:
            continue
        gi = int(inst.goal_index[g])
        w.set_fixture_pose(inst.T_world_fixture)
        w.set_receiver_pose(inst.T_world_receiver)
        out_ = b.planner.plan_task(
            key.task,  # type: ignore[attr-defined]
            inst.T_world_start,
            inst.goal_options[gi] if gi >= 0 else None,
            b.T_oh[g],
            b.preshapes[g],
            inst.start.solutions(g),
            seed=int(zlib.crc32(f"{key.seed}/{key.trial}/{g}".encode()) % (2**31 - 16)),  # type: ignore[attr-defined]
        )
        seg = {s.name: s.path for s in out_.segments}
        q_grasp = seg["approach"][-1] if "approach" in seg else inst.start.solutions(g)[0]
        w.detach()
        w.set_hand(b.preshapes[g])
        w.set_object_pose(inst.T_world_start)
        images.append(render_world(w, q_grasp))
        if "transport" in seg:
            w.attach(b.T_oh[g])
            images.append(render_world(w, seg["transport"][-1]))
            w.detach()
        else:
            w.set_object_pose(inst.T_world_start)
            img = render_world(w, q_grasp)
            images.append((img * 0.35 + 160).astype(img.dtype))  # greyed: no plan to the goal
    if not images:
        raise GraspbenchError(f"trial {key} has no selectable grasp to render")
    return save_png(grid(images, 2), out)
