"""``graspbench [overrides]``: run the configured studies (both paper studies by default).

Records are appended to the run folder (resuming a previous run of the same study, retrying its
errors), then the tables, plots and report are written (into ``report/`` in the run folder by
default; a folder holding other results only with ``output.overwrite_report=true``). Hydra overrides
and ``--multirun`` work as usual; every job is checked first (:func:`precheck`), so bad input stops
in one line before anything is created.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import itertools
import os
import re
import sys
import time
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from graspbench.cli.messages import PROG, check_writable, fail, say_error, say_warning
from graspbench.errors import ConfigError, GraspbenchError

_UNCHECKED_FLAGS = ("help", "hydra_help", "cfg", "info", "shell_completion", "experimental_rerun")
"""Hydra flags that run no study composed from the command (they show help, config or information,
or rerun a pickled job): such commands go to Hydra unchecked."""

_NOT_IDENTITY = ("hydra", "output", "executor", "trials", "name")
"""Top-level keys that say how, where and how long to run, not which study a run folder holds."""


def _say_cut_off_record(store: Any) -> None:
    """Say in one line that a run folder's records end with a cut-off write, which the run discards."""
    from graspbench.experiment.store import RECORDS_FILE

    if store.incomplete_record:
        say_warning(
            f"{store.path / RECORDS_FILE} ends with {store.incomplete_record}: a write cut off when an "
            "earlier run was stopped; it is discarded and its trial runs again"
        )


# -- the closed schema -----------------------------------------------------------------------------------


def _schema_fields(schema: Any) -> dict[str, Any]:
    """Field name -> type of a schema dataclass (string annotations evaluated where possible)."""
    try:
        hints = typing.get_type_hints(schema)
    except Exception:  # an annotation that cannot be evaluated: fall back to the raw ones
        hints = {}
    return {f.name: hints.get(f.name, f.type) for f in dataclasses.fields(schema)}


def _unknown_keys(value: Any, schema: Any, path: str, found: list[tuple[str, list[str]]]) -> None:
    """Collect the keys of a plain config ``value`` that ``schema`` does not declare, or lacks.

    Args:
        value: A plain (unresolved) config container.
        schema: Its schema: a dataclass, ``list[...]``, an optional of those, or anything else (not walked).
        path: Dotted path of ``value``, ending with a dot ("" at the root).
        found: Receives ``(dotted key, sorted keys valid there)``; a key the schema declares but the
            config lacks (deleted with ``~key``) comes with an empty list.
    """
    if dataclasses.is_dataclass(schema) and isinstance(schema, type):
        if not isinstance(value, dict):
            return
        fields = _schema_fields(schema)
        for key, child in value.items():
            if key not in fields:
                found.append((f"{path}{key}", sorted(fields)))
            else:
                _unknown_keys(child, fields[key], f"{path}{key}.", found)
        found.extend((f"{path}{key}", []) for key in fields if key not in value)
        return
    args = [a for a in typing.get_args(schema) if a is not type(None)]
    if typing.get_origin(schema) is list and isinstance(value, list):
        for i, child in enumerate(value):
            _unknown_keys(child, args[0] if args else Any, f"{path}{i}.", found)
    elif typing.get_origin(schema) in (typing.Union, types.UnionType) and len(args) == 1:
        _unknown_keys(value, args[0], path, found)


def _valid_keys_at(parent: str) -> list[str] | None:
    """The keys the schema declares under the dotted ``parent`` ("" for the root), None if not a mapping."""
    from graspbench.config import app_schema

    schema: Any = app_schema()
    for part in [p for p in parent.split(".") if p]:
        fields = _schema_fields(schema) if dataclasses.is_dataclass(schema) else {}
        if part not in fields:
            return None
        schema = fields[part]
        args = [a for a in typing.get_args(schema) if a is not type(None)]
        if typing.get_origin(schema) in (typing.Union, types.UnionType) and len(args) == 1:
            schema = args[0]  # an optional section (execute: null) has the keys of its schema
    return sorted(_schema_fields(schema)) if dataclasses.is_dataclass(schema) else None


def _unknown_key_message(key: str, valid: Sequence[str], overrides: Sequence[str]) -> str:
    """One line naming an unknown key, the closest valid one and the keys valid beside it."""
    parent, _, leaf = key.rpartition(".")
    close = difflib.get_close_matches(leaf, valid, n=1)
    hint = f" (did you mean {parent + '.' if parent else ''}{close[0]}?)" if close else ""
    added = any(o.lstrip("+").split("=", 1)[0] == key for o in overrides if o.startswith("+"))
    plus = "; '+' adds a config group (+experiment=NAME), not a key: the keys are fixed" if added else ""
    where = f"keys of {parent}" if parent else "top-level keys"
    return f"unknown key {key}{hint}{plus}; {where}: {', '.join(valid)}"


def _check_closed(cfg: Any, overrides: Sequence[str] = ()) -> None:
    """Refuse a composed config holding a key the schema does not declare.

    Hydra lets ``+key=value`` add a key even to a structured config; the study's schema is closed, so
    such a key (``+foo=1``, ``+planner.time_limt_s=0.5``) would otherwise reach the study's identity or
    a settings class.

    Raises:
        ConfigError: Naming the first unknown key and the valid ones beside it.
    """
    from omegaconf import OmegaConf

    from graspbench.config import app_schema

    plain = OmegaConf.to_container(cfg, resolve=False)
    if not isinstance(plain, dict):
        raise ConfigError("the configuration must be a mapping")
    plain.pop("hydra", None)
    found: list[tuple[str, list[str]]] = []
    _unknown_keys(plain, app_schema(), "", found)
    if found:
        key, valid = found[0]
        if not valid:
            raise ConfigError(f"key {key} is missing (removed with ~{key}?); set a value instead: {key}=...")
        raise ConfigError(_unknown_key_message(key, valid, overrides))


def _identity(cfg: Any) -> dict[str, Any]:
    """The settings that identify the study of a run folder (stored in its meta.json)."""
    from graspbench.config import _container, identity_config

    # A study that does not execute (execute=none) stores no execute key: such folders were made
    # before the executed verdict existed too, and resume with execute=none.
    c = identity_config(_container(cfg))
    # Without perturbed executions (execute.perturb.k = 0) their sizes change nothing: folders made
    # before verdict stability existed resume.
    if isinstance(c.get("execute"), dict) and not (c["execute"].get("perturb") or {}).get("k"):
        c["execute"] = {k: v for k, v in c["execute"].items() if k != "perturb"}
    return {k: v for k, v in c.items() if k not in _NOT_IDENTITY and not (k == "execute" and v is None)}


# -- folders ----------------------------------------------------------------------------------------------


def _sweep_folders(cfg: Any, job_dir: Path | None) -> None:
    """Give a job of a ``--multirun`` sweep its own run folder, unless it was set.

    A single run keeps the default ``runs/<name>``. A sweep job left at it writes its records to
    Hydra's folder for the job (``hydra.sweep.dir``/``hydra.sweep.subdir``, by default
    ``runs/multirun/<name>/<its overrides>``), and its report, left at the default
    ``<run folder>/report``, follows it there; so the jobs of a sweep never share a folder and
    rerunning the sweep resumes each job.

    Args:
        cfg: The job's config (without its ``hydra`` node); ``output`` is updated in place.
        job_dir: Hydra's output folder of the job, or None for a single run.
    """
    if job_dir is None:
        return
    if str(cfg.output.run_dir) == f"runs/{cfg.name}":
        cfg.output.run_dir = str(job_dir)


def _check_outputs(cfg: Any, study: Any) -> dict[str, Any]:
    """Check the run and report folders of a study before anything is created; return the report's owner.

    Both must be writable; the run folder must not be a folder of results without ``meta.json`` nor
    hold another study, and the report folder must not hold a README or other studies' results
    unless ``output.overwrite_report=true`` (:mod:`graspbench.experiment.folders`).

    Raises:
        GraspbenchError: Naming the folder and what is wrong with it.
    """
    from graspbench.experiment.folders import check_report_folder, check_run_folder, report_owner
    from graspbench.experiment.store import META_FILE, RecordStore

    run_dir, report_dir = Path(study.run_dir), Path(study.report_dir)
    check_writable(run_dir, "run folder")  # both checked before either is created
    check_writable(report_dir, "report folder")
    check_run_folder(run_dir)
    if (run_dir / META_FILE).is_file():  # a run folder of another study is refused before anything runs
        RecordStore(run_dir, settings=_identity(cfg), read_only=True)
    owner = report_owner(_identity(cfg), run_dir)
    check_report_folder(
        report_dir,
        owner,
        overwrite=study.overwrite_report,
        option="output.overwrite_report=true",
        elsewhere="output.report_dir=DIR",
    )
    return owner


def _running_sweep_job_dir() -> Path | None:
    """Hydra's output folder of the running job when it belongs to a ``--multirun`` sweep, else None."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized():
        return None
    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        return None
    out = Path(str(hc.runtime.output_dir))
    with contextlib.suppress(ValueError):  # shown relative to the working folder when inside it
        out = out.relative_to(Path.cwd())
    return out


def _hydra_log() -> Path | None:
    """The log file Hydra writes for the running job (None outside Hydra or when there is none)."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    hc = HydraConfig.get()
    log = Path(str(hc.runtime.output_dir)) / f"{hc.job.name}.log"
    return log if log.is_file() else None


def _study_rows(frame: Any, keys: Sequence[Any]) -> Any:
    """The rows of ``frame`` (a record table) whose trial is one of ``keys``."""
    from graspbench.experiment.store import KEY_COLUMNS

    wanted = {tuple("" if getattr(k, c) is None else getattr(k, c) for c in KEY_COLUMNS) for k in keys}
    cols = frame[list(KEY_COLUMNS)].astype(object).fillna("")
    mask = [row in wanted for row in cols.itertuples(index=False, name=None)]
    return frame[mask].reset_index(drop=True)


def _success_by_selection(frame: Any) -> str:
    """``planned success by selection: start 80%, ...`` and, when plans were executed, the executed."""
    planned = frame.groupby("selection")["plan_success"].mean()
    text = "planned success by selection: " + ", ".join(f"{s} {planned[s]:.0%}" for s in planned.index)
    if "exec_success" in frame and frame["exec_success"].notna().any():
        ok = frame["exec_success"].astype("boolean").fillna(False).astype(bool)
        executed = ok.groupby(frame["selection"]).mean()
        text += "; executed: " + ", ".join(f"{s} {executed[s]:.0%}" for s in executed.index)
    return text


@contextlib.contextmanager
def _ray_connection(executor: str, workers: int, address: str | None) -> typing.Iterator[None]:
    """Connect to Ray for a study on ``executor=ray`` (unless connected), and disconnect after it.

    Raises:
        ConfigError: Ray is missing or the connection fails (nothing has been created then).
    """
    started = False
    if executor == "ray":
        from graspbench.experiment.runner import connect_ray

        started = connect_ray(workers, address)
    try:
        yield
    finally:
        if started:
            import ray

            ray.shutdown()


def run_from_config(cfg: Any) -> int:
    """Run the study a composed config describes: trials, records, then the report.

    Args:
        cfg: The composed config (Hydra's job config, without its ``hydra`` node).

    Returns:
        The process exit code: 0 when every trial finished, 1 when some trial raised (its error
        record is retried by the next run of the same command), 2 for bad input, 130 when
        interrupted.
    """
    from graspbench.config import study_from_config
    from graspbench.experiment.folders import claim_report_folder
    from graspbench.experiment.runner import run_study
    from graspbench.experiment.store import RecordStore
    from graspbench.experiment.trial import run_trial
    from graspbench.provenance import current_manifest, machine_facts, read_manifests
    from graspbench.report import environments_warning, write_report

    try:
        _check_closed(cfg)
        _sweep_folders(cfg, _running_sweep_job_dir())
        study = study_from_config(cfg)
        run_dir, report_dir = Path(study.run_dir), Path(study.report_dir)
        owner = _check_outputs(cfg, study)
        # The store's writer lock is released when the block ends, not when the store is collected:
        # a second run in the same process (a sweep job, a test) finds the folder free.
        with (
            _ray_connection(study.executor, study.workers, study.address),  # before the store
            RecordStore(run_dir, settings=_identity(cfg)) as store,
        ):
            _say_cut_off_record(store)
            t0 = time.perf_counter()
            summary = run_study(
                list(study.keys),
                run_trial,
                study.settings,
                store,
                executor=study.executor,
                workers=study.workers,
                ray_address=study.address,
                progress=study.progress,
            )
            wall = time.perf_counter() - t0
            store.export()
            frame = _study_rows(store.frame(), study.keys)
        meta = {
            "command": "graspbench " + " ".join(sys.argv[1:]),
            "study": study.name,
            "trials_per_condition": int(cfg.trials),
            "trials_run_now": summary.n_run,
            "trials_resumed": summary.n_skipped,
            "trials_retried": summary.n_retried,
            "errors": summary.n_errors,
            "wall_time_s": round(wall, 1),
            "machine": machine_facts(current_manifest()),
        }
        manifests = read_manifests(run_dir)
        claim_report_folder(report_dir, owner)
        written = write_report(frame, report_dir, meta=meta, manifests=manifests)
    except GraspbenchError as exc:
        say_error(str(exc))
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; finished trials are kept and a rerun resumes", file=sys.stderr)
        return 130
    retried = f" ({summary.n_retried} retried after an error)" if summary.n_retried else ""
    print(
        f"{PROG}: {summary.n_run} trials run{retried}, {summary.n_skipped} resumed, {summary.n_errors} "
        f"errors, {wall:.1f} s; {_success_by_selection(frame)}"
    )
    print(f"{PROG}: records in {run_dir}, tables and report in {report_dir} ({len(written)} files)")
    mixed = environments_warning(frame, manifests)
    if mixed:
        print(f"{PROG}: warning: {mixed}", file=sys.stderr)
    errors = frame[frame["failure_reason"].fillna("").eq("error")]
    if errors.empty:
        return 0
    n_failed = len(errors.drop_duplicates(list(errors.columns[:6])))
    first = errors["error"].dropna()
    log = _hydra_log()
    say_error(
        f"{n_failed} of {len(study.keys)} trials raised an error"
        + (f" (first: {first.iloc[0]})" if not first.empty else "")
        + (f"; tracebacks in {log}" if log else "")
        + f"; their records in {run_dir} say which; rerun the same command to retry them"
    )
    return 1


# -- the pre-check ----------------------------------------------------------------------------------------


def _one_line(exc: BaseException) -> str:
    """A Hydra/OmegaConf composition error condensed to one line."""
    text = str(exc)
    cause = exc.__cause__ or exc.__context__
    if cause is not None and str(cause) and str(cause) not in text:
        text += "\n" + str(cause)
    lines = [ln.strip() for ln in text.splitlines()]
    keep: list[str] = []
    options: list[str] = []
    in_options = False
    for ln in lines:
        if not ln or ln.startswith(
            (
                "Config search path",
                "provider=",
                "Set the environment variable",
                "full_key:",
                "object_type=",
                "reference_type=",
            )
        ):
            in_options = False
            continue
        if ln.startswith("Available options"):
            in_options = True
            keep.append(ln.rstrip(":"))
            continue
        if in_options:
            options.append(ln)
            continue
        keep.append(ln)
    msg = "; ".join(k.rstrip(".") for k in keep) if keep else type(exc).__name__
    if options:
        msg += ": " + ", ".join(options)
    return msg


def _composition_message(exc: BaseException, overrides: Sequence[str]) -> str:
    """One line for a failed composition; an unknown key is named with the valid ones (not Hydra's
    advice to add it with ``+``, which the closed schema refuses)."""
    if "execute=none" in overrides:  # execute: null has no keys to set
        nulled = [o.split("=", 1)[0].lstrip("+~") for o in overrides if o.lstrip("+~").startswith("execute.")]
        if nulled:
            return (
                f"{', '.join(nulled)} cannot be set with execute=none (no physics execution, no execution "
                "settings); drop it or choose execute=physics"
            )
    match = re.match(r"Could not override '([^']+)'", str(exc))
    cause = exc.__cause__ or exc.__context__
    if match and cause is not None and re.search(r"Key '[^']+' (is )?not in", str(cause)):
        key = match.group(1)
        valid = _valid_keys_at(key.rpartition(".")[0])
        if valid is not None and key.rpartition(".")[2] in valid:  # a key of the schema, deleted before
            return f"{key} cannot be set after being removed (~{key}); drop the ~{key}"
        if valid is not None:
            return _unknown_key_message(key, valid, overrides)
    return _one_line(exc)


def _sweep_jobs(overrides: Sequence[str]) -> list[list[str]]:
    """The overrides of each job of a ``--multirun`` sweep, expanded as Hydra's basic sweeper does.

    Hydra's override parser reads the command; each sweep (``a,b``, ``range(...)``, ``choice(...)``)
    multiplies the jobs, in the basic sweeper's order. Under another sweeper (``hydra/sweeper=...``),
    whose search space this cannot know, the command is checked as one job with the sweeps left out.

    Raises:
        GraspbenchError: An override does not parse, or the basic sweeper cannot expand a sweep.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except Exception as exc:
        raise GraspbenchError(_one_line(exc)) from None
    other_sweeper = any(
        o.get_key_element() == "hydra/sweeper" and o.get_value_element_as_str() != "basic" for o in parsed
    )
    axes: dict[str, list[str]] = {}
    for o in parsed:
        key = o.get_key_element()
        if not o.is_sweep_override():
            axes[key] = [f"{key}={o.get_value_element_as_str()}"]
        elif other_sweeper:
            continue
        elif o.is_discrete_sweep():
            axes[key] = [f"{key}={v}" for v in o.sweep_string_iterator()]
        else:
            raise GraspbenchError(
                f"{o.input_line}: the basic sweeper expands lists (a,b), range(...) and choice(...) only"
            )
    return [list(job) for job in itertools.product(*axes.values())]


_OBJECT_OVERRIDE = re.compile(r"^\+{0,2}object=")
"""An override choosing the ``object`` group's option (``object=NAME``)."""


def _register_job_objects(config_name: str, overrides: Sequence[str]) -> None:
    """Make the objects of the job's ``object_dirs`` options of the ``object`` group before it is composed.

    The folders are a setting of the job itself, so the job is first composed without its
    ``object=`` choice to read them (:func:`graspbench.config.register_object_dirs`). Must run inside
    Hydra's initialized config context; a job that does not compose is left to its own composition
    to report.
    """
    from hydra import compose
    from omegaconf import OmegaConf

    from graspbench.config import register_object_dirs

    if not any(_OBJECT_OVERRIDE.match(o) for o in overrides):
        return
    others = [o for o in overrides if not _OBJECT_OVERRIDE.match(o)]
    try:
        dirs = OmegaConf.to_container(compose(config_name, overrides=others).object_dirs, resolve=True)
    except Exception:  # reported by the job's own composition, in one line
        return
    if isinstance(dirs, list):
        register_object_dirs(str(d) for d in dirs)


@dataclasses.dataclass(frozen=True)
class _Job:
    """What the pre-check learnt of one job: its run folder, its trials and how they run.

    Attributes:
        run_dir: The job's run folder (absolute).
        keys: Its trial keys as tuples.
        ray: ``(executor.workers, executor.address)`` of a job on ``executor=ray``, else None.
        in_process: The job runs in this process (a single run, or a sweep on Hydra's basic launcher).
        report_dir: The job's report folder (absolute).
    """

    run_dir: Path
    keys: frozenset[tuple[Any, ...]]
    ray: tuple[int, str | None] | None = None
    in_process: bool = True
    report_dir: Path | None = None


def _check_job(config_name: str, overrides: list[str], num: int | None) -> _Job:
    """Compose one job as Hydra will and check it; see :func:`precheck`.

    Args:
        config_name: Primary config name.
        overrides: The job's overrides.
        num: The job's number in a ``--multirun`` sweep, None for a single run.
    """
    from hydra import compose
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    from omegaconf import open_dict, read_write

    from graspbench.config import study_from_config

    _register_job_objects(config_name, overrides)
    try:
        cfg = compose(config_name, overrides=overrides, return_hydra_config=True)
    except GraspbenchError:
        raise
    except Exception as exc:
        raise GraspbenchError(_composition_message(exc, overrides)) from None
    _check_closed(cfg, overrides)
    launcher = cfg.hydra.launcher.get("_target_", "")
    try:  # the job's own Hydra folder, as hydra.core.utils.run_job derives it
        with read_write(cfg.hydra), open_dict(cfg.hydra):
            if num is None:
                hydra_dir = Path(str(cfg.hydra.run.dir))
            else:
                cfg.hydra.job.num = num
                cfg.hydra.job.id = str(num)
                hydra_dir = Path(str(cfg.hydra.sweep.dir)) / str(cfg.hydra.sweep.subdir)
            cfg.hydra.runtime.output_dir = os.path.abspath(hydra_dir)
            cfg.hydra.mode = RunMode.RUN if num is None else RunMode.MULTIRUN
        HydraConfig.instance().set_config(cfg)  # so that ${hydra:...} resolves as in the job
        with open_dict(cfg):
            del cfg["hydra"]
    except GraspbenchError:
        raise
    except Exception as exc:
        raise GraspbenchError(_one_line(exc)) from None
    _sweep_folders(cfg, None if num is None else hydra_dir)
    study = study_from_config(cfg)
    run_dir = Path(study.run_dir)
    _check_outputs(cfg, study)
    check_writable(hydra_dir, "Hydra output folder (hydra.run.dir / hydra.sweep.dir)")
    _check_user_rules(study)
    return _Job(
        Path(os.path.abspath(run_dir)),
        frozenset(k.as_tuple() for k in study.keys),
        ray=(study.workers, study.address) if study.executor == "ray" else None,
        in_process=num is None or str(launcher).endswith(".BasicLauncher"),
        report_dir=Path(os.path.abspath(study.report_dir)),
    )


def _check_user_rules(study: Any) -> None:
    """Call each selection rule that is not built in once on the study's first trial (creating nothing).

    A rule that raises, or returns neither one finite score per grasp nor an order of the grasps,
    stops the command here in one line (:func:`graspbench.experiment.trial.check_user_rules`).
    """
    from graspbench import selection

    if any(selection.is_user_rule(s) for s in study.settings.selections):
        from graspbench.experiment.trial import check_user_rules

        check_user_rules(study.settings, study.keys)


def _config_dir(config_path: str | None) -> str:
    """The primary config folder: ``--config-path`` (as Hydra reads it) or the package's configs."""
    from graspbench.paths import configs_dir

    if config_path is None:
        return str(configs_dir())
    if os.path.isabs(config_path):
        return config_path
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), config_path)  # beside hydra.main's file


def precheck(
    overrides: Sequence[str],
    *,
    multirun: bool = False,
    config_name: str | None = None,
    config_path: str | None = None,
    config_dir: str | None = None,
) -> list[_Job]:
    """Compose and check every job of a command before Hydra runs it, creating nothing.

    A single run is one job; a ``--multirun`` sweep is expanded as Hydra's basic sweeper expands it.
    Each job is composed the way Hydra will compose it (``hydra.*`` overrides included), checked
    against the closed schema, turned into a study (every name and value validated) and its folders
    probed: the run and report folders and Hydra's own must be writable, a run folder of another
    study and a report folder of other results are refused, and no two jobs of a sweep may share a
    run folder or a report folder. Selection rules from outside graspbench (installed, or dotted
    paths) are imported, and called once on the job's first trial.

    Args:
        overrides: The command's overrides.
        multirun: The command is a ``--multirun`` sweep.
        config_name: Primary config name (``--config-name``; default ``config``).
        config_path: Primary config folder (``--config-path``).
        config_dir: An extra config folder (``--config-dir``).

    Returns:
        The jobs: their run folders and trial keys.

    Raises:
        GraspbenchError: For the first bad job, with a one-line message.
    """
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig

    extra: list[str] = []
    if config_dir is not None:
        if not os.path.isdir(config_dir):
            raise GraspbenchError(f"--config-dir {config_dir} is not a folder")
        extra = [f"hydra.searchpath=[file://{os.path.abspath(config_dir)}]"]
    jobs = _sweep_jobs(overrides) if multirun else [list(overrides)]
    checked: list[_Job] = []
    owner: dict[Path, int] = {}
    reports: dict[Path, int] = {}
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=_config_dir(config_path), version_base="1.3"):
            for num, job in enumerate(jobs):
                try:
                    found = _check_job(config_name or "config", [*extra, *job], num if multirun else None)
                except GraspbenchError as exc:
                    if len(jobs) < 2:
                        raise
                    raise GraspbenchError(f"sweep job #{num} ({' '.join(job)}): {exc}") from None
                if found.run_dir in owner:
                    raise GraspbenchError(
                        f"sweep jobs #{owner[found.run_dir]} and #{num} would share the run folder "
                        f"{found.run_dir}; leave output.run_dir at its default (a folder per job) or make "
                        "it differ per job, e.g. output.run_dir=runs/NAME/${hydra:job.override_dirname}"
                    )
                owner[found.run_dir] = num
                if found.report_dir is not None and found.report_dir in reports:
                    raise GraspbenchError(
                        f"sweep jobs #{reports[found.report_dir]} and #{num} would share the report folder "
                        f"{found.report_dir}; leave output.report_dir at its default (report/ in each job's "
                        "run folder) or make it differ per job"
                    )
                if found.report_dir is not None:
                    reports[found.report_dir] = num
                checked.append(found)
    finally:
        GlobalHydra.instance().clear()
        HydraConfig.instance().cfg = None  # type: ignore[assignment]  # Hydra sets its own for the run
    return checked


def _register_objects(
    overrides: Sequence[str], *, config_name: str | None, config_path: str | None, config_dir: str | None
) -> None:
    """:func:`_register_job_objects` for a command that is not pre-checked (Hydra's --cfg, --help, ...)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    extra = [f"hydra.searchpath=[file://{os.path.abspath(config_dir)}]"] if config_dir else []
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=_config_dir(config_path), version_base="1.3"):
            _register_job_objects(config_name or "config", [*extra, *overrides])
    except Exception:  # Hydra reports the command as it runs it
        pass
    finally:
        GlobalHydra.instance().clear()


def _unfinished(jobs: Sequence[_Job]) -> list[Path]:
    """Run folders of sweep jobs that hold error records (or no record) of some of their trials."""
    from graspbench.experiment.store import RecordStore

    bad = []
    for job in jobs:
        if not job.run_dir.is_dir():  # e.g. a launcher on other machines: not known here
            continue
        try:
            store = RecordStore(job.run_dir, settings=None, read_only=True)
        except GraspbenchError:
            bad.append(job.run_dir)
            continue
        if not job.keys <= store.done_keys():
            bad.append(job.run_dir)
    return bad


def _usage_error(message: str) -> NoReturn:
    fail(f"{message} (see {PROG} --help)")


def main() -> None:
    """``graspbench [overrides]``: the Hydra entry point, every job pre-checked first.

    Before Hydra creates any folder, :func:`precheck` composes and checks every job the command
    describes (one, or each job of a ``--multirun`` sweep): bad input stops with one line on stderr
    and exit status 2. Jobs on ``executor=ray`` that run in this process join Ray before that too,
    so a failed connection leaves no folder. Hydra's flags that run no study (``--help``, ``--cfg``,
    ``--info``, ...) go to Hydra as they are. Exit status 1 when some trial raised (the summary line
    says how many).
    """
    import hydra
    from hydra._internal.utils import get_args_parser  # the parser hydra.main reads the command with

    from graspbench.config import register_schema

    register_schema()
    parser = get_args_parser()
    parser.prog = PROG
    parser.error = _usage_error  # type: ignore[method-assign]
    args = parser.parse_args(sys.argv[1:])
    jobs: list[_Job] = []
    multirun = args.multirun or "hydra.mode=MULTIRUN" in args.overrides  # Hydra >= 1.2 takes either
    if not any(getattr(args, flag, None) for flag in _UNCHECKED_FLAGS):
        try:
            jobs = precheck(
                args.overrides,
                multirun=multirun,
                config_name=args.config_name,
                config_path=args.config_path,
                config_dir=args.config_dir,
            )
        except GraspbenchError as exc:
            fail(str(exc))
    elif not multirun:  # --cfg, --help, ...: Hydra composes the command unchecked, object=NAME included
        _register_objects(
            args.overrides,
            config_name=args.config_name,
            config_path=args.config_path,
            config_dir=args.config_dir,
        )
    codes: list[int] = []

    @hydra.main(version_base="1.3", config_path=_config_dir(None), config_name="config")
    def _app(cfg: Any) -> None:
        code = run_from_config(cfg)
        if code == 130 or (code and not multirun):
            sys.exit(code)
        codes.append(code)  # a sweep goes on to its next job

    on_ray = {job.ray for job in jobs if job.ray is not None and job.in_process}
    with contextlib.ExitStack() as stack:
        if len(on_ray) == 1:  # joined before Hydra makes any folder: a failed connection leaves none
            try:
                stack.enter_context(_ray_connection("ray", *next(iter(on_ray))))
            except GraspbenchError as exc:
                fail(str(exc))
        _app()
    if multirun and jobs:
        unfinished = _unfinished(jobs)
        if unfinished or any(codes):
            n = max(len(unfinished), sum(1 for c in codes if c))
            fail(
                f"{n} of {len(jobs)} sweep jobs did not finish every trial"
                + (f" ({', '.join(str(p) for p in unfinished)})" if unfinished else "")
                + "; rerun the same command to retry them",
                code=max([1, *codes]),
            )
