"""A robot described by data: ``configs/robot/<name>.yaml`` → :class:`RobotDescription`.

A robot file names its MJCF (the arm, holding the gripper or joined to a separate gripper MJCF
with ``MjSpec.attach`` at a site of the arm), the arm joints, the grasp site, the gripper kind, the
IK solver, the arm's joint speed and acceleration limits and the gripper's force. The same file is
the ``robot`` option of the Hydra config (``robot=<name>``), which adds ``ready_pos``, the study's
home posture. Keys (every value's source is stated as a comment in the file):

- ``name``: the robot's name, equal to the file's name.
- ``mjcf``: the robot's MJCF, relative to graspbench's ``assets/`` folder (or absolute).
- ``gripper_mjcf`` / ``attach_site``: a gripper MJCF attached at the arm's site ``attach_site``
  (both ``null`` when ``mjcf`` holds the gripper already).
- ``arm_joints``: the 7 arm joints, base to flange; they must be the first 7 qpos entries.
- ``grasp_site``: the site whose pose a grasp gives (z: approach axis, x: closing direction).
- ``gripper``: one of :data:`GRIPPERS`; ``ik``: one of :data:`IK_SOLVERS`.
- ``velocity_limits`` [rad/s], ``acceleration_limits`` [rad/s²]: 7 values each, for the executed
  trajectories.
- ``gripper_force``: ``three_finger``: the proximal and distal finger joint torque limits [N·m];
  ``parallel_jaw``: the continuous grip force [N].
- ``grasp_margin``: how far the gripper's preshape opens beyond the object's width [m] (a hand-specific
  clearance: the three-finger hand's wide opening affords 3 cm, the Franka hand's 83 mm a few mm);
  ``metric.grasps.margin`` overrides it for a study.
- ``place_stop`` (optional, default false): the executed put-down stops once the support carries the
  held object (``execute.place_stop``, which overrides it for a study).

This module reads and checks files only; :func:`graspbench.robot.arm.robot_spec` builds the model.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import yaml

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.paths import assets_dir, configs_dir

__all__ = [
    "GRIPPERS",
    "IK_SOLVERS",
    "RobotDescription",
    "load_robot",
    "robot_file",
    "robot_names",
]

GRIPPERS: tuple[str, ...] = ("three_finger", "parallel_jaw")
"""Gripper kinds: graspbench's three-finger hand (a simplified Schunk SDH) and a two-jaw gripper."""

IK_SOLVERS: tuple[str, ...] = ("srs", "panda", "numeric")
"""IK solvers: analytic S-R-S over the arm angle, the Panda's analytic IK over its last joint, mink."""

GRIPPER_FORCE_LENGTH: dict[str, int] = {"three_finger": 2, "parallel_jaw": 1}
"""Values of ``gripper_force`` per gripper kind (torques proximal, distal [N·m]; grip force [N])."""

N_ARM_JOINTS = 7
"""Arm joints a robot file names (graspbench's arms are 7-DOF)."""

MAX_GRASP_MARGIN_M = 0.1
"""Upper bound of ``grasp_margin`` [m] (wider than any gripper's opening beyond an object)."""

STUDY_KEYS: tuple[str, ...] = ("ready_pos",)
"""Keys of a robot file that belong to the study rather than to the robot (the home posture)."""


@dataclass(frozen=True)
class RobotDescription:
    """What graspbench needs to know of a robot, read from its file.

    Attributes:
        name: The robot's name (its file's name).
        mjcf: The robot's MJCF (absolute path).
        gripper_mjcf: A gripper MJCF attached at ``attach_site`` (absolute path), or ``None``.
        attach_site: Site of the arm where ``gripper_mjcf`` is attached, or ``None``.
        arm_joints: The 7 arm joints, base to flange.
        grasp_site: Site whose pose a grasp gives.
        gripper: Gripper kind (:data:`GRIPPERS`).
        ik: IK solver (:data:`IK_SOLVERS`).
        velocity_limits: Joint speed limits of the arm (7) [rad/s].
        acceleration_limits: Joint acceleration limits of the arm (7) [rad/s²].
        gripper_force: ``three_finger``: (proximal, distal) finger torque limits [N·m];
            ``parallel_jaw``: (continuous grip force,) [N].
        grasp_margin: Opening of the gripper's preshape beyond the object's width [m].
        place_stop: The executed put-down is guarded: it stops once the support carries the held
            object (:class:`~graspbench.sim.config.ExecConfig` ``place_stop``).
    """

    name: str
    mjcf: str
    arm_joints: tuple[str, ...]
    grasp_site: str
    gripper: str
    ik: str
    velocity_limits: tuple[float, ...]
    acceleration_limits: tuple[float, ...]
    gripper_force: tuple[float, ...]
    grasp_margin: float
    gripper_mjcf: str | None = None
    attach_site: str | None = None
    place_stop: bool = False

    def __post_init__(self) -> None:
        where = f"robot {self.name!r}"
        if self.gripper not in GRIPPERS:
            raise ConfigError(
                f"{where}: gripper {self.gripper!r} is not a gripper kind; valid: {', '.join(GRIPPERS)}"
            )
        if self.ik not in IK_SOLVERS:
            raise ConfigError(f"{where}: ik {self.ik!r} is not an IK solver; valid: {', '.join(IK_SOLVERS)}")
        if len(self.arm_joints) != N_ARM_JOINTS or len(set(self.arm_joints)) != N_ARM_JOINTS:
            raise ConfigError(
                f"{where}: arm_joints must name {N_ARM_JOINTS} distinct joints (base to flange), got "
                f"{list(self.arm_joints)}"
            )
        for key in ("velocity_limits", "acceleration_limits"):
            _positive_vector(where, key, getattr(self, key), N_ARM_JOINTS)
        _positive_vector(where, "gripper_force", self.gripper_force, GRIPPER_FORCE_LENGTH[self.gripper])
        if not (math.isfinite(self.grasp_margin) and 0 <= self.grasp_margin < MAX_GRASP_MARGIN_M):
            raise ConfigError(
                f"{where}: grasp_margin must be a number in [0, {MAX_GRASP_MARGIN_M}) m, "
                f"got {self.grasp_margin!r}"
            )
        if not isinstance(self.place_stop, bool):
            raise ConfigError(f"{where}: place_stop must be true or false, got {self.place_stop!r}")
        if (self.gripper_mjcf is None) != (self.attach_site is None):
            raise ConfigError(
                f"{where}: gripper_mjcf and attach_site go together (a gripper MJCF is attached at a "
                f"site of the arm); got gripper_mjcf={self.gripper_mjcf!r}, attach_site={self.attach_site!r}"
            )
        for key in ("mjcf", "gripper_mjcf"):
            path = getattr(self, key)
            if path is not None and not Path(path).is_file():
                raise ConfigError(f"{where}: {key} file not found: {path}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], where: str = "robot") -> RobotDescription:
        """A description from a robot file's mapping (``ready_pos`` and the like are skipped).

        Args:
            values: The file's keys.
            where: How to name the file in messages.

        Raises:
            ConfigError: for an unknown or missing key, or a value of the wrong type, naming the
                valid keys or values.
        """
        known = [f.name for f in fields(cls)]
        optional = ("gripper_mjcf", "attach_site", "place_stop")
        required = [f.name for f in fields(cls) if f.name not in optional]
        unknown = sorted(set(values) - set(known) - set(STUDY_KEYS))
        if unknown:
            raise ConfigError(
                f"{where}: unknown key(s) {', '.join(unknown)}; valid keys: "
                f"{', '.join([*known, *STUDY_KEYS])}"
            )
        missing = [k for k in required if values.get(k) in (None, "???")]
        if missing:
            raise ConfigError(
                f"{where}: missing key(s) {', '.join(missing)}; a robot file needs {', '.join(required)}"
            )
        kwargs: dict[str, Any] = {}
        for key in known:
            v = values.get(key)
            if key == "place_stop":  # optional; __post_init__ checks the value
                kwargs[key] = False if v is None else v
            elif key == "grasp_margin":
                if not isinstance(v, (int, float)) or isinstance(v, bool):
                    raise ConfigError(f"{where}: grasp_margin must be a number [m], got {v!r}")
                kwargs[key] = float(v)
            elif key in ("name", "grasp_site", "gripper", "ik", "mjcf", "gripper_mjcf", "attach_site"):
                if v is not None and not isinstance(v, str):
                    raise ConfigError(f"{where}: {key} must be a string, got {v!r}")
                kwargs[key] = v
            elif key == "arm_joints":
                if not isinstance(v, (list, tuple)) or not all(isinstance(j, str) for j in v):
                    raise ConfigError(f"{where}: arm_joints must be a list of joint names, got {v!r}")
                kwargs[key] = tuple(v)
            else:
                if not isinstance(v, (list, tuple)) or not all(_is_number(x) for x in v):
                    raise ConfigError(f"{where}: {key} must be a list of numbers, got {v!r}")
                kwargs[key] = tuple(float(x) for x in v)
        kwargs["mjcf"] = _asset_path(kwargs["mjcf"])
        if kwargs["gripper_mjcf"] is not None:
            kwargs["gripper_mjcf"] = _asset_path(kwargs["gripper_mjcf"])
        return cls(**kwargs)

    def file_values(self) -> dict[str, Any]:
        """The description as a robot file's keys (paths as given: relative to ``assets/`` if inside)."""
        out: dict[str, Any] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("mjcf", "gripper_mjcf") and v is not None:
                v = _shown_asset(v)
            out[f.name] = list(v) if isinstance(v, tuple) else v
        return out


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _positive_vector(where: str, key: str, values: tuple[float, ...], n: int) -> None:
    if len(values) != n or not all(math.isfinite(v) and v > 0 for v in values):
        raise ConfigError(f"{where}: {key} must be {n} positive finite number(s), got {list(values)}")


def _asset_path(path: str) -> str:
    """A path of a robot file: absolute, or relative to graspbench's ``assets/`` folder."""
    p = Path(path).expanduser()
    return str(p if p.is_absolute() else assets_dir() / p)


def _shown_asset(path: str) -> str:
    p, root = Path(path), assets_dir()
    return str(p.relative_to(root)) if p.is_relative_to(root) else str(p)


def robots_dir() -> Path:
    """The folder of the robot files (``configs/robot/``)."""
    return configs_dir() / "robot"


def robot_names() -> tuple[str, ...]:
    """Names of the robots graspbench knows (its ``configs/robot/*.yaml``), sorted."""
    return tuple(sorted(p.stem for p in robots_dir().glob("*.yaml")))


def robot_file(name: str) -> Path:
    """The file of a robot.

    Raises:
        UnknownNameError: for a name without a file, naming the known robots.
    """
    path = robots_dir() / f"{name}.yaml"
    if not isinstance(name, str) or not name or "/" in name or not path.is_file():
        raise UnknownNameError("robot", name, robot_names())
    return path


def read_robot_file(path: Path) -> dict[str, Any]:
    """The mapping of a robot file.

    Raises:
        ConfigError: if the file is unreadable or not a YAML mapping.
    """
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ConfigError(f"robot file {path} is not readable YAML: {first}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"robot file {path} must be a mapping of robot keys, got {type(data).__name__}")
    return data


@functools.cache
def load_robot(name: str) -> RobotDescription:
    """The description of a known robot, from ``configs/robot/<name>.yaml`` (cached).

    Raises:
        UnknownNameError: for an unknown robot.
        ConfigError: for a malformed robot file.
    """
    path = robot_file(name)
    values = read_robot_file(path)
    if values.get("name") != name:
        raise ConfigError(
            f"robot file {path}: name must equal the file's name {name!r}, got {values.get('name')!r}"
        )
    return RobotDescription.from_mapping(values, f"robot file {path}")


def as_description(robot: str | RobotDescription) -> RobotDescription:
    """A robot given by name or by description, as a description."""
    return robot if isinstance(robot, RobotDescription) else load_robot(robot)
