"""Pictures of the simulated workcell and of trials (MuJoCo offscreen rendering).

Unlike :mod:`graspbench.report`, which reads records only, this package builds worlds and plans.
"""

from graspbench.viz.render import (
    SelectionPoses,
    grid,
    plan_trial_poses,
    render_default_scene,
    render_trial,
    render_world,
    save_png,
)

__all__ = [
    "SelectionPoses",
    "grid",
    "plan_trial_poses",
    "render_default_scene",
    "render_trial",
    "render_world",
    "save_png",
]
