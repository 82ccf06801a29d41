"""Structured-config schema of the Hydra CLI and its conversion to typed settings.

The schema (registered in Hydra's ConfigStore as ``graspbench_schema``) makes Hydra reject an
unknown key or a value of the wrong type at start-up. :func:`study_from_config` then turns the
composed config into plain frozen dataclasses (``StudySettings``, trial keys), checking every
name and range before any trial runs. Library code never sees a DictConfig.
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING, DictConfig, OmegaConf

from graspbench.errors import ConfigError, UnknownNameError


def _schema(cls: type, name: str) -> type:
    """A Hydra schema dataclass mirroring a frozen settings dataclass (tuples become lists).

    The settings classes stay the single source of field names, types and defaults; the schema
    only lets OmegaConf check keys and types at composition time.
    """
    hints = typing.get_type_hints(cls)
    specs: list[tuple[str, Any, Any]] = []
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        factory: Any = f.default_factory
        default = f.default if f.default is not dataclasses.MISSING else factory()
        origin = typing.get_origin(hint)
        if origin is tuple:
            args = [a for a in typing.get_args(hint) if a is not Ellipsis]
            elem = args[0] if args else Any
            make: Any = functools.partial(list, default)
            specs.append((f.name, list[elem], field(default_factory=make)))  # type: ignore[valid-type]
        elif dataclasses.is_dataclass(default):
            continue  # nested settings are not part of these flat groups
        else:
            specs.append((f.name, hint, field(default=default)))
    return dataclasses.make_dataclass(name, specs)


def _schemas() -> dict[str, type]:
    from graspbench.grasps import GraspConfig
    from graspbench.planning.pipeline import PlannerConfig
    from graspbench.tasks.pick_place import PickPlaceConfig
    from graspbench.tasks.pour import PourConfig
    from graspbench.world.scene import SceneConfig

    return {
        "scene": _schema(SceneConfig, "SceneConf"),
        "pick_place": _schema(PickPlaceConfig, "PickPlaceConf"),
        "pour": _schema(PourConfig, "PourConf"),
        "planner": _schema(PlannerConfig, "PlannerConf"),
        "grasps": _schema(GraspConfig, "GraspsConf"),
    }


@dataclass
class RobotConf:
    name: str = "lwa4"
    ready_pos: list[float] = field(default_factory=lambda: [0.30, -0.45, 1.10])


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


def app_schema() -> type:
    """The whole config's schema (built from the settings dataclasses)."""
    sch = _schemas()
    task = dataclasses.make_dataclass(
        "TaskConf",
        [
            ("pick_place", sch["pick_place"], field(default_factory=sch["pick_place"])),
            ("pour", sch["pour"], field(default_factory=sch["pour"])),
        ],
    )
    metric = dataclasses.make_dataclass(
        "MetricConf",
        [
            ("psi_step_deg", float, field(default=10.0)),
            ("exist_psi_step_deg", float, field(default=20.0)),
            ("grasps", sch["grasps"], field(default_factory=sch["grasps"])),
        ],
    )
    return dataclasses.make_dataclass(
        "AppConf",
        [
            ("robot", RobotConf, field(default_factory=RobotConf)),
            ("scene", sch["scene"], field(default_factory=sch["scene"])),
            ("task", task, field(default_factory=task)),
            ("planner", sch["planner"], field(default_factory=sch["planner"])),
            ("metric", metric, field(default_factory=metric)),
            ("executor", ExecutorConf, field(default_factory=ExecutorConf)),
            ("object", Any, field(default=None)),
            ("name", str, field(default="paper")),
            ("trials", int, field(default=250)),
            ("seed", int, field(default=0)),
            (
                "selections",
                list[str],
                field(default_factory=lambda: ["start", "goal", "avg", "worst", "random"]),
            ),
            ("studies", list[StudyConf], field(default_factory=list)),
            ("output", OutputConf, field(default_factory=OutputConf)),
        ],
    )


def register_schema() -> None:
    """Register the schema in Hydra's ConfigStore (idempotent)."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="graspbench_schema", node=app_schema())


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


_T = typing.TypeVar("_T")


def _build(cls: type[_T], values: dict[str, Any]) -> _T:
    """A settings dataclass from a config section (lists become tuples)."""
    kwargs: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items()}
    return cls(**kwargs)


def _container(cfg: DictConfig | dict[str, Any]) -> dict[str, Any]:
    """A plain, resolved dict of a config."""
    out = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    if not isinstance(out, dict):
        raise ConfigError("the configuration must be a mapping")
    return {str(k): v for k, v in out.items()}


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

    c: dict[str, Any] = _container(cfg)
    c.pop("hydra", None)
    if c["robot"]["name"] not in ARMS:
        raise UnknownNameError("robot", c["robot"]["name"], ARMS)
    if int(c["trials"]) <= 0:
        raise ConfigError(f"trials must be a positive integer, got {c['trials']}")
    if int(c["seed"]) < 0:
        raise ConfigError(f"seed must be non-negative, got {c['seed']}")
    settings = StudySettings(
        robot=c["robot"]["name"],
        scene=_build(SceneConfig, c["scene"]),
        pick_place=_build(PickPlaceConfig, c["task"]["pick_place"]),
        pour=_build(PourConfig, c["task"]["pour"]),
        grasps=_build(GraspConfig, c["metric"]["grasps"]),
        planner=_build(PlannerConfig, c["planner"]),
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
