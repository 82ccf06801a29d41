"""Motion-planning settings of a task (:class:`PlannerConfig`), importable without OMPL.

The settings are plain values; only checking a planner's name asks OMPL which planners exist
(:func:`known_planners`, on first use).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspbench.errors import ConfigError, UnknownNameError

__all__ = ["PlannerConfig", "known_planners"]


@dataclass(frozen=True)
class PlannerConfig:
    """Motion-planning settings of a task (lengths [m], angles [rad] unless noted).

    Attributes:
        name: OMPL geometric planner name (RRTConnect, RRT (the paper's), RRTstar, PRM, ...).
        time_limit_s: Wall-time cap of each OMPL segment [s] (a safety net above max_checks).
        max_checks: Budget of validity checks of each OMPL segment: the planning budget, a count
            rather than a clock so that a timeout does not depend on the machine's speed
            (ignored by PRM and PRMstar, whose budget is time_limit_s alone).
        simplify: Shortcut the OMPL paths.
        simplify_checks: Budget of validity checks of OMPL's path simplification: its limit, so
            that the simplified path depends on the seed alone, not on the machine's speed.
        simplify_time_s: Safety cap of the simplification [s], far above what the budget costs.
        resolution: OMPL's motion-validation resolution (fraction of the space's extent).
        validate_step_rad: Largest joint step of the final dense re-validation [rad].
        pregrasp_distance: Stand-off of the pre-grasp and retreat poses along the approach axis.
        lift_height: Height of the lift above the grasp and of the pre-place above the place pose.
        psi_step_deg: Arm-angle grid of the goal-configuration search [deg].
        max_goal_configs: Candidate goal configurations tried per stage before giving up.
        pour_tilt_deg: Extra tilt of the poured object beyond the pouring pose, planned as a
            straight tilt-and-back motion [deg]; 0 (the paper's task) ends at the pouring pose.
        return_home: Plan the final motion back to the home configuration.
    """

    name: str = "RRTConnect"
    time_limit_s: float = 30.0
    simplify: bool = True
    max_checks: int = 40000
    simplify_checks: int = 2000
    simplify_time_s: float = 10.0
    resolution: float = 0.005
    validate_step_rad: float = 0.02
    pregrasp_distance: float = 0.10
    lift_height: float = 0.10
    psi_step_deg: float = 10.0
    max_goal_configs: int = 8
    pour_tilt_deg: float = 0.0
    return_home: bool = True

    def __post_init__(self) -> None:
        planners = known_planners()
        if not isinstance(self.name, str) or self.name.lower() not in {p.lower() for p in planners}:
            raise UnknownNameError("planner", self.name, planners)
        for name in ("time_limit_s", "simplify_time_s", "resolution", "validate_step_rad", "psi_step_deg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"planner.{name} must be positive, got {v}")
        for name in ("pregrasp_distance", "lift_height", "pour_tilt_deg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"planner.{name} must be non-negative, got {v}")
        if self.max_checks <= 0:
            raise ConfigError(f"planner.max_checks must be positive, got {self.max_checks}")
        if self.simplify_checks < 0:
            raise ConfigError(f"planner.simplify_checks must be non-negative, got {self.simplify_checks}")
        if self.max_goal_configs <= 0:
            raise ConfigError(f"planner.max_goal_configs must be positive, got {self.max_goal_configs}")

    @property
    def ompl_name(self) -> str:
        """The OMPL class name of ``name`` (which is matched case-insensitively)."""
        return {p.lower(): p for p in known_planners()}[self.name.lower()]


def known_planners() -> tuple[str, ...]:
    """Names of OMPL's geometric planners (:data:`graspbench.planning.ompl.PLANNERS`).

    OMPL is imported here, on the first check of a planner name, not when this module is imported:
    configuration code can import :class:`PlannerConfig` without loading OMPL.
    """
    from graspbench.planning.ompl import PLANNERS

    return PLANNERS
