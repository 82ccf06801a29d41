"""The cost of a finished study run: wall time, core-seconds per trial and check-equivalents.

Called by ``scripts/run_paper.sh`` after the main job, with the job's wall time; prints one line
and writes it to ``cost.txt`` in the run folder::

    3750 trials in 5400 s on 2 workers: 2.88 core-s per trial = 450,000 check-equivalents
    (one raw check 6.40 µs on the master_chef_can task model; load average 2.1)

Check-equivalents: core-seconds per trial divided by the cost of one raw collision check
(``mj_kinematics`` + ``mj_collision``) measured here and now, so that machines and load cancel.

With ``--split`` (no ``--wall`` needed) it reads the records of a run or results folder instead and
prints where a worker's time went, per task, from the records' own clocks: ranking (m_a and the
goal guesses, once per trial), planning (once per distinct grasp: selections that chose the same
grasp share its plan) and physics execution (once per distinct executed grasp)::

    .venv/bin/python scripts/study_cost.py results/paper --split

With ``--model`` it prints the cost per unit of work instead (ranking per trial, planning per plan,
execution per simulated second, by task) and the wall time projected from it on 1, 2 and all
cores::

    .venv/bin/python scripts/study_cost.py results/paper --model

With ``--readme FILE`` it rewrites the blocks of FILE that these figures generate (the main job's
cost in the README: ``<!-- main-job-cost: ... -->`` and ``<!-- main-job-split: ... -->``) from a
results folder: its records' clocks and the wall time and workers its ``report.md`` recorded::

    .venv/bin/python scripts/study_cost.py results/paper --readme README.md
"""

from __future__ import annotations

import argparse
import ast
import os
import re
import sys
import textwrap
from pathlib import Path

import pandas as pd
from bench_trial import raw_check_us  # scripts/ is on the path when run as a script

TRIAL = ["task", "variant", "object", "receiver", "trial", "seed"]


def split(records: pd.DataFrame) -> pd.DataFrame:
    """Worker-seconds per trial by task and stage, from the records' clocks.

    Args:
        records: One row per trial × selection (``rank_time_s``, ``grasp_id``, ``plan_time_s``,
            and ``exec_wall_s`` where executed).

    Returns:
        One row per task (and ``all``): trials, ranking, planning, execution and total [s per
        trial], and the total worker-hours of the records.
    """
    df = records.fillna({"receiver": ""})
    per_trial = df.groupby(TRIAL, sort=False)
    rank = per_trial["rank_time_s"].max()
    grasps = df[df["grasp_id"] >= 0].drop_duplicates([*TRIAL, "grasp_id"])
    plan = grasps.groupby(TRIAL, sort=False)["plan_time_s"].sum()
    if "exec_wall_s" in grasps.columns:
        execute = grasps.groupby(TRIAL, sort=False)["exec_wall_s"].sum(min_count=1).fillna(0.0)
    else:
        execute = plan * 0.0
    cost = pd.DataFrame({"ranking": rank, "planning": plan, "execution": execute}).fillna(0.0)
    cost["total"] = cost.sum(axis=1)
    rows = []
    for task, g in [*cost.groupby(level="task", sort=False), ("all", cost)]:
        rows.append({"task": task, "trials": len(g), **g.mean().round(3).to_dict(),
                     "worker_h": round(float(g["total"].sum()) / 3600.0, 2)})  # fmt: skip
    return pd.DataFrame(rows).set_index("task")


def cost_model(records: pd.DataFrame) -> pd.DataFrame:
    """The study's cost per unit of work, by task: what a projection of another study's time needs.

    Per task: trials; ranking [s per trial]; distinct plans per trial and planning [s per plan];
    executions per trial, simulated time per execution [s] and the execution's cost per simulated
    second [worker-s per simulated s] (the inverse of its speed: 0.03 is 33× real time).

    Args:
        records: One row per trial × selection (as :func:`split`; ``exec_sim_s`` where executed).

    Returns:
        One row per task.
    """
    df = records.fillna({"receiver": ""})
    rows = []
    for task, g in df.groupby("task", sort=False):
        n = len(g.drop_duplicates(TRIAL))
        plans = g[g["grasp_id"] >= 0].drop_duplicates([*TRIAL, "grasp_id"])
        runs = plans[plans["exec_wall_s"].notna()] if "exec_wall_s" in plans.columns else plans.iloc[0:0]
        sim = float(runs["exec_sim_s"].sum()) if len(runs) else 0.0
        rows.append(
            {
                "task": task,
                "trials": n,
                "ranking_s": float(g.groupby(TRIAL, sort=False)["rank_time_s"].max().mean()),
                "plans_per_trial": len(plans) / n,
                "s_per_plan": float(plans["plan_time_s"].mean()) if len(plans) else 0.0,
                "executions_per_trial": len(runs) / n,
                "sim_s_per_execution": sim / len(runs) if len(runs) else 0.0,
                "cost_per_sim_s": float(runs["exec_wall_s"].sum()) / sim if sim > 0 else 0.0,
            }
        )
    return pd.DataFrame(rows).set_index("task")


def projected_wall(model: pd.DataFrame, workers: int, trials: dict[str, int] | None = None) -> float:
    """Wall time [s] of a study projected from :func:`cost_model`: each task's trials times its cost
    per trial (ranking, plans × their time, executions × simulated time × cost per simulated second),
    shared by ``workers`` worker processes.

    Args:
        model: :func:`cost_model` of a measured study.
        workers: Worker processes of the projected run.
        trials: Trials per task of the projected study (default: the measured study's).
    """
    m = model
    per_trial = (
        m["ranking_s"]
        + m["plans_per_trial"] * m["s_per_plan"]
        + m["executions_per_trial"] * m["sim_s_per_execution"] * m["cost_per_sim_s"]
    )
    n = m["trials"] if trials is None else pd.Series(trials).reindex(m.index).fillna(0)
    return float((per_trial * n).sum()) / max(workers, 1)


README_BLOCKS = ("main-job-cost", "main-job-split")
"""The README blocks :func:`readme_blocks` generates, by tag."""

TASK_NAMES = {"pick_place": "pick-and-place", "pour": "pouring", "multi_step": "multi-step"}


def recorded_run(folder: Path) -> tuple[float, int, int]:
    """The wall time [s], the worker processes and the machine's cores of the run that a results
    folder's ``report.md`` recorded.

    The workers are the command's ``executor.workers=N``, else the machine's cores.

    Raises:
        ValueError: ``report.md`` records no wall time or no machine.
    """
    text = (folder / "report.md").read_text(encoding="utf-8")
    run = dict(re.findall(r"^- \*\*(\w+)\*\*: (.*)$", text, flags=re.M))
    if "wall_time_s" not in run or "machine" not in run:
        raise ValueError(f"{folder / 'report.md'} records no wall_time_s or no machine")
    cpus = int(ast.literal_eval(run["machine"])["cpus"])
    workers = re.search(r"executor\.workers=(\d+)", run.get("command", ""))
    n = int(workers.group(1)) if workers and int(workers.group(1)) > 0 else cpus
    return float(run["wall_time_s"]), n, cpus


def _percent(x: float) -> str:
    return f"{100 * x:.0f} %"


def _wrap(text: str) -> str:
    return "\n".join(textwrap.wrap(text, width=100, break_on_hyphens=False, break_long_words=False))


def readme_blocks(folder: Path, records: pd.DataFrame | None = None) -> dict[str, str]:
    """The README's text of the main job's cost, from a results folder (see :data:`README_BLOCKS`).

    ``main-job-cost``: the wall time and the worker-seconds per trial by task, for "The two commands";
    ``main-job-split``: the table of :func:`split` by stage, for "Benchmarks".

    Args:
        folder: The results folder (``results/paper``): ``records.parquet`` (or ``records.jsonl``)
            and ``report.md``.
        records: Its records, if already read.
    """
    from graspbench.experiment.store import read_records

    records = read_records(folder) if records is None else records
    table = split(records)
    wall, workers, cpus = recorded_run(folder)
    where = folder.as_posix().rstrip("/")
    tasks = [t for t in table.index if t != "all"]
    every = table.loc["all"]
    worker_s = {t: table.loc[t, "trials"] * table.loc[t, ["execution", "total"]] for t in tasks}
    total_s = every["trials"] * every["total"]
    per_trial = " and ".join(f"{table.loc[t, 'total']:.2f} s for {TASK_NAMES.get(t, t)}" for t in tasks)
    pour = ""
    if "pour" in tasks:
        pour = f", of which {table.loc['pour', 'execution']:.2f} s execute its plans"
        share = _percent(worker_s["pour"]["execution"] / total_s)
        pour_share = f", {share} of the workers' time executing the pours"
    else:
        pour_share = ""
    planned = (every["ranking"] + every["planning"]) / every["total"]
    main_cost = _wrap(
        f"On this {cpus}-core machine the main job with physics took {wall:,.0f} s ({wall / 60:.0f} min) "
        f"on {workers} workers{pour_share}. From the records of `{where}/` (`scripts/study_cost.py "
        f"{where} --split`), a trial costs a worker {per_trial}{pour}; "
        "`bash scripts/run_paper.sh execute=none` (the paper's planned verdict only) needs the ranking "
        f"and planning alone, {_percent(planned)} of those worker-seconds: about "
        f"{planned * wall / 60:.0f} min at that pace."
    )
    rows = [
        f"| {TASK_NAMES.get(t, t)} ({int(table.loc[t, 'trials']):,} trials) | "
        + " | ".join(f"{table.loc[t, c]:.2f}" for c in ("ranking", "planning", "execution", "total"))
        + " |"
        for t in tasks
    ]
    model = cost_model(records)
    speeds = "; ".join(
        f"{TASK_NAMES.get(t, t)} {model.loc[t, 'executions_per_trial']:.2f} executions per trial of "
        f"{model.loc[t, 'sim_s_per_execution']:.1f} simulated s, each simulated s costing "
        f"{model.loc[t, 'cost_per_sim_s'] * 1000:.1f} worker-ms "
        f"({1 / model.loc[t, 'cost_per_sim_s']:.0f} times real time)"
        for t in tasks
        if model.loc[t, "cost_per_sim_s"] > 0
    )
    projected = projected_wall(model, workers)
    physics = sum(w["execution"] for w in worker_s.values())
    tail = f"That is {every['worker_h']:.2f} worker-hours, {_percent(physics / total_s)} of it physics"
    if "pour" in tasks and physics > 0:
        tail += f", {_percent(worker_s['pour']['execution'] / physics)} of the physics the pours'"
    main_split = "\n".join(
        [
            _wrap(
                f"Where the main job's time goes (`scripts/study_cost.py {where} --split`, the committed "
                f"study's own clocks; its run took {wall:,.0f} s on {workers} workers):"
            ),
            "",
            "| worker-s per trial | ranking | planning | execution | total |",
            "|:--|--:|--:|--:|--:|",
            *rows,
            "",
            tail + ".",
            "",
            _wrap(
                f"As a cost model (`scripts/study_cost.py {where} --model`): {speeds}. Projected from "
                f"it, the study takes {projected:,.0f} s on {workers} workers; the run took {wall:,.0f} s "
                f"({wall / projected:.2f} times the projection: pool start-up, the report, the workers' idle "
                "end)."
            ),
        ]
    )
    return {"main-job-cost": main_cost, "main-job-split": main_split}


def _block_pattern(tag: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- {tag}:[^>]*-->\n)(.*?)(<!-- /{tag} -->)", re.S)


def readme_block(text: str, tag: str) -> str | None:
    """The generated block ``tag`` of a README's text (its lines between the markers), or None."""
    m = _block_pattern(tag).search(text)
    return None if m is None else m.group(2).removesuffix("\n")


def write_readme_blocks(folder: Path, readme: Path) -> list[str]:
    """Rewrite the blocks of ``readme`` that :func:`readme_blocks` generates; the tags rewritten.

    Raises:
        ValueError: ``readme`` lacks one of the blocks.
    """
    text = readme.read_text(encoding="utf-8")
    changed = []
    for tag, block in readme_blocks(folder).items():
        if readme_block(text, tag) is None:
            raise ValueError(f"{readme} has no generated block <!-- {tag}: ... -->")
        new = _block_pattern(tag).sub(lambda m, b=block: m.group(1) + b + "\n" + m.group(3), text)
        if new != text:
            changed.append(tag)
        text = new
    readme.write_text(text, encoding="utf-8")
    return changed


def print_split(folder: Path, model: bool = False) -> int:
    """Print :func:`split` of the records in ``folder``, or with ``model`` :func:`cost_model` and the
    projected wall time on 1, 2 and all cores (one line on an unreadable folder)."""
    from graspbench.errors import GraspbenchError
    from graspbench.experiment.store import read_records

    try:
        records = read_records(folder)
    except GraspbenchError as e:
        print(f"study_cost: {e}", file=sys.stderr)
        return 1
    if model:
        cm = cost_model(records)
        print(f"cost model, from the records' clocks ({folder}):")
        print(cm.round(4).to_string())
        for workers in sorted({1, 2, os.cpu_count() or 1}):
            print(f"projected wall time on {workers} worker(s): {projected_wall(cm, workers):,.0f} s")
        return 0
    table = split(records)
    print(f"worker-seconds per trial, from the records' clocks ({folder}):")
    print(table.to_string())
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="the study's run folder (records.jsonl)")
    ap.add_argument("--wall", type=float, help="the job's wall time [s]")
    ap.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    ap.add_argument("--split", action="store_true", help="where a worker's time went, from the records")
    ap.add_argument(
        "--model",
        action="store_true",
        help="cost per unit of work (plan, simulated second) from the records, and projected wall times",
    )
    ap.add_argument(
        "--readme",
        type=Path,
        metavar="FILE",
        help="rewrite FILE's generated blocks of the main job's cost from this results folder",
    )
    args = ap.parse_args()
    if args.readme is not None:
        try:
            changed = write_readme_blocks(args.run_dir, args.readme)
        except (OSError, ValueError) as e:
            print(f"study_cost: {e}", file=sys.stderr)
            return 1
        print(f"study_cost: {args.readme}: {', '.join(changed) or 'no block'} changed")
        return 0
    if args.split or args.model:
        return print_split(args.run_dir, model=args.model)
    if args.wall is None:
        print(
            "study_cost: give the job's --wall time, or --split to read the records' clocks", file=sys.stderr
        )
        return 1
    if not (args.run_dir / "records.jsonl").is_file():
        print(f"study_cost: no records.jsonl in {args.run_dir}", file=sys.stderr)
        return 1
    from graspbench.experiment.store import RecordStore

    n_trials = len(RecordStore(args.run_dir, read_only=True))  # each trial once, retries included
    from graspbench.world.scene import World, WorldSpec

    workers = args.workers or os.cpu_count() or 1
    raw = raw_check_us(World(WorldSpec("master_chef_can")))
    per_trial = args.wall * workers / max(n_trials, 1)
    line = (
        f"{n_trials} trials in {args.wall:.0f} s on {workers} workers: {per_trial:.2f} core-s per trial = "
        f"{1e6 * per_trial / raw:,.0f} check-equivalents (one raw check {raw:.2f} µs on the master_chef_can "
        f"task model; load average {os.getloadavg()[0]:.1f})"
    )
    print(line)
    (args.run_dir / "cost.txt").write_text(line + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
