"""Structured-config schema of the Hydra CLI and its conversion to typed settings.

The schema (registered in Hydra's ConfigStore as ``graspbench_schema``) makes Hydra reject an
unknown key or a value of the wrong type at start-up. :func:`study_from_config` then turns the
composed config into plain frozen dataclasses (``StudySettings``, trial keys), checking every
name and range before any trial runs. Library code never sees a DictConfig.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING, DictConfig, OmegaConf

from graspbench.errors import ConfigError, UnknownNameError


@dataclass
class RobotConf:
    name: str = "lwa4"
    ready_pos: list[float] = field(default_factory=lambda: [0.30, -0.45, 1.10])


@dataclass
class SceneConf:
    mount_pos: list[float] = field(default_factory=lambda: [0.0, -0.10, 1.02])
    mount_rpy: list[float] = field(default_factory=lambda: [-1.5707963267948966, 0.0, 3.141592653589793])
    table_center: list[float] = field(default_factory=lambda: [0.60, -0.20])
    table_size: list[float] = field(default_factory=lambda: [0.70, 1.20])
    table_height: float = 0.72
    table_thickness: float = 0.04
    torso_center: list[float] = field(default_factory=lambda: [-0.06, 0.0, 0.60])
    torso_half_extents: list[float] = field(default_factory=lambda: [0.09, 0.09, 0.56])
    box_half_extents: list[float] = field(default_factory=lambda: [0.10, 0.10, 0.075])
    open_box_inner: list[float] = field(default_factory=lambda: [0.13, 0.13, 0.06])
    open_box_wall: float = 0.01
    clearance: float = 0.002


@dataclass
class PickPlaceConf:
    region_x: list[float] = field(default_factory=lambda: [0.35, 0.80])
    region_y: list[float] = field(default_factory=lambda: [-0.70, 0.15])
    min_separation: float = 0.20
    edge_margin: float = 0.08
    goal_yaw_steps: int = 8
    max_resample: int = 50


@dataclass
class PourConf:
    region_x: list[float] = field(default_factory=lambda: [0.35, 0.80])
    region_y: list[float] = field(default_factory=lambda: [-0.70, 0.15])
    min_separation: float = 0.25
    edge_margin: float = 0.10
    n_guesses: int = 16
    tilts_deg: list[float] = field(default_factory=lambda: [0.0, 15.0, 30.0])
    delta: float = 0.03
    max_resample: int = 50


@dataclass
class TaskConf:
    pick_place: PickPlaceConf = field(default_factory=PickPlaceConf)
    pour: PourConf = field(default_factory=PourConf)


@dataclass
class PlannerConf:
    name: str = "RRTConnect"
    time_limit_s: float = 1.0
    simplify: bool = True
    resolution: float = 0.005
    validate_step_rad: float = 0.02
    pregrasp_distance: float = 0.10
    lift_height: float = 0.10
    psi_step_deg: float = 10.0
    max_goal_configs: int = 8
    pour_tilt_deg: float = 0.0
    return_home: bool = True


@dataclass
class GraspsConf:
    side_angles: int = 12
    side_heights: list[float] = field(default_factory=lambda: [0.3, 0.5, 0.7])
    min_side_height: float = 0.055
    top_angles: int = 12
    top_depth: float = 0.05
    margin: float = 0.03
    clearance: float = 0.005


@dataclass
class MetricConf:
    psi_step_deg: float = 10.0
    exist_psi_step_deg: float = 20.0
    grasps: GraspsConf = field(default_factory=GraspsConf)


@dataclass
class ExecutorConf:
    kind: str = "local"
    workers: int = 0
    address: str | None = None


@dataclass
class StudyConf:
    task: str = MISSING
    variant: str = MISSING
    objects: list[str] = MISSING
    receivers: list[str] = field(default_factory=list)


@dataclass
class OutputConf:
    run_dir: str = "runs/paper"
    report_dir: str = "results/paper"
    progress: bool = True


@dataclass
class AppConf:
    robot: RobotConf = field(default_factory=RobotConf)
    scene: SceneConf = field(default_factory=SceneConf)
    task: TaskConf = field(default_factory=TaskConf)
    planner: PlannerConf = field(default_factory=PlannerConf)
    metric: MetricConf = field(default_factory=MetricConf)
    executor: ExecutorConf = field(default_factory=ExecutorConf)
    object: Any = None
    name: str = "paper"
    trials: int = 250
    seed: int = 0
    selections: list[str] = field(default_factory=lambda: ["start", "goal", "avg", "worst", "random"])
    studies: list[StudyConf] = field(default_factory=list)
    output: OutputConf = field(default_factory=OutputConf)


def register_schema() -> None:
    """Register the schema in Hydra's ConfigStore (idempotent)."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="graspbench_schema", node=AppConf)


@dataclass(frozen=True)
class Study:
    """A parsed study: typed settings, trial keys and how to run them."""

    name: str
    settings: Any  # StudySettings
    keys: tuple[Any, ...]  # TrialKey
    executor: str
    workers: int
    address: str | None
    run_dir: str
    report_dir: str
    progress: bool
    meta: dict[str, Any]


def _tuple(v: Any) -> tuple[Any, ...]:
    return tuple(v) if v is not None else ()


def study_from_config(cfg: DictConfig | dict[str, Any]) -> Study:
    """Turn a composed config into a :class:`Study`, validating every value.

    Raises:
        ConfigError / UnknownNameError: for a bad value, naming it and the valid choices.
    """
    from graspbench.experiment.trial import MetricConfig, StudySettings, TrialKey, validate_key
    from graspbench.grasps import GraspConfig
    from graspbench.planning.pipeline import PlannerConfig
    from graspbench.robot.arm import ARMS
    from graspbench.tasks.pick_place import PickPlaceConfig
    from graspbench.tasks.pour import PourConfig
    from graspbench.world.scene import SceneConfig

    c: dict[str, Any] = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)  # type: ignore[assignment]
    c.pop("hydra", None)
    if c["robot"]["name"] not in ARMS:
        raise UnknownNameError("robot", c["robot"]["name"], ARMS)
    if int(c["trials"]) <= 0:
        raise ConfigError(f"trials must be a positive integer, got {c['trials']}")
    if int(c["seed"]) < 0:
        raise ConfigError(f"seed must be non-negative, got {c['seed']}")
    sc = c["scene"]
    scene = SceneConfig(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in sc.items()})
    pp = PickPlaceConfig(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in c["task"]["pick_place"].items()})
    po = PourConfig(**{k: (tuple(v) if isinstance(v, list) else v) for k, v in c["task"]["pour"].items()})
    pl = dict(c["planner"])
    planner = PlannerConfig(planner=pl.pop("name"), **pl)
    gr = {k: (tuple(v) if isinstance(v, list) else v) for k, v in c["metric"]["grasps"].items()}
    settings = StudySettings(
        robot=c["robot"]["name"],
        scene=scene,
        pick_place=pp,
        pour=po,
        grasps=GraspConfig(**gr),
        planner=planner,
        metric=MetricConfig(
            psi_step_deg=float(c["metric"]["psi_step_deg"]),
            exist_psi_step_deg=float(c["metric"]["exist_psi_step_deg"]),
        ),
        selections=_tuple(c["selections"]),
        ready_pos=tuple(c["robot"]["ready_pos"]),  # type: ignore[arg-type]
    )
    ex = c["executor"]
    if ex["kind"] not in ("local", "serial", "ray"):
        raise UnknownNameError("executor", ex["kind"], ("local", "serial", "ray"))
    if int(ex["workers"]) < 0:
        raise ConfigError(f"executor.workers must be >= 0 (0 = all cores), got {ex['workers']}")
    only_object = c["object"]["name"] if isinstance(c.get("object"), dict) else None
    if not c["studies"]:
        raise ConfigError("the config defines no study (studies: [])")
    keys = []
    for st in c["studies"]:
        objects = list(st["objects"])
        if only_object is not None:
            objects = [o for o in objects if o == only_object]
        receivers = list(st.get("receivers") or [])
        if st["task"] == "pour" and not receivers:
            raise ConfigError("a pour study needs at least one receiver (studies[].receivers)")
        for obj in objects:
            for rec in receivers or [None]:
                for i in range(int(c["trials"])):
                    key = TrialKey(st["task"], st["variant"], obj, rec, i, int(c["seed"]))
                    if i == 0:
                        validate_key(key)
                    keys.append(key)
    if not keys:
        raise ConfigError(f"no trial to run: object={only_object!r} is in none of the studies")
    meta = {"name": c["name"], "config": c}
    out = c["output"]
    return Study(
        name=c["name"],
        settings=settings,
        keys=tuple(keys),
        executor=ex["kind"],
        workers=int(ex["workers"]),
        address=ex.get("address"),
        run_dir=out["run_dir"],
        report_dir=out["report_dir"],
        progress=bool(out["progress"]),
        meta=meta,
    )
