"""Multi-step tasks: one grasp for a list of goal steps (pick → pour into a receiver → put down).

A multi-step task is data: its variant names its steps (:data:`~graspbench.vocabulary.STEPS`)
joined by ``+``, and a study lists them (``steps: [pour, on_table]``). The planner runs one pour,
then puts the object down (on the table, on a box, in an open box): the grasp is kept from the
pick to the release, so the hand never lets go in between (a regrasp is not modelled; compositions
the planner does not run are refused by name).

An instance draws the pouring instance first (start and receiver, :func:`~graspbench.tasks.pour.
sample_pour`), then the place: a point of the pick-and-place region away from both the start and
the receiver, its fixture, and Algorithm 1's goal options from the start's yaw towards γ (the yaw
the object turns through between start and place, seen from the shoulder), as a two-step
pick-and-place with that goal would have. Every goal state has its own options, and the metric
guesses each one per grasp.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt

from graspbench.errors import UnknownNameError
from graspbench.tasks.pick_place import (
    FIXTURE_OF_VARIANT,
    GOAL_CLEARANCE,
    PickPlaceConfig,
    fixture_radius,
    place_goal,
)
from graspbench.tasks.pour import RECEIVER_CLEARANCE, PourConfig, sample_pour
from graspbench.tasks.sampling import TaskInstance
from graspbench.vocabulary import PLACE_STEPS, STEP_SEPARATOR, VARIANTS
from graspbench.world.objects import ObjectModel
from graspbench.world.scene import SceneConfig

__all__ = ["fixture_of_steps", "sample_multi_step", "steps_of"]


def steps_of(variant: str) -> tuple[str, ...]:
    """The goal steps of a multi-step variant (``pour+on_table`` → ``("pour", "on_table")``).

    Raises:
        UnknownNameError: for a variant the planner does not run (listing those it does).
    """
    if variant not in VARIANTS["multi_step"]:
        raise UnknownNameError("multi_step variant", variant, VARIANTS["multi_step"])
    return tuple(variant.split(STEP_SEPARATOR))


def fixture_of_steps(steps: tuple[str, ...]) -> str:
    """The fixture (:data:`~graspbench.world.scene.FIXTURES`) the steps' place needs in the world."""
    places = [s for s in steps if s in PLACE_STEPS]
    return FIXTURE_OF_VARIANT[places[-1]] if places else "none"


def sample_multi_step(
    rng: np.random.Generator,
    pour_cfg: PourConfig,
    place_cfg: PickPlaceConfig,
    steps: tuple[str, ...],
    scene: SceneConfig,
    poured: ObjectModel,
    receiver: ObjectModel,
    shoulder: npt.ArrayLike,
) -> TaskInstance | None:
    """Draw one instance of pour-then-place: start, receiver, pouring options, place and its options.

    Draws, in this order: the pouring instance (start pose, receiver pose, Algorithm 3's options);
    the place point, at least the pick-and-place region's separation (and the footprints) away from
    the start and from the receiver; the fixture's yaw when the place has one.

    Args:
        rng: The trial's generator.
        pour_cfg: Sampling of the start and receiver, and the pouring goal guesses.
        place_cfg: The region of the place point and Algorithm 1's N.
        steps: The task's steps (:func:`steps_of`).
        scene: The workcell.
        poured: The poured object.
        receiver: The receiving object.
        shoulder: World position (3,) of the arm's shoulder [m].

    Returns:
        The instance (``task="multi_step"``, the pouring options first, the place options in
        ``later_goal_options``), or ``None`` when a point far enough from the others was not drawn.
    """
    pour = sample_pour(rng, pour_cfg, scene, poured, receiver, shoulder)
    if pour is None or pour.T_world_receiver is None:
        return None
    fixture = fixture_of_steps(steps)
    fixture_r = fixture_radius(fixture, scene)
    footprint = max(poured.radius, fixture_r)
    xy_s, xy_r = pour.T_world_start[:2, 3], pour.T_world_receiver[:2, 3]
    xy_g = place_cfg.region.draw_apart_all(
        rng,
        scene,
        [
            (xy_s, fixture_r + poured.radius + GOAL_CLEARANCE),
            (xy_r, footprint + receiver.radius + RECEIVER_CLEARANCE),
        ],
        footprint,
    )
    if xy_g is None:
        return None
    p_goal, T_fix, options = place_goal(rng, place_cfg, fixture, scene, xy_g, pour.T_world_start, shoulder)
    return dataclasses.replace(
        pour,
        task="multi_step",
        p_goal=p_goal,
        T_world_fixture=T_fix,
        later_goal_options=(options,),
        steps=tuple(steps),
    )
