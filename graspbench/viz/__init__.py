"""Pictures, videos and replays of the simulated workcell and of trials (MuJoCo rendering).

Unlike :mod:`graspbench.report`, which reads records only, this package builds worlds, plans and
executes trials: :mod:`~graspbench.viz.render` (PNG pictures), :mod:`~graspbench.viz.replay` (an
executed trial recorded for replay), :mod:`~graspbench.viz.video` (MP4 and poster frame),
:mod:`~graspbench.viz.view` (MuJoCo's interactive viewer).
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
from graspbench.viz.replay import Recording, record_trial, replay_frames
from graspbench.viz.video import Video, render_poster, render_video
from graspbench.viz.view import display_problem, view_recording

__all__ = [
    "Recording",
    "SelectionPoses",
    "Video",
    "display_problem",
    "grid",
    "plan_trial_poses",
    "record_trial",
    "render_default_scene",
    "render_poster",
    "render_trial",
    "render_video",
    "render_world",
    "replay_frames",
    "save_png",
    "view_recording",
]
