"""The two-step tasks: random instances (poses only) and the paper's goal guesses.

- :mod:`~graspbench.tasks.sampling`: the sampling region both tasks share and the instance type.
- :mod:`~graspbench.tasks.pick_place`: pick-and-place (on the table, on a box, in a box) and
  Algorithm 1's goal yaw guesses.
- :mod:`~graspbench.tasks.pour`: pouring, Algorithm 3's pouring poses around the receiver and the tilt
  into them.
- :mod:`~graspbench.tasks.conditions`: which task, variant, object and receiver names are valid
  (the objects' ``roles``).
"""

from __future__ import annotations

from graspbench.tasks.conditions import objects_with_role, role_object, validate_condition
from graspbench.tasks.pick_place import (
    FIXTURE_OF_VARIANT,
    PickPlaceConfig,
    goal_pose_options,
    referential_yaw,
    sample_pick_place,
    yaw_offsets,
)
from graspbench.tasks.pour import PourConfig, PourGeometry, pour_poses, pour_radius, sample_pour, tilt_path
from graspbench.tasks.sampling import REGION_KEYS, SamplingRegion, TaskInstance, upright_pose

__all__ = [
    "FIXTURE_OF_VARIANT",
    "REGION_KEYS",
    "PickPlaceConfig",
    "PourConfig",
    "PourGeometry",
    "SamplingRegion",
    "TaskInstance",
    "goal_pose_options",
    "objects_with_role",
    "pour_poses",
    "pour_radius",
    "referential_yaw",
    "role_object",
    "sample_pick_place",
    "sample_pour",
    "tilt_path",
    "upright_pose",
    "validate_condition",
    "yaw_offsets",
]
