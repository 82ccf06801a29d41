"""Motion planning: one OMPL query (:mod:`~graspbench.planning.ompl`) and a whole task planned for
one grasp (:mod:`~graspbench.planning.pipeline`).

:class:`PlannerConfig` comes without OMPL; the other names load OMPL when first used, so that
configuration code can import this package cheaply.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from graspbench._lazy import lazy_getattr
from graspbench.planning.config import PlannerConfig, known_planners

if TYPE_CHECKING:
    from graspbench.planning.ompl import PLANNERS, PlanResult, densify, path_length, plan
    from graspbench.planning.pipeline import (
        Outcome,
        Segment,
        TaskPlanner,
        hand_path_length,
        home_configuration,
    )

__all__ = [
    "PLANNERS",
    "Outcome",
    "PlanResult",
    "PlannerConfig",
    "Segment",
    "TaskPlanner",
    "densify",
    "hand_path_length",
    "home_configuration",
    "known_planners",
    "path_length",
    "plan",
]

_LAZY = {
    "PLANNERS": "ompl",
    "PlanResult": "ompl",
    "densify": "ompl",
    "path_length": "ompl",
    "plan": "ompl",
    "Outcome": "pipeline",
    "Segment": "pipeline",
    "TaskPlanner": "pipeline",
    "hand_path_length": "pipeline",
    "home_configuration": "pipeline",
}


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
