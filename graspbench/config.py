"""Structured-config schema of the Hydra CLI and its conversion to typed settings.

The schema (registered in Hydra's ConfigStore as ``graspbench_schema``) makes Hydra reject an
unknown key or a value of the wrong type at start-up. It is derived from the settings dataclasses
(:class:`~graspbench.experiment.settings.StudySettings` and the configs it holds), which are the
single source of field names, types and defaults. :func:`study_from_config` then turns the
composed config into those frozen dataclasses and the trial keys, checking every name, range and
object file before any trial runs. Library code never sees a DictConfig.

Config keys beside the groups: ``name``, ``trials``, ``seed``, ``selections``, ``studies``,
``object_dirs`` (further folders of object YAMLs, relative to the working folder, e.g.
``object_dirs=[my_objects]``; :func:`register_object_dirs` makes their objects options of the
``object`` group too, so ``object=<name>`` takes them), ``output``. The ``execute`` group chooses
the executed verdict: ``execute=physics`` (the default: every successful plan is executed in MuJoCo
physics, its settings and thresholds the fields of :class:`~graspbench.sim.config.ExecConfig`;
verdict stability's perturbed executions under ``execute.perturb``,
:class:`~graspbench.sim.config.PerturbConfig`) or
``execute=none`` (``execute: null``, plans are judged only).
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import MISSING, DictConfig, OmegaConf

from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment.key import TrialKey
from graspbench.experiment.runner import EXECUTORS
from graspbench.experiment.settings import StudySettings
from graspbench.grasps import GraspConfig, generate_grasps, grasp_margin
from graspbench.metric import MetricConfig
from graspbench.planning.config import PlannerConfig
from graspbench.robot.arm import check_robot
from graspbench.robot.description import (
    RobotDescription,
    load_robot,
    read_robot_file,
    robot_names,
    robots_dir,
)
from graspbench.robot.gripper import gripper_opening
from graspbench.sim.config import ExecConfig, PerturbConfig
from graspbench.tasks.conditions import takes_receiver, validate_condition
from graspbench.tasks.multi_step import check_steps
from graspbench.tasks.pick_place import PickPlaceConfig
from graspbench.tasks.pour import PourConfig
from graspbench.tasks.sampling import REGION_KEYS, SamplingRegion
from graspbench.vocabulary import STEP_SEPARATOR, goal_state_of
from graspbench.world.catalog import is_builtin_object, load_object, load_object_file, object_file, shown_path
from graspbench.world.scene import SceneConfig

__all__ = [
    "Study",
    "app_schema",
    "identity_config",
    "register_object_dirs",
    "register_schema",
    "robot_from_config",
    "study_from_config",
]

_DEFAULTS = StudySettings()
"""The settings' defaults, which the schema's defaults are read from."""


def _list_field(hint: Any, default: Any) -> tuple[Any, Any]:
    """A schema field for a tuple-typed setting: ``list[elem]`` with the tuple's items as default."""
    args = [a for a in typing.get_args(hint) if a is not Ellipsis]
    elem = args[0] if args else Any
    return list[elem], field(default_factory=functools.partial(list, default))  # type: ignore[valid-type]


ROBOT_EXEC_FIELDS: tuple[str, ...] = (
    "velocity_limits",
    "acceleration_limits",
    "finger_torque_proximal",
    "finger_torque_distal",
    "place_stop",
)
"""Execution settings the robot's file gives (joint limits, gripper force, guarded put-down) unless
set under ``execute``: ``null`` in the schema, filled from the robot by :func:`study_from_config`."""


def _schema(cls: type, name: str, default: Any = None, from_robot: tuple[str, ...] = ()) -> type:
    """A Hydra schema dataclass mirroring a frozen settings dataclass.

    Tuples become lists; a nested :class:`~graspbench.tasks.sampling.SamplingRegion` becomes its
    flat task keys (:data:`~graspbench.tasks.sampling.REGION_KEYS`); other nested dataclasses are
    left to their own group.

    Args:
        cls: The settings dataclass.
        name: Name of the schema class.
        default: The instance whose values are the defaults (default: ``cls()``).
        from_robot: Fields whose default is ``None``: the robot's value (:data:`ROBOT_EXEC_FIELDS`).
    """
    hints = typing.get_type_hints(cls)
    instance = cls() if default is None else default
    specs: list[tuple[str, Any, Any]] = []
    for f in dataclasses.fields(cls):
        hint, value = hints[f.name], getattr(instance, f.name)
        if f.name in from_robot:
            elem = _list_field(hint, ())[0] if typing.get_origin(hint) is tuple else hint
            specs.append((f.name, elem | None, field(default=None)))
        elif isinstance(value, SamplingRegion):
            region_hints = typing.get_type_hints(SamplingRegion)
            for key, attr in REGION_KEYS.items():
                sub_hint, sub_value = region_hints[attr], getattr(value, attr)
                if typing.get_origin(sub_hint) is tuple:
                    specs.append((key, *_list_field(sub_hint, sub_value)))
                else:
                    specs.append((key, sub_hint, field(default=sub_value)))
        elif typing.get_origin(hint) is tuple:
            specs.append((f.name, *_list_field(hint, value)))
        elif dataclasses.is_dataclass(value):
            continue  # nested settings are groups of their own
        else:
            specs.append((f.name, hint, field(default=value)))
    return dataclasses.make_dataclass(name, specs)


@dataclass
class ExecutorConf:
    kind: str = "local"
    workers: int = 0
    address: str | None = None


@dataclass
class StudyConf:
    task: str = MISSING
    variant: str = ""
    objects: list[str] = MISSING
    receivers: list[str] = field(default_factory=list)
    steps: list[str] = field(default_factory=list)


@dataclass
class OutputConf:
    """Where a study writes (paths relative to the working folder).

    Attributes:
        run_dir: The run folder: ``meta.json`` and the records.
        report_dir: The report folder: tables, plots, ``report.md`` (by default ``report/`` in the
            run folder).
        overwrite_report: Write the report even into a folder that holds a README, the records of
            another study or a report of another study (such as the committed ``results/paper/``);
            without it such a folder is refused before any trial runs.
        progress: Show a progress bar.
    """

    run_dir: str = "runs/${name}"
    report_dir: str = "${output.run_dir}/report"
    overwrite_report: bool = False
    progress: bool = True


def app_schema() -> type:
    """The whole config's schema, built from the settings dataclasses."""
    pick_place = _schema(PickPlaceConfig, "PickPlaceConf", _DEFAULTS.pick_place)
    pour = _schema(PourConfig, "PourConf", _DEFAULTS.pour)
    grasps = _schema(GraspConfig, "GraspsConf", _DEFAULTS.grasps)
    scene = _schema(SceneConfig, "SceneConf", _DEFAULTS.scene)
    planner = _schema(PlannerConfig, "PlannerConf", _DEFAULTS.planner)
    task = dataclasses.make_dataclass(
        "TaskConf",
        [
            ("pick_place", pick_place, field(default_factory=pick_place)),
            ("pour", pour, field(default_factory=pour)),
        ],
    )
    metric_base = _schema(MetricConfig, "MetricBaseConf", _DEFAULTS.metric)
    metric = dataclasses.make_dataclass(
        "MetricConf",
        [("grasps", grasps, field(default_factory=grasps))],
        bases=(metric_base,),
    )
    exec_defaults = _DEFAULTS.execute or ExecConfig()
    perturb = _schema(PerturbConfig, "PerturbConf", exec_defaults.perturb)
    execute = dataclasses.make_dataclass(
        "ExecuteConf",
        [("perturb", perturb, field(default_factory=perturb))],
        bases=(_schema(ExecConfig, "ExecuteBaseConf", exec_defaults, ROBOT_EXEC_FIELDS),),
    )
    robot = dataclasses.make_dataclass(
        "RobotConf",
        [
            ("name", str, field(default=_DEFAULTS.robot_description.name)),
            ("mjcf", str, field(default=MISSING)),
            ("gripper_mjcf", str | None, field(default=None)),
            ("attach_site", str | None, field(default=None)),
            ("arm_joints", list[str], field(default=MISSING)),
            ("grasp_site", str, field(default=MISSING)),
            ("gripper", str, field(default=MISSING)),
            ("ik", str, field(default=MISSING)),
            ("velocity_limits", list[float], field(default=MISSING)),
            ("acceleration_limits", list[float], field(default=MISSING)),
            ("gripper_force", list[float], field(default=MISSING)),
            ("grasp_margin", float, field(default=MISSING)),
            ("place_stop", bool, field(default=False)),
            ("ready_pos", *_list_field(tuple[float, ...], _DEFAULTS.ready_pos)),
        ],
    )
    return dataclasses.make_dataclass(
        "AppConf",
        [
            ("robot", robot, field(default_factory=robot)),
            ("scene", scene, field(default_factory=scene)),
            ("task", task, field(default_factory=task)),
            ("planner", planner, field(default_factory=planner)),
            ("metric", metric, field(default_factory=metric)),
            ("executor", ExecutorConf, field(default_factory=ExecutorConf)),
            ("execute", execute | None, field(default_factory=execute)),
            ("object", Any, field(default=None)),
            ("object_dirs", *_list_field(tuple[str, ...], _DEFAULTS.object_dirs)),
            ("name", str, field(default="paper")),
            ("trials", int, field(default=250)),
            ("seed", int, field(default=0)),
            ("selections", *_list_field(tuple[str, ...], _DEFAULTS.selections)),
            ("studies", list[StudyConf], field(default_factory=list)),
            ("output", OutputConf, field(default_factory=OutputConf)),
        ],
    )


def register_schema() -> None:
    """Register the schema in Hydra's ConfigStore (idempotent)."""
    ConfigStore.instance().store(name="graspbench_schema", node=app_schema())


OBJECT_DIRS_PROVIDER = "object_dirs"
"""The ConfigStore provider of the ``object`` options that :func:`register_object_dirs` adds."""


def register_object_dirs(object_dirs: typing.Iterable[str]) -> None:
    """Make the objects of ``object_dirs`` options of the ``object`` group, so ``object=<name>`` takes them.

    Each ``*.yaml`` of the folders (relative ones from the working folder) is stored in Hydra's
    ConfigStore as ``object/<its name>``, beside the files of ``configs/object/``. Nothing is refused
    here: a folder that does not exist or a file named like a built-in object is skipped (and a file
    that is not a YAML mapping stored by its name only), for :func:`study_from_config` to report in
    one line.

    Args:
        object_dirs: The ``object_dirs`` setting.
    """
    store = ConfigStore.instance()
    for d in object_dirs:
        folder = Path(str(d)).expanduser()
        if not folder.is_dir():
            continue
        for path in sorted(folder.glob("*.yaml")):
            if is_builtin_object(path.stem):
                continue  # refused as defined twice, by the catalog
            try:
                data = yaml.safe_load(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, yaml.YAMLError):
                data = None
            node = data if isinstance(data, dict) and data else {"name": path.stem}
            store.store(group="object", name=path.stem, node=node, provider=OBJECT_DIRS_PROVIDER)


@dataclass(frozen=True)
class Study:
    """A parsed study: typed settings, trial keys and how to run them.

    Attributes:
        name: Study name (``name``).
        settings: Everything a trial depends on besides its key.
        keys: Every trial of the study, in (study, object, receiver, trial) order.
        executor: ``local``, ``serial`` or ``ray``.
        workers: Worker processes (0: all cores).
        address: Ray cluster address, or ``None`` for a local Ray.
        run_dir: Folder of the records (relative to the working folder).
        report_dir: Folder of the tables, plots and report.
        overwrite_report: The report may go into a folder holding other results.
        progress: Show a progress bar.
    """

    name: str
    settings: StudySettings
    keys: tuple[TrialKey, ...]
    executor: str
    workers: int
    address: str | None
    run_dir: str
    report_dir: str
    overwrite_report: bool
    progress: bool


_T = typing.TypeVar("_T")


def _build(cls: type[_T], values: dict[str, Any]) -> _T:
    """A settings dataclass from a config section (lists become tuples)."""
    kwargs: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items()}
    return cls(**kwargs)


def _task_config(cls: type[_T], values: dict[str, Any], section: str) -> _T:
    """A task's settings from its flat config section: the region keys become its SamplingRegion."""
    region = SamplingRegion.from_flat(values, section)
    rest = {k: v for k, v in values.items() if k not in REGION_KEYS}
    return _build(cls, {**rest, "region": region})


def _container(cfg: DictConfig | dict[str, Any]) -> dict[str, Any]:
    """A plain, resolved dict of a config."""
    out = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    if not isinstance(out, dict):
        raise ConfigError("the configuration must be a mapping")
    return {str(k): v for k, v in out.items()}


def _group_choice(c: dict[str, Any], group: str) -> str | None:
    """The option of a config group that was chosen (``<group>=<option>``), if known."""
    choices = (
        c.get("hydra", {}).get("runtime", {}).get("choices", {}) if isinstance(c.get("hydra"), dict) else {}
    )
    if choices.get(group):
        return str(choices[group])
    if HydraConfig.initialized():
        choice = HydraConfig.get().runtime.choices.get(group)
        return str(choice) if choice else None
    return None


def _object_choice(c: dict[str, Any]) -> str | None:
    """The option of the ``object`` group that was chosen (``object=<option>``), if known."""
    return _group_choice(c, "object")


def _only_object(node: Any, choice: str | None, object_dirs: tuple[str, ...]) -> str | None:
    """The object an ``object=<option>`` override restricts the studies to (validated), or ``None``."""
    if node is None:
        return None
    where = f"object={choice}" if choice else "object=<option>"
    if not isinstance(node, dict) or not node:
        raise ConfigError(
            f"{where}: the object file is empty; it must hold at least name: <its file name> "
            f"(an object YAML as in configs/object/)"
        )
    name = node.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where}: the object file has no 'name:' (name must equal the file name)")
    load_object(name, object_dirs)  # the file the trials will use, validated
    return name


def _object_dirs(values: Any) -> tuple[str, ...]:
    """``object_dirs`` as absolute paths (relative ones are taken from the working folder)."""
    dirs = []
    for d in values or ():
        p = Path(str(d)).expanduser()
        if not p.is_dir():
            raise ConfigError(
                f"object_dirs: folder {str(d)!r} does not exist (paths are relative to {Path.cwd()})"
            )
        dirs.append(str(p.resolve()))
    return tuple(dirs)


def _study_variant(st: dict[str, Any], i: int) -> str:
    """A study's variant: ``variant``, or a multi-step task's ``steps`` joined by ``+``."""
    task, variant = st["task"], str(st.get("variant") or "")
    steps = [str(x) for x in st.get("steps") or []]
    if not steps:
        if not variant:
            raise ConfigError(f"studies[{i}] ({task}) names no variant (studies[].variant)")
        return variant
    if task != "multi_step":
        raise ConfigError(f"studies[{i}] ({task}): steps are for task multi_step, got steps {steps}")
    try:
        joined = STEP_SEPARATOR.join(check_steps(steps))
    except ConfigError as e:
        raise ConfigError(f"studies[{i}]: {e}") from None
    if variant and variant != joined:
        raise ConfigError(f"studies[{i}]: variant {variant!r} contradicts steps {steps} ({joined!r})")
    return joined


def _conditions(studies: list[dict[str, Any]], object_dirs: tuple[str, ...]) -> None:
    """Check every study and every object and receiver it names (each object file is loaded)."""
    for i, st in enumerate(studies):
        task = st["task"]
        variant = st["variant"] = _study_variant(st, i)
        objects = list(st.get("objects") or [])
        receivers = list(st.get("receivers") or [])
        where = f"studies[{i}] ({task}/{variant})"
        if not objects:
            raise ConfigError(f"{where} lists no object (studies[].objects)")
        if takes_receiver(task, variant) and not receivers:
            raise ConfigError(f"{where}: a {task} study needs at least one receiver (studies[].receivers)")
        if not takes_receiver(task, variant) and receivers:
            raise ConfigError(f"{where}: a {task} study takes no receivers, got {receivers}")
        for obj in objects:
            for rec in receivers or [None]:
                validate_condition(task, variant, obj, rec, object_dirs)


@functools.lru_cache(maxsize=256)
def _n_grasps(path: str, mtime_ns: int, grasps: GraspConfig, robot: RobotDescription) -> int:
    """Candidate grasps of the object file ``path`` (as of ``mtime_ns``) before the hand-object check."""
    return len(generate_grasps(load_object_file(path), grasps, robot=robot))


def _graspable(
    keys: typing.Iterable[TrialKey],
    grasps: GraspConfig,
    object_dirs: tuple[str, ...],
    robot: RobotDescription | None = None,
) -> None:
    """Refuse an object that no grasp of the hand fits, before any trial runs.

    A task that pours takes side grasps only (a hand over the opening cannot pour), as the trials do.

    Raises:
        ConfigError: Naming the first such object, its file and the hand's largest opening, and
            the other objects refused.
    """
    robot = robot or load_robot("lwa4")
    largest = gripper_opening(robot).max_aperture
    refused: list[tuple[str, Path, bool, GraspConfig]] = []
    for obj, pours in sorted({(k.object, takes_receiver(k.task, k.variant)) for k in keys}):
        cfg = dataclasses.replace(grasps, top_grasps=False) if pours else grasps
        path = object_file(obj, object_dirs)
        if _n_grasps(str(path), path.stat().st_mtime_ns, cfg, robot) == 0:
            refused.append((obj, path, pours, cfg))
    if not refused:
        return
    obj, path, pours, cfg = refused[0]
    margin = grasp_margin(cfg, robot)
    source = "metric.grasps.margin" if cfg.margin is not None else f"robot {robot.name!r}'s grasp_margin"
    kinds = "side grasp (a task that pours takes no top grasp)" if pours else "side or top grasp"
    others = sorted({o for o, *_ in refused[1:]} - {obj})
    also = f"; the same holds for {', '.join(repr(o) for o in others)}" if others else ""
    raise ConfigError(
        f"object {obj!r} ({shown_path(path)}) has no candidate grasp for this hand: no {kinds} "
        f"fits its largest opening of {largest:.3f} m ({source} {margin:.3f} m included); the "
        f"hand grasps objects up to {largest - margin:.3f} m across{also}"
    )


def _goal_state_selections(selections: tuple[str, ...], studies: list[dict[str, Any]]) -> None:
    """Refuse a ``goal_<k>`` selection that a study's task has no k-th goal state for."""
    for sel in selections:
        k = goal_state_of(sel)
        if k is None:
            continue
        for i, st in enumerate(studies):
            n = len(st["variant"].split(STEP_SEPARATOR)) if st["task"] == "multi_step" else 1
            if k > n:
                raise ConfigError(
                    f"selection {sel!r} ranks by the goal state {k}; studies[{i}] "
                    f"({st['task']}/{st['variant']}) has {n} goal state(s)"
                )


def robot_from_config(node: dict[str, Any], choice: str | None = None) -> RobotDescription:
    """The robot of a config's ``robot`` node (a robot file, ``robot=<name>``, with its overrides),
    checked against its model: the MJCF compiles, the arm joints and the grasp site exist.

    Args:
        node: The ``robot`` node.
        choice: The ``robot`` option chosen (the file's name), if known; else the node's name must
            be a robot of ``configs/robot/``.

    Raises:
        UnknownNameError: if the node's name is not its file's (``robot.name=...`` is no way to
            choose a robot: ``robot=<name>`` is).
        ConfigError: for a malformed robot node, naming the key and the valid keys or values.
        AssetError: for a missing or malformed MJCF, or a joint or site the model lacks.
    """
    name = node.get("name")
    if name != choice if choice is not None else name not in robot_names():
        raise UnknownNameError("robot", name, robot_names())
    where = f"robot {name!r}" + (f" ({robots_dir() / f'{name}.yaml'})" if name in robot_names() else "")
    robot = RobotDescription.from_mapping(node, where)
    check_robot(robot)
    return robot


def _execute_of_robot(execute: dict[str, Any], robot: RobotDescription) -> dict[str, Any]:
    """The ``execute`` node with the robot's joint limits and gripper force where it sets none."""
    own: dict[str, Any] = {
        "velocity_limits": robot.velocity_limits,
        "acceleration_limits": robot.acceleration_limits,
        "place_stop": robot.place_stop,
    }
    if robot.gripper == "three_finger":
        own["finger_torque_proximal"], own["finger_torque_distal"] = robot.gripper_force
    out = dict(execute)
    for key in ROBOT_EXEC_FIELDS:
        if out.get(key) is None and key in own:
            out[key] = list(own[key]) if isinstance(own[key], tuple) else own[key]
        elif out.get(key) is None:
            out.pop(key, None)
    return out


def identity_config(c: dict[str, Any]) -> dict[str, Any]:
    """A plain config (:func:`_container`) as a run folder's identity sees it.

    The ``robot`` node is its ``name`` and ``ready_pos`` plus the keys that differ from the robot's
    own file (so that a study's identity does not change when a robot file gains a key), the
    ``execute`` node holds the joint limits and gripper force the trials use (the robot's unless set)
    and ``metric.grasps.margin`` the grasp margin they use (the robot's ``grasp_margin`` unless set).
    A node that does not make a robot is left as it is (the study is refused later).
    """
    out = dict(c)
    node = out.get("robot")
    if not isinstance(node, dict):
        return out
    name = node.get("name")
    file_values: dict[str, Any] = {}
    if isinstance(name, str) and name in robot_names():
        try:
            file_values = read_robot_file(robots_dir() / f"{name}.yaml")
        except ConfigError:
            file_values = {}
    out["robot"] = {
        k: v
        for k, v in node.items()
        if k in ("name", "ready_pos") or k not in file_values or file_values[k] != v
    }
    try:
        robot = RobotDescription.from_mapping(node)
    except ConfigError:
        return out
    if isinstance(out.get("execute"), dict):
        out["execute"] = _execute_of_robot(out["execute"], robot)
    metric = out.get("metric")
    if isinstance(metric, dict) and isinstance(metric.get("grasps"), dict):
        grasps = dict(metric["grasps"])
        if grasps.get("margin") is None:  # the robot's margin: the same identity as when stated
            grasps["margin"] = robot.grasp_margin
        out["metric"] = {**metric, "grasps": grasps}
    return out


def study_from_config(cfg: DictConfig | dict[str, Any]) -> Study:
    """Turn a composed config into a :class:`Study`, validating every value.

    Every object and receiver of every study is loaded and checked (its file, and the role the
    study gives it) here, before any trial runs.

    Raises:
        ConfigError / UnknownNameError: for a bad value, naming it and the valid choices.
    """
    c: dict[str, Any] = _container(cfg)
    choice = _object_choice(c)
    robot_choice = _group_choice(c, "robot")
    c.pop("hydra", None)
    robot = robot_from_config(c["robot"], robot_choice)
    if int(c["trials"]) <= 0:
        raise ConfigError(f"trials must be a positive integer, got {c['trials']}")
    if int(c["seed"]) < 0:
        raise ConfigError(f"seed must be non-negative, got {c['seed']}")
    object_dirs = _object_dirs(c.get("object_dirs"))
    settings = StudySettings(
        robot=robot,
        scene=_build(SceneConfig, c["scene"]),
        pick_place=_task_config(PickPlaceConfig, c["task"]["pick_place"], "task.pick_place"),
        pour=_task_config(PourConfig, c["task"]["pour"], "task.pour"),
        grasps=_build(GraspConfig, c["metric"]["grasps"]),
        planner=_build(PlannerConfig, c["planner"]),
        metric=_build(MetricConfig, {k: v for k, v in c["metric"].items() if k != "grasps"}),
        selections=tuple(c["selections"] or ()),
        ready_pos=tuple(c["robot"]["ready_pos"]),  # type: ignore[arg-type]
        object_dirs=object_dirs,
        execute=None
        if c.get("execute") is None
        else _build(ExecConfig, _execute_of_robot(c["execute"], robot)),
    )
    ex = c["executor"]
    if ex["kind"] not in EXECUTORS:
        raise UnknownNameError("executor", ex["kind"], EXECUTORS)
    if int(ex["workers"]) < 0:
        raise ConfigError(f"executor.workers must be >= 0 (0 = all cores), got {ex['workers']}")
    only_object = _only_object(c.get("object"), choice, object_dirs)
    if not c["studies"]:
        raise ConfigError("the config defines no study (studies: [])")
    _conditions(c["studies"], object_dirs)
    _goal_state_selections(settings.selections, c["studies"])
    keys = []
    for st in c["studies"]:
        objects = [o for o in st["objects"] if only_object is None or o == only_object]
        for obj in objects:
            for rec in list(st.get("receivers") or []) or [None]:
                for i in range(int(c["trials"])):
                    keys.append(TrialKey(st["task"], st["variant"], obj, rec, i, int(c["seed"])))
    if not keys:
        named = sorted({str(o) for st in c["studies"] for o in st["objects"]})
        raise ConfigError(
            f"no trial to run: object={only_object!r} is in none of the studies (their objects: "
            f"{', '.join(named)}); name it in a study's objects, e.g. 'studies=[{{task: pick_place, "
            f"variant: on_table, objects: [{only_object}]}}]'"
        )
    _graspable(keys, settings.grasps, object_dirs, robot)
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
        overwrite_report=bool(out["overwrite_report"]),
        progress=bool(out["progress"]),
    )
