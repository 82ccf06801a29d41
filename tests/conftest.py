"""Fixtures shared by the test modules: the mounted arm and the robot's MJCF model; the physics marker."""

from __future__ import annotations

import mujoco
import pytest

from graspbench.paths import lwa4_dir
from graspbench.robot.arm import Arm, load_arm
from graspbench.robot.description import load_robot, robot_names

PHYSICS_MODULES = frozenset(
    {
        "test_sim_execute", "test_sim_model", "test_sim_particles", "test_sim_timing", "test_sim_checks",
        "test_sim_perturb", "test_execution", "test_regression", "test_trial", "test_multi_step",
        "test_iiwa14", "test_panda", "test_place_stop", "test_render", "test_sim_rollout",
        "test_sim_trace_checks",
    }
)  # fmt: skip
"""Test modules whose outcomes come from MuJoCo physics (executed verdicts, contacts, perturbed
executions, the iiwa's and the rendered executions, the regression study): marked ``physics``, the
tests that CI's second lane runs with the newest releases (``bash scripts/test.sh --newest``)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test of :data:`PHYSICS_MODULES` ``physics``."""
    for item in items:
        if item.module is not None and item.module.__name__.rsplit(".", 1)[-1] in PHYSICS_MODULES:
            item.add_marker(pytest.mark.physics)


@pytest.fixture(scope="session")
def arm() -> Arm:
    """The LWA4 at the default mount (the workcell's right arm), compiled once per session.

    Tests only read it or run FK/IK on it (both set every joint they use before computing).
    """
    return load_arm("lwa4")


SRS_ROBOTS = tuple(n for n in robot_names() if load_robot(n).ik == "srs")
"""The robots whose arm is S-R-S (the LWA4, the iiwa 14): solved by the analytic S-R-S IK."""


@pytest.fixture(scope="session", params=SRS_ROBOTS)
def each_arm(request: pytest.FixtureRequest) -> Arm:
    """Every S-R-S arm (the LWA4, the iiwa 14) at the default mount, for checks all such arms pass."""
    return load_arm(request.param)


@pytest.fixture(scope="session")
def model() -> mujoco.MjModel:
    """``assets/lwa4_mjcf/lwa4.xml`` compiled as it is: the robot alone, base at the origin."""
    return mujoco.MjModel.from_xml_path(str(lwa4_dir() / "lwa4.xml"))
