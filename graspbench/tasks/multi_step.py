"""Multi-step tasks: one grasp for a list of goal steps (e.g. pick → pour into a receiver → put down).

A multi-step task is data: its variant names its steps (:data:`~graspbench.vocabulary.STEPS`)
joined by ``+``, and a study lists them (``steps: [pour, on_table]``). Each step is a goal state:
``pour`` tilts the object over the receiver (and back), ``on_table`` / ``on_box`` / ``in_box``
put it down. The hand keeps the same grasp throughout: after a put-down that is not the last step
it releases, backs off along the approach and grasps the object again where it stands. A task
pours at most once (the content is then gone) and uses at most one box (the world has one
fixture); anything else is refused by name.

An instance draws the start (and, for a pour, the receiver: :func:`~graspbench.tasks.pour.
sample_pour`), then each put-down's point, away from the start, the receiver and the earlier
points, its fixture, and Algorithm 1's goal options from the start's yaw towards γ (the yaw from
start to that point seen from the shoulder), as a two-step pick-and-place with that goal would
have. Every goal state has its own options, and the metric guesses each one per grasp.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.tasks.pick_place import (
    FIXTURE_OF_VARIANT,
    GOAL_CLEARANCE,
    PickPlaceConfig,
    fixture_radius,
    place_goal,
)
from graspbench.tasks.pour import RECEIVER_CLEARANCE, PourConfig, sample_pour
from graspbench.tasks.sampling import TaskInstance, upright_pose
from graspbench.vocabulary import PLACE_STEPS, STEP_SEPARATOR, STEPS
from graspbench.world.objects import ObjectModel
from graspbench.world.scene import SceneConfig

__all__ = ["check_steps", "fixture_of_steps", "sample_multi_step", "steps_of"]


def check_steps(steps: Sequence[str]) -> tuple[str, ...]:
    """The steps of a multi-step task, checked.

    Raises:
        UnknownNameError: for a step not in :data:`~graspbench.vocabulary.STEPS`.
        ConfigError: for fewer than two steps (one step is a two-step task), more than one pour,
            or more than one step on a box (one line naming the steps).
    """
    out = tuple(str(s) for s in steps)
    for s in out:
        if s not in STEPS:
            raise UnknownNameError("step", s, STEPS)
    shown = STEP_SEPARATOR.join(out) or "no steps"
    if len(out) < 2:
        raise ConfigError(
            f"a multi-step task needs at least two steps, got {shown} (one step: task pick_place or pour)"
        )
    if out.count("pour") > 1:
        raise ConfigError(f"steps {shown}: a task pours once (one pour step; its content is then gone)")
    boxes = [s for s in out if FIXTURE_OF_VARIANT.get(s, "none") != "none"]
    if len(boxes) > 1:
        raise ConfigError(f"steps {shown}: at most one step on or in a box (the world has one fixture)")
    return out


def steps_of(variant: str) -> tuple[str, ...]:
    """The goal steps of a multi-step variant (``pour+on_table`` → ``("pour", "on_table")``), checked
    (:func:`check_steps`)."""
    return check_steps(variant.split(STEP_SEPARATOR))


def fixture_of_steps(steps: Sequence[str]) -> str:
    """The fixture (:data:`~graspbench.world.scene.FIXTURES`) the steps' put-downs need in the world."""
    for s in steps:
        if s in PLACE_STEPS and FIXTURE_OF_VARIANT[s] != "none":
            return FIXTURE_OF_VARIANT[s]
    return "none"


def sample_multi_step(
    rng: np.random.Generator,
    pour_cfg: PourConfig,
    place_cfg: PickPlaceConfig,
    steps: tuple[str, ...],
    scene: SceneConfig,
    obj: ObjectModel,
    receiver: ObjectModel | None,
    shoulder: npt.ArrayLike,
) -> TaskInstance | None:
    """Draw one multi-step instance: start, receiver (when a step pours), each goal state's options.

    Draws, in this order: the start (with a pour: the pouring instance, start and receiver, from
    ``task.pour``'s region; without: a point of ``task.pick_place``'s region and a yaw); then, for
    each put-down in step order, its point — at least the pick-and-place region's separation (and
    the footprints) away from the start, the receiver and the earlier points — and the fixture's
    yaw when the step has one.

    Args:
        rng: The trial's generator.
        pour_cfg: Sampling of the start and receiver, and the pouring goal guesses.
        place_cfg: The region of the put-down points and Algorithm 1's N.
        steps: The task's steps (:func:`steps_of`).
        scene: The workcell.
        obj: The manipulated object.
        receiver: The receiving object (required when a step pours).
        shoulder: World position (3,) of the arm's shoulder [m].

    Returns:
        The instance (``task="multi_step"``; the first step's options in ``goal_options``, the
        others' in ``later_goal_options``; ``p_goal`` the last put-down's position), or ``None``
        when a point far enough from the others was not drawn.

    Raises:
        ConfigError: for a pour without a receiver, or Algorithm 3's hand frames
            (``goal_model=hand``) on a pour that is not the first step.
    """
    steps = check_steps(steps)
    z_table = scene.table_top_z + scene.clearance
    if "pour" in steps:
        if receiver is None:
            raise ConfigError(f"steps {STEP_SEPARATOR.join(steps)} pour: the task needs a receiver")
        if pour_cfg.goal_model == "hand" and steps[0] != "pour":
            raise ConfigError("task.pour.goal_model=hand places the hand: the pour must be the first step")
        pour = sample_pour(rng, pour_cfg, scene, obj, receiver, shoulder)
        if pour is None or pour.T_world_receiver is None:
            return None
        T_s, T_rec, goal_frame = pour.T_world_start, pour.T_world_receiver, pour.goal_frame
        pour_options: np.ndarray | None = pour.goal_options
    else:
        xy_s = place_cfg.region.draw_point(rng, scene, obj.radius)
        T_s = upright_pose(xy_s, rng.uniform(-np.pi, np.pi), z_table)
        T_rec, goal_frame, pour_options = None, "object", None
    anchors: list[tuple[np.ndarray, float]] = []
    options: list[np.ndarray] = []
    T_fix = p_goal = None
    for step in steps:
        if step == "pour":
            assert pour_options is not None
            options.append(pour_options)
            continue
        fixture = FIXTURE_OF_VARIANT[step]
        fixture_r = fixture_radius(fixture, scene)
        footprint = max(obj.radius, fixture_r)
        need = [(T_s[:2, 3], fixture_r + obj.radius + GOAL_CLEARANCE)]
        if T_rec is not None and receiver is not None:
            need.append((T_rec[:2, 3], footprint + receiver.radius + RECEIVER_CLEARANCE))
        need += [(xy, footprint + r + GOAL_CLEARANCE) for xy, r in anchors]
        xy_g = place_cfg.region.draw_apart_all(rng, scene, need, footprint)
        if xy_g is None:
            return None
        p_goal, T_f, opts = place_goal(rng, place_cfg, fixture, scene, xy_g, T_s, shoulder)
        T_fix = T_f if T_f is not None else T_fix
        anchors.append((xy_g, footprint))
        options.append(opts)
    return TaskInstance(
        "multi_step",
        T_s,
        options[0],
        p_goal=p_goal,
        T_world_fixture=T_fix,
        T_world_receiver=T_rec,
        goal_frame=goal_frame if steps[0] == "pour" else "object",
        later_goal_options=tuple(options[1:]),
        steps=steps,
    )
