"""OMPL benchmark logs of the records' OMPL runs, for OMPL's database script and Planner Arena.

Every record row lists, in its ``ompl_runs`` column, the joint-space segments its selection's plan
handed to OMPL. :func:`write_ompl_logs` writes them as OMPL benchmark logs (the format of
``ompl::tools::Benchmark::saveResultsToStream``, read by OMPL's ``ompl_benchmark_statistics``), one
log per condition and selection:

- the experiment is named ``<task>.<variant>.<selection>``; its properties ``task``, ``variant``,
  ``selection``, ``object`` and (pouring) ``receiver`` say which condition the log holds. Planner Arena
  merges the experiments of one name into one problem and offers object and receiver as its problem
  parameters (aggregated or side by side);
- one planner section per OMPL planner (``geometric_<class>``, as OMPL's Benchmark names it), its common
  properties the study's planner settings when they are known;
- one run per ``ompl_runs`` entry, in trial order, then in the plan's segment order.

Run properties (:data:`RUN_PROPERTIES`): OMPL's ``time``, ``memory`` (not recorded: empty),
``status`` (:data:`OMPL_STATUS_OF`), ``solved``, ``solution length`` (joint space [rad], empty when
unsolved) and ``correct solution strict``, then graspbench's own: ``graspbench_status``
(:data:`GRASPBENCH_STATUSES`), ``task_segment`` (:data:`~graspbench.vocabulary.SEGMENTS`), ``straight
line``, ``attempts``, ``checks`` and ``trial``. ``solved`` is graspbench's verdict (a valid, densely
re-validated path), not OMPL's ``bool(PlannerStatus)``: an approximate solution is not solved. Our
``invalid_path`` (OMPL returned an exact path, the dense re-validation refused it) is logged as
OMPL's ``Exact solution`` with ``correct solution strict`` 0, the property OMPL's Benchmark uses for a
path that fails a finer check than the planner's own.

The output depends on the records and the facts passed in only: the same records give byte-identical
logs. Nothing here imports MuJoCo or OMPL.
"""

from __future__ import annotations

import ast
import json
import math
import os
import platform
import re
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from types import MappingProxyType
from typing import Any, NamedTuple

import pandas as pd

from graspbench import __version__
from graspbench.errors import ConfigError
from graspbench.fileio import atomic_write_bytes
from graspbench.report.names import group_sort_key
from graspbench.report.records import Records, prepare_records
from graspbench.vocabulary import PLAN_STATUSES, SEGMENTS

OMPL_STATUSES: tuple[str, ...] = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
    "Infeasible",
)
"""OMPL's ``ompl::base::PlannerStatus`` values in enum order (the log's ``status`` enum)."""

GRASPBENCH_STATUSES: tuple[str, ...] = PLAN_STATUSES
"""The statuses of an ``ompl_runs`` entry (the log's ``graspbench_status`` enum, in this order)."""

OMPL_STATUS_OF: MappingProxyType[str, str] = MappingProxyType(
    {
        "exact": "Exact solution",
        "timeout": "Timeout",
        "approximate": "Approximate solution",
        "invalid_start": "Invalid start",
        "invalid_goal": "Invalid goal",
        "invalid_path": "Exact solution",  # OMPL's own status; correct solution strict = 0 says the rest
    }
)
"""Our status -> the OMPL status logged for it."""

RUN_PROPERTIES: tuple[tuple[str, str], ...] = (
    ("time", "REAL"),
    ("memory", "REAL"),
    ("status", "ENUM"),
    ("solved", "BOOLEAN"),
    ("solution length", "REAL"),
    ("correct solution strict", "BOOLEAN"),
    ("graspbench_status", "ENUM"),
    ("task_segment", "ENUM"),
    ("straight line", "BOOLEAN"),
    ("attempts", "INTEGER"),
    ("checks", "INTEGER"),
    ("trial", "INTEGER"),
)
"""(name, type) of each run's properties, in log order. OMPL's database script names a column by
joining the words with ``_`` (``solution_length``); Planner Arena shows them with spaces again."""

ENUMS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("status", OMPL_STATUSES),
    ("graspbench_status", GRASPBENCH_STATUSES),
    ("task_segment", SEGMENTS),
)
"""The enums a log declares: name (the run property it codes) and values in code order."""

_ENTRY_KEYS: tuple[str, ...] = (
    "segment",
    "planner",
    "status",
    "solved",
    "line",
    "attempts",
    "time_s",
    "checks",
    "length_rad",
)
_CONDITION = ("task", "variant", "object", "receiver", "selection")
_NAME = re.compile(r"[A-Za-z0-9_.+\-]+")
_UNRECORDED = "unrecorded"
_HEADER_NOTE = (
    "time: wall time of the query [s] (end-point checks, straight-line test, OMPL solve and "
    "simplification, dense re-validation; summed over attempts)\n"
    "memory: not recorded (empty)\n"
    "solution length: joint-space length of the path [rad]; empty when unsolved\n"
    "solved: graspbench's verdict, a valid densely re-validated path (an approximate solution is not)\n"
    "status: exact -> Exact solution, timeout -> Timeout, approximate -> Approximate solution, "
    "invalid_start -> Invalid start, invalid_goal -> Invalid goal, invalid_path -> Exact solution "
    "with correct solution strict = 0 (OMPL's exact path failed the dense re-validation); "
    "graspbench_status keeps ours\n"
    "straight line: the straight joint-space line was valid, OMPL's solve was not needed\n"
    "checks: validity checks of the query; attempts: OMPL solves (a refused path is planned again "
    "at a finer resolution)\n"
)


class OmplLog(NamedTuple):
    """One OMPL benchmark log, ready to be written.

    Attributes:
        filename: File name, ``<task>.<variant>.<selection>.<object>[.<receiver>].log``.
        experiment: Experiment name, ``<task>.<variant>.<selection>``.
        n_runs: Runs in the log (``ompl_runs`` entries of its records).
        text: The log.
    """

    filename: str
    experiment: str
    n_runs: int
    text: str


def recorded_machine(folder: Path | str) -> dict[str, Any] | None:
    """The machine a study ran on, as ``graspbench`` recorded it in the report beside its records.

    ``graspbench`` writes the machine (cpus, platform, python, mujoco, numpy) into the Run section of
    ``report.md``; a results folder holding ``records.parquet`` and that ``report.md`` (such as the
    committed ``results/paper_physics``) thus says where its records were made. A run folder does not.

    Args:
        folder: The folder holding the records.

    Returns:
        The machine facts, or None when ``folder/report.md`` is missing or names no machine.
    """
    try:
        text = (Path(folder) / "report.md").read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    match = re.search(r"^- \*\*machine\*\*: (\{.*\})$", text, flags=re.M)
    if match is None:
        return None
    try:
        machine = ast.literal_eval(match.group(1))
    except (ValueError, SyntaxError):
        return None
    return {str(k): v for k, v in machine.items()} if isinstance(machine, dict) else None


def _installed(package: str) -> str:
    """The installed version of ``package`` (read from its metadata, the package is not imported)."""
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return "unknown"


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or None


def _this_host() -> dict[str, Any]:
    """The facts ``graspbench`` records of a machine, of the current host, with its CPU model."""
    facts: dict[str, Any] = {
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "mujoco": _installed("mujoco"),
        "numpy": _installed("numpy"),
    }
    cpu = _cpu_model()
    if cpu:
        facts["cpu"] = cpu
    return facts


def _token(text: str) -> str:
    """``text`` as one word (OMPL's script reads the host name as the line's last word)."""
    return "_".join(str(text).split()) or _UNRECORDED


def _num(value: float) -> str:
    """A float as the log writes it: shortest round-trip text, ``nan``/``inf`` (read as missing)."""
    x = float(value)
    return repr(x) if math.isfinite(x) else ("nan" if math.isnan(x) else "inf")


def _setting(value: Any) -> str:
    """A planner setting's value on one line."""
    return " ".join(value.split()) if isinstance(value, str) else json.dumps(value, sort_keys=True)


def _where(row: Mapping[str, Any]) -> str:
    names = [row["task"], row["variant"], row["object"], *([row["receiver"]] if row["receiver"] else [])]
    return f"trial {row['trial']} of {'/'.join(map(str, names))}, {row['selection']}"


def _check_entry(entry: Any, where: str) -> dict[str, Any]:
    """One ``ompl_runs`` entry, checked."""
    if not isinstance(entry, dict):
        raise ConfigError(f"ompl_runs of {where} holds {entry!r:.60}, not an object")
    missing = [k for k in _ENTRY_KEYS if k not in entry]
    if missing:
        raise ConfigError(f"an ompl_runs entry of {where} lacks {', '.join(missing)}")
    if entry["status"] not in GRASPBENCH_STATUSES:
        raise ConfigError(
            f"ompl_runs of {where}: unknown status {entry['status']!r}; "
            f"valid: {', '.join(GRASPBENCH_STATUSES)}"
        )
    if entry["segment"] not in SEGMENTS:
        raise ConfigError(
            f"ompl_runs of {where}: unknown segment {entry['segment']!r}; valid: {', '.join(SEGMENTS)}"
        )
    planner = entry["planner"]
    if not isinstance(planner, str) or not _NAME.fullmatch(planner):
        raise ConfigError(f"ompl_runs of {where}: planner {planner!r} is not an OMPL planner's name")
    for key, kinds in (("attempts", int), ("checks", int), ("time_s", int | float)):
        value = entry[key]
        if isinstance(value, bool) or not isinstance(value, kinds):
            raise ConfigError(f"ompl_runs of {where}: {key} {value!r} is not a number")
    length = entry["length_rad"]
    if length is not None and (isinstance(length, bool) or not isinstance(length, int | float)):
        raise ConfigError(f"ompl_runs of {where}: length_rad {length!r} is not a number")
    if not isinstance(entry["solved"], bool) or not isinstance(entry["line"], bool):
        raise ConfigError(f"ompl_runs of {where}: solved and line must be true or false")
    return entry


class _Trial(NamedTuple):
    """The OMPL runs of one record row: its trial, study seed and checked ``ompl_runs`` entries."""

    trial: int
    seed: int
    entries: list[dict[str, Any]]


def _trials_by_condition(frame: pd.DataFrame) -> dict[tuple[str, ...], list[_Trial]]:
    """The rows of a prepared frame that carry OMPL runs, by (task, variant, object, receiver, selection).

    Raises:
        ConfigError: The records lack ``ompl_runs`` (made before it was recorded), or an entry is
            malformed.
    """
    rerun = (
        "(made before it was recorded); rerun the study into a new run folder to record the OMPL runs "
        "(graspbench ... output.run_dir=NEW_DIR: resuming the old folder skips its finished trials)"
    )
    if "ompl_runs" not in frame.columns:
        raise ConfigError(f"records lack column ompl_runs {rerun}")
    done = frame[frame["failure_reason"] != "error"]  # a trial that raised planned nothing
    missing = done["ompl_runs"].isna()
    if missing.all():
        raise ConfigError(f"records lack column ompl_runs {rerun}")
    if missing.any():
        raise ConfigError(f"{int(missing.sum())} of {len(done)} records lack ompl_runs {rerun}")
    seeds = sorted({int(s) for s in done["seed"]})
    if len(seeds) > 1:
        raise ConfigError(f"records mix study seeds {seeds}; export the records of one study at a time")
    for col in _CONDITION:
        bad = sorted({str(v) for v in done[col] if v and not _NAME.fullmatch(str(v))})
        if bad:
            raise ConfigError(
                f"{col} {bad[0]!r} cannot name an OMPL experiment (letters, digits, _ . + - only)"
            )
    out: dict[tuple[str, ...], list[_Trial]] = {}
    for raw in done.to_dict("records"):
        row = {str(k): v for k, v in raw.items()}
        where = _where(row)
        try:
            entries = json.loads(str(row["ompl_runs"]))
        except ValueError:
            raise ConfigError(f"ompl_runs of {where} is not JSON: {str(row['ompl_runs'])[:60]!r}") from None
        if not isinstance(entries, list):
            raise ConfigError(f"ompl_runs of {where} is not a JSON list")
        checked = [_check_entry(e, where) for e in entries]
        if checked:
            condition = tuple(str(row[c]) for c in _CONDITION)
            out.setdefault(condition, []).append(_Trial(int(row["trial"]), int(row["seed"]), checked))
    return out


def _run_line(entry: Mapping[str, Any], trial: int) -> str:
    status = entry["status"]
    solved = bool(entry["solved"])
    length = entry["length_rad"]
    strict = "1" if solved else ("0" if status == "invalid_path" else "")
    values = [
        _num(entry["time_s"]),
        "",  # memory: not recorded
        str(OMPL_STATUSES.index(OMPL_STATUS_OF[status])),
        "1" if solved else "0",
        _num(length) if solved and length is not None else "",
        strict,
        str(GRASPBENCH_STATUSES.index(status)),
        str(SEGMENTS.index(entry["segment"])),
        "1" if entry["line"] else "0",
        str(int(entry["attempts"])),
        str(int(entry["checks"])),
        str(int(trial)),
    ]
    return "".join(f"{v}; " for v in values)


def _planner_settings(settings: Mapping[str, Any] | None, planner: str) -> list[str]:
    """``key = value`` lines of the study's planner settings, if they are those of ``planner``."""
    section = (settings or {}).get("planner")
    if not isinstance(section, Mapping) or str(section.get("name", "")).lower() != planner.lower():
        return []
    return [f"{k} = {_setting(v)}" for k, v in sorted(section.items()) if k != "name"]


def _time_limit(settings: Mapping[str, Any] | None) -> float:
    section = (settings or {}).get("planner")
    value = section.get("time_limit_s") if isinstance(section, Mapping) else None
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) else 0.0


def _log_text(
    condition: tuple[str, ...],
    trials: list[_Trial],
    settings: Mapping[str, Any] | None,
    machine: Mapping[str, Any] | None,
) -> tuple[str, int]:
    """The log of one condition × selection and its number of runs."""
    task, variant, obj, receiver, selection = condition
    experiment = f"{task}.{variant}.{selection}"
    trials = sorted(trials, key=lambda t: t.trial)
    runs: dict[str, list[str]] = {}
    total = 0.0
    for t in trials:
        for e in t.entries:
            runs.setdefault(e["planner"], []).append(_run_line(e, t.trial))
            total += float(e["time_s"])
    n_runs = sum(len(v) for v in runs.values())
    indices = [t.trial for t in trials]
    seed = trials[0].seed
    props = [("task", task), ("variant", variant), ("selection", selection), ("object", obj)]
    if receiver:
        props.append(("receiver", receiver))
    recorded = machine is not None
    facts = dict(machine) if machine is not None else _this_host()
    host = _UNRECORDED if recorded else _token(platform.node())
    source = (
        "the machine the study ran on (recorded in report.md beside the records)"
        if recorded
        else "the current host, at export (no report.md beside the records names the study's machine)"
    )
    planner_note = (
        "common properties: the study's planner settings (the run folder's meta.json)"
        if isinstance((settings or {}).get("planner"), Mapping)
        else "common properties: none (the study's planner settings are not recorded with these records)"
    )
    trial_text = (
        f"{len(indices)} trials, {indices[0]}-{indices[-1]}" if len(indices) > 1 else f"trial {indices[0]}"
    )
    lines = [
        f"OMPL version {_installed('ompl')}",
        f"Experiment {experiment}",
        f"{len(props)} experiment properties",
        *(f"{name} TEXT = {value}" for name, value in props),
        f"Running on {host}",
        f"Starting at {_UNRECORDED}",
        "<<<|",
        f"graspbench {__version__} records exported by graspbench-report --ompl-log",
        f"problem {experiment}: task {task}, variant {variant}, grasp selection {selection}",
        f"object {obj}" + (f", receiver {receiver}" if receiver else ""),
        f"{trial_text}, study seed {seed}",
        "runs: one per joint-space segment the selection's plan handed to OMPL (record column "
        "ompl_runs), in trial order, then in segment order; selections that chose the same grasp "
        "share its plan, so their logs hold the same runs",
        _HEADER_NOTE.rstrip("\n"),
        planner_note,
        "|>>>",
        "<<<|",
        f"source: {source}",
        *(f"{k}: {' '.join(str(v).split())}" for k, v in facts.items()),
        "|>>>",
        f"{seed} is the random seed",
        f"{_num(_time_limit(settings))} seconds per run",
        "0 MB per run",
    ]
    counts = {len(v) for v in runs.values()}
    if len(counts) == 1:
        lines.append(f"{counts.pop()} runs per planner")
    lines.append(f"{_num(round(total, 6))} seconds spent to collect the data")
    lines.append(f"{len(ENUMS)} enum types")
    lines += ["|".join((name, *values)) for name, values in ENUMS]
    lines.append(f"{len(runs)} planners")
    for planner in sorted(runs):
        common = _planner_settings(settings, planner)
        lines += [f"geometric_{planner}", f"{len(common)} common properties", *common]
        lines.append(f"{len(RUN_PROPERTIES)} properties for each run")
        lines += [f"{name} {kind}" for name, kind in RUN_PROPERTIES]
        lines.append(f"{len(runs[planner])} runs")
        lines += runs[planner]
        lines.append(".")
    return "\n".join(lines) + "\n", n_runs


def ompl_logs(
    records: pd.DataFrame | Records,
    *,
    settings: Mapping[str, Any] | None = None,
    machine: Mapping[str, Any] | None = None,
) -> list[OmplLog]:
    """The OMPL benchmark logs of the records' OMPL runs, one per condition × selection.

    Args:
        records: Raw or prepared records with the ``ompl_runs`` column.
        settings: The study's settings (a run folder's ``meta.json`` ``settings``): the ``planner``
            section gives each planner's common properties and the time limit per run; without them
            the logs say so and give a time limit of 0 (unknown).
        machine: The machine the study ran on (:func:`recorded_machine`); None describes the current
            host instead (and the log says so).

    Returns:
        The logs in the paper's order of conditions, then of selections; conditions × selections
        without any OMPL run (every selection failed before joint-space planning) have none.

    Raises:
        ConfigError: The records lack ``ompl_runs`` (made before it was recorded) or hold no OMPL
            run, an entry is malformed, or the records mix study seeds.
    """
    rec = prepare_records(records)
    by_condition = _trials_by_condition(rec.frame)
    if not by_condition:
        raise ConfigError("the records hold no OMPL run: no selection reached joint-space planning")
    logs = []
    for condition in sorted(by_condition, key=group_sort_key):
        task, variant, obj, receiver, selection = condition
        text, n_runs = _log_text(condition, by_condition[condition], settings, machine)
        parts = [task, variant, selection, obj, *([receiver] if receiver else [])]
        logs.append(OmplLog(".".join(parts) + ".log", f"{task}.{variant}.{selection}", n_runs, text))
    return logs


def write_ompl_logs(
    records: pd.DataFrame | Records,
    out_dir: Path,
    *,
    settings: Mapping[str, Any] | None = None,
    machine: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write the OMPL benchmark logs of the records' OMPL runs into ``out_dir`` (see :func:`ompl_logs`).

    Every log is made before ``out_dir`` is created, so bad records leave nothing behind; each file is
    written atomically. Build the database with ``ompl_benchmark_statistics out_dir/*.log -d db``.

    Args:
        records: Raw or prepared records with the ``ompl_runs`` column.
        out_dir: Output folder (created if missing); other ``.log`` files in it are refused, so that
            its ``*.log`` are the logs of one export.
        settings: The study's settings, as for :func:`ompl_logs`.
        machine: The study's machine, as for :func:`ompl_logs`.

    Returns:
        The paths written, in the order of :func:`ompl_logs`.

    Raises:
        ConfigError: As :func:`ompl_logs`, or ``out_dir`` holds other ``.log`` files.
    """
    logs = ompl_logs(records, settings=settings, machine=machine)
    out = Path(out_dir)
    ours = {log.filename for log in logs}
    others = sorted(p.name for p in out.glob("*.log") if p.name not in ours) if out.is_dir() else []
    if others:
        more = f" and {len(others) - 1} more" if len(others) > 1 else ""
        raise ConfigError(
            f"{out} holds other OMPL logs ({others[0]}{more}) that a database built from {out}/*.log "
            "would mix in; choose an empty folder or remove them"
        )
    out.mkdir(parents=True, exist_ok=True)
    return [atomic_write_bytes(out / log.filename, log.text.encode("utf-8")) for log in logs]
