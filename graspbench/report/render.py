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


def render_world(world: object, q: npt.ArrayLike, camera: str = "overview", width: int = 640, height: int = 480) -> np.ndarray:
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
    world.set_object_pose(spatial.translation([0.55, -0.35, settings.scene.table_top_z + settings.scene.clearance]))
    imgs = [render_world(world, q_home, cam) for cam in ("overview", "front")]
    return save_png(grid(imgs, 2), out)
