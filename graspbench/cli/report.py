"""``graspbench-report RUN_DIR [--out DIR] [--stability DIR] [--ablation NAME=DIR] [--wall-time-s S]``:
a study's tables and report rebuilt from existing records (``records.jsonl`` or ``records.parquet``;
RUN_DIR is only read), by default into ``RUN_DIR/report``."""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path
from typing import Any

from graspbench.cli.messages import OneLineParser, check_writable, fail, say_warning
from graspbench.errors import GraspbenchError


def _run_facts(wall_time_s: float, manifests: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The Run section's wall time and machine for ``--wall-time-s``: the machine is the one manifest's.

    Raises:
        GraspbenchError: a wall time that is not a positive number, or records of no or several manifests.
    """
    if not (math.isfinite(wall_time_s) and wall_time_s > 0):
        raise GraspbenchError(f"--wall-time-s must be a positive number of seconds, got {wall_time_s:g}")
    if len(manifests) != 1:
        raise GraspbenchError(
            f"--wall-time-s needs the records of one manifest to name their machine, found {len(manifests)}"
        )
    from graspbench.provenance import machine_facts

    (m,) = manifests.values()
    return {"wall_time_s": round(float(wall_time_s), 1), "machine": machine_facts(m)}


def report_main(argv: list[str] | None = None) -> None:
    """``graspbench-report RUN_DIR [--out DIR] [--ompl-log DIR] [--stability DIR] [--ablation NAME=DIR]
    [--overwrite]``: a report.

    RUN_DIR holds ``records.jsonl`` (a run folder) or ``records.parquet`` (e.g. the committed
    ``results/paper``); it is only read. The report goes to ``--out``, by default ``RUN_DIR/report``.
    ``--stability DIR`` reads the records of a verdict-stability study (``execute.perturb.k > 0``,
    e.g. ``+experiment=verdict_stability``) and labels each claim on executed success robust or
    fragile by its decision on their perturbed success (:mod:`graspbench.report.stability`).
    ``--ablation NAME=DIR`` (repeatable) reads the records of the study with one protocol choice
    changed, on some of its trials, and report.md says which claims that choice decides
    (:mod:`graspbench.report.ablation`).
    ``--ompl-log DIR`` writes the records' OMPL runs as OMPL benchmark logs into DIR instead (one line
    per file; :func:`graspbench.report.write_ompl_logs`), and the report too when ``--out`` is given.
    A report folder that holds a README, the records of another study or another study's report
    (such as the committed ``results/paper/``, or ``results/paper/report`` inside it) is refused
    unless ``--overwrite`` is given. Bad input (no folder, no or empty records, records without
    OMPL runs, stability records without perturbed executions, an ablation that is not NAME=DIR or
    shares no trial with the study, an unwritable or refused output
    folder) stops with one line on stderr and exit status 2, before any output folder is created.
    """

    from graspbench.experiment.folders import check_report_folder, claim_report_folder, report_owner
    from graspbench.experiment.store import KEY_COLUMNS, read_records, stored_settings
    from graspbench.provenance import read_manifests
    from graspbench.report import (
        environments_warning,
        load_paper_tables,
        prepare_records,
        recorded_machine,
        write_ompl_logs,
        write_report,
    )
    from graspbench.report.ablation import pair_ablations

    prog = "graspbench-report"
    ap = OneLineParser(prog=prog, description="Tables, plots and report.md from the records of a study.")
    ap.add_argument("run_dir", type=Path, help="folder holding records.jsonl or records.parquet (only read)")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default: RUN_DIR/report)")
    ap.add_argument(
        "--ompl-log",
        type=Path,
        default=None,
        metavar="DIR",
        help="write the records' OMPL runs as OMPL benchmark logs into DIR (for ompl_benchmark_statistics "
        "and Planner Arena) instead of the report; with --out, the report as well",
    )
    ap.add_argument(
        "--stability",
        type=Path,
        default=None,
        metavar="DIR",
        help="records of a verdict-stability study (execute.perturb.k > 0, only read): label each executed "
        "claim robust or fragile by its decision on their perturbed success",
    )
    ap.add_argument(
        "--ablation",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help="records of the study with one protocol choice changed, on some of its trials (only read; "
        "repeatable): report.md compares success and claims on the shared trials",
    )
    ap.add_argument(
        "--wall-time-s",
        type=float,
        default=None,
        metavar="S",
        help="the study's wall time [s], for a report rebuilt from its records (e.g. the sum of a resumed "
        "run's segments): the Run section states it with the machine of the records' manifest",
    )
    ap.add_argument(
        "--overwrite",
        action="store_true",
        help="write the report even into a folder holding a README, another study's records or report",
    )
    args = ap.parse_args(argv)
    out: Path = args.out if args.out is not None else args.run_dir / "report"
    report = args.ompl_log is None or args.out is not None
    writing = f"the report in {out}"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            frame = read_records(args.run_dir)
        for w in caught:  # e.g. an incomplete last record: one line each, the report goes on
            say_warning(str(w.message), prog)
        records = prepare_records(frame)
        manifests = read_manifests(args.run_dir)
        run_facts = _run_facts(args.wall_time_s, manifests) if args.wall_time_s is not None else {}
        stability = None
        if args.stability is not None:
            stability = prepare_records(read_records(args.stability))
            if not stability.perturbed:
                raise GraspbenchError(
                    f"--stability {args.stability}: its records hold no perturbed executions (made with "
                    "execute.perturb.k=0); give the run folder of a study made with execute.perturb.k > 0, "
                    "e.g. +experiment=verdict_stability"
                )
        ablations = {}
        for item in args.ablation:
            name, sep, folder = item.partition("=")
            if not sep or not name or not folder:
                raise GraspbenchError(
                    f"--ablation {item!r}: expected NAME=DIR, e.g. one_guess=runs/one_guess"
                )
            if name in ablations:
                raise GraspbenchError(f"--ablation {name!r} is given twice")
            ablations[name] = read_records(Path(folder))
        pair_ablations(records, ablations)  # each shares trials with the study, before any output
        if args.ompl_log is not None:
            check_writable(args.ompl_log, "OMPL log folder")
        settings = stored_settings(args.run_dir)  # the study's settings, when RUN_DIR is a run folder
        owner = report_owner(settings, args.run_dir)
        if report:
            paper = load_paper_tables()
            try:
                check_writable(out, "report folder")
            except GraspbenchError as exc:
                hint = "" if args.out is not None else "; pass --out DIR to write the report elsewhere"
                raise GraspbenchError(f"{exc}{hint}") from None
            check_report_folder(
                out, owner, overwrite=args.overwrite, option="--overwrite", elsewhere="--out DIR"
            )
        if args.ompl_log is not None:
            writing = f"the OMPL logs in {args.ompl_log}"
            logs = write_ompl_logs(
                records, args.ompl_log, settings=settings, machine=recorded_machine(args.run_dir)
            )
            for path in logs:
                print(f"{prog}: {path}")
        if report:
            writing = f"the report in {out}"
            command = " ".join([prog, *(argv if argv is not None else sys.argv[1:])])
            claim_report_folder(out, owner)
            written = write_report(
                records,
                out,
                paper=paper,
                meta={"command": command, **run_facts},
                manifests=manifests,
                stability=stability,
                ablations=ablations,
            )
    except GraspbenchError as exc:
        fail(str(exc), prog=prog)
    except OSError as exc:  # a write failing half-way (disk full, ...)
        fail(f"cannot write {writing}: {exc.strerror or exc}", prog=prog)
    if report:
        trials = len(frame[list(KEY_COLUMNS)].drop_duplicates())
        print(f"{prog}: {len(records)} records of {trials} trials -> {out} ({len(written)} files)")
    mixed = environments_warning(records.frame, manifests)
    if mixed:
        say_warning(mixed, prog)
