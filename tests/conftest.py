"""Fixtures shared by the test modules: the mounted arm and the robot's MJCF model."""

from __future__ import annotations

import mujoco
import pytest

from graspbench.paths import lwa4_dir
from graspbench.robot.arm import ARMS, Arm, load_arm


@pytest.fixture(scope="session")
def arm() -> Arm:
    """The LWA4 at the default mount (the workcell's right arm), compiled once per session.

    Tests only read it or run FK/IK on it (both set every joint they use before computing).
    """
    return load_arm("lwa4")


@pytest.fixture(scope="session", params=sorted(ARMS))
def each_arm(request: pytest.FixtureRequest) -> Arm:
    """Every registered arm (the LWA4, the iiwa 14) at the default mount, for checks all arms pass."""
    return load_arm(request.param)


@pytest.fixture(scope="session")
def model() -> mujoco.MjModel:
    """``assets/lwa4_mjcf/lwa4.xml`` compiled as it is: the robot alone, base at the origin."""
    return mujoco.MjModel.from_xml_path(str(lwa4_dir() / "lwa4.xml"))
