"""Write a study's report folder: every table, the paired tests, the claims report and the plots.

The records are prepared once (:func:`~graspbench.report.records.prepare_records`) and that one
:class:`~graspbench.report.records.Records` value is handed to every table, test, claim and plot.
Every file is written atomically (temporary file + ``os.replace``). The manifests the records name
are written beside the report, as a run folder keeps them (:func:`graspbench.provenance.write_manifests`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from graspbench.fileio import atomic_write_text
from graspbench.provenance import write_manifests
from graspbench.report.ablation import Ablation, ablations_markdown, pair_ablations
from graspbench.report.claims import claims, claims_markdown, multi_step_claims
from graspbench.report.environment import environment_markdown, record_environments
from graspbench.report.formats import to_latex, to_long, to_markdown
from graspbench.report.names import DASH, display_name, user_selections
from graspbench.report.paired import paired_tests, paired_tests_report, user_pairs
from graspbench.report.paper import PaperTable, load_paper_tables, paper_tables
from graspbench.report.plots import plot_disp_time, plot_success_by_object
from graspbench.report.records import BORDERLINE_MARGIN, PAIR_KEYS, Records, is_borderline, prepare_records
from graspbench.report.stability import robustness, stability_markdown, stability_table

REPORT_FILES: tuple[str, ...] = (
    "tables.md",
    "tables.tex",
    "summary.csv",
    "tables_long.csv",
    "paired_tests.csv",
    "success_by_object.png",
    "disp_time.png",
    "report.md",
)
"""Files :func:`write_report` writes (and ``manifest.json``, with ``manifests/<id>.json`` for the
earlier environments, when the records name their manifests; ``stability.csv`` for records of verdict
stability)."""

_PLOTS_NOTE = (
    "Success with Wilson 95% intervals per object and selection; the paper's figures as black "
    "diamonds. Hand displacement and plan time over successful trials; the paper's mean over the "
    "same objects as black diamonds."
)


_CLAIM_HEADINGS: dict[str, str] = {
    "planned": "### On planned success (the paper's verdict: a valid plan of every segment)",
    "executed": "### On executed success (the plan run in MuJoCo physics held, placed or poured the object)",
}
"""Headings of the claims tested on each verdict, for records with the executed verdict."""

_PERTURBED_HEADING = (
    "### On perturbed success (the share of each plan's perturbed executions that succeeded; "
    "verdict stability)"
)

_ROBUSTNESS_NOTE = (
    "Robustness: a claim decided on executed success is *robust* when, re-tested on the perturbed "
    "success of the verdict-stability records, it reaches the same decision, *fragile* when it does "
    "not; without such records it is *not tested for robustness*."
)


def _trial_counts(df: pd.DataFrame) -> str:
    """One line counting records and trials per task and variant."""
    if df.empty:
        return "no records"
    trials = df.drop_duplicates(list(PAIR_KEYS))
    parts = []
    for (task, variant), g in trials.groupby(["task", "variant"], sort=False):
        parts.append(f"{task}/{variant}: {len(g)} trials over {g['object'].nunique()} object(s)")
    return f"{len(df)} records, {len(trials)} trials — " + "; ".join(parts)


def _tables_markdown(tables: list[PaperTable]) -> str:
    """The non-empty tables in Markdown, then a line naming the empty ones."""
    shown = [t for t in tables if not t.empty]
    omitted = [t.key for t in tables if t.empty]
    text = "\n".join(to_markdown(t) for t in shown)
    if omitted:
        text += f"\nTables without matching records (omitted): {', '.join(omitted)}.\n"
    return text


def _borderline_markdown(rec: Records) -> list[str]:
    """A paragraph on the pooled share of borderline executed verdicts; nothing without margins."""
    if not rec.has_margins:
        return []
    runs = rec.executions()
    runs = runs[runs["exec_margin"].notna()]
    near = runs[is_borderline(runs["exec_margin"]).to_numpy()]
    share = len(near) / len(runs) if len(runs) else float("nan")
    counts = near["exec_margin_check"].value_counts().sort_index().sort_values(ascending=False, kind="stable")
    top = ", ".join(f"{check} ({k})" for check, k in counts.head(3).items())
    text = (
        f"{len(near)} of the {len(runs)} distinct executions ({share:.1%}) end with "
        f"their deciding check within {BORDERLINE_MARGIN:.0%} of its threshold (|exec_margin| < "
        f"{BORDERLINE_MARGIN}): a small change of the physics could flip them"
        + (f"; most often {top}." if top else ".")
        + " Per condition and selection: table E3."
    )
    return ["## Borderline executed verdicts", "", text, ""]


def _user_rules_markdown(rec: Records) -> list[str]:
    """A section comparing users' selection rules with the paper's selections; nothing without such rules.

    Per task and verdict, each rule's success beside each paper selection's on the same trials, the
    trials where only one of the two succeeded and the exact McNemar p (sign test on perturbed rates).
    """
    users = user_selections(set(rec.frame["selection"]))
    if not users:
        return []
    verdicts = [*rec.verdicts, *(["perturbed"] if rec.perturbed else [])]
    lines = [
        "## Selection rules beyond the paper",
        "",
        f"Rules from outside graspbench: {', '.join(f'`{u}`' for u in users)}. Each is tested against "
        "each of the paper's selections on the same trials, pooled per task (per condition in "
        f"paired_tests.csv); tables I, III{DASH}V and S1 show them beside the paper's columns.",
        "",
        "| task | verdict | rule | success | vs | success | only the rule | only the other | p |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for verdict in verdicts:
        tests = paired_tests(rec, pairs=user_pairs(users), by=("task",), verdict=verdict)
        for _, r in tests.iterrows():
            lines.append(
                f"| {r['task']} | {verdict} | {display_name(r['a'])} | {r['a_rate']:.1%} | "
                f"{display_name(r['b'])} | {r['b_rate']:.1%} | {r['b10']} | {r['b01']} | "
                f"{r['p_value']:.3g} |"
            )
    lines.append("")
    return lines


def _report_markdown(
    rec: Records,
    tables_md: str,
    plots: list[Path],
    meta: dict[str, Any] | None,
    manifests: Mapping[str, Mapping[str, Any]],
    stability: Records | None = None,
    ablations: list[Ablation] | None = None,
) -> str:
    tasks = set(rec.frame["task"])
    two_step, multi = bool(tasks - {"multi_step"}) or not tasks, "multi_step" in tasks
    kind = "two-step and multi-step" if two_step and multi else "multi-step" if multi else "two-step"
    lines = [f"# graspbench report: grasp selection for {kind} tasks", ""]
    lines += ["## Run", ""]
    for k, v in (meta or {}).items():
        lines.append(f"- **{k}**: {v}")
    lines += [f"- **records**: {_trial_counts(rec.frame)}", ""]
    lines += [environment_markdown(rec.frame, manifests)]
    sections = []
    if two_step:
        sections.append(("## The paper's claims", claims))
    if multi:
        sections.append(
            ("## Beyond the paper: does averaging over all states keep winning?", multi_step_claims)
        )
    for title, decide in sections:
        lines += [title, ""]
        if not rec.executed:
            lines += [claims_markdown(decide(rec)), ""]
        else:
            lines += [_ROBUSTNESS_NOTE, ""]
            for verdict, heading in _CLAIM_HEADINGS.items():
                items = decide(rec, verdict=verdict)
                labels = {k: r.text() for k, r in robustness(items, stability, decide).items()}
                lines += [heading, "", claims_markdown(items, labels), ""]
            if rec.perturbed:
                lines += [_PERTURBED_HEADING, "", claims_markdown(decide(rec, verdict="perturbed")), ""]
    if two_step and ablations:
        lines += ablations_markdown(ablations, claims)
    lines += _user_rules_markdown(rec)
    lines += _borderline_markdown(rec)
    if rec.perturbed:
        lines += ["## Verdict stability under perturbation", "", stability_markdown(rec), ""]
    lines += ["## Tables", "", tables_md, ""]
    lines += ["## Plots", ""]
    lines += [f"![{p.stem}]({p.name})" for p in plots]
    lines += ["", _PLOTS_NOTE, ""]
    return "\n".join(lines)


def write_report(
    records: pd.DataFrame | Records,
    out_dir: Path,
    paper: pd.DataFrame | None = None,
    meta: dict[str, Any] | None = None,
    manifests: Mapping[str, Mapping[str, Any]] | None = None,
    stability: pd.DataFrame | Records | None = None,
    ablations: Mapping[str, pd.DataFrame | Records] | None = None,
) -> list[Path]:
    """Write every table, the paired tests, the claims report and the plots into ``out_dir``.

    Files: :data:`REPORT_FILES`. The records are checked before anything is created. Records of
    verdict stability (``execute.perturb.k > 0``) also get ``stability.csv``
    (:func:`~graspbench.report.stability.stability_table`), a section on it and their claims on
    the perturbed success in report.md.

    Args:
        records: Raw or prepared records (one row per trial × selection).
        out_dir: Output folder (created if missing).
        paper: Published figures; loaded by default.
        meta: Facts about the run printed at the top of report.md (command, machine, wall time, ...).
        manifests: The manifests kept beside the records, by id, the latest last
            (:func:`graspbench.provenance.read_manifests`); report.md's Environment section describes
            those the records name, and they are written beside it. Rows without ``manifest_id``
            are reported as of an environment not recorded.
        stability: Records of verdict stability that label each executed claim robust or fragile
            (:func:`~graspbench.report.stability.robustness`); by default ``records`` themselves
            when they are such records, else the claims are not tested for robustness.
        ablations: Per name, records of the study with one protocol choice changed, on some of its
            trials: report.md's "Protocol choices" section compares success and claims with the
            study's on the shared trials (:mod:`graspbench.report.ablation`).

    Returns:
        The paths written: tables.md, tables.tex, summary.csv, tables_long.csv, paired_tests.csv,
        (stability.csv,) report.md, then the two plots, then the manifests.

    Raises:
        ConfigError: The records lack a required column, ``stability`` holds no perturbed
            executions, or an ablation shares no trial with the study.
        AssetError: The published figures cannot be found.
    """
    rec = prepare_records(records)
    stab = prepare_records(stability) if stability is not None else (rec if rec.perturbed else None)
    if stab is not None:
        stab.success("perturbed")  # checks that they hold perturbed executions
    abl = pair_ablations(rec, ablations or {})  # checked before anything is written
    paper = load_paper_tables() if paper is None else paper
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    tables = paper_tables(rec, paper)
    shown = [t for t in tables if not t.empty]
    tables_md = _tables_markdown(tables)
    written = [
        atomic_write_text(out_dir / "tables.md", "# Tables\n\n" + tables_md),
        atomic_write_text(
            out_dir / "tables.tex", "% requires \\usepackage{booktabs}\n" + "\n".join(map(to_latex, shown))
        ),
        atomic_write_text(out_dir / "summary.csv", rec.summary.to_csv(index=False)),
        atomic_write_text(out_dir / "tables_long.csv", to_long(tables).to_csv(index=False)),
        atomic_write_text(out_dir / "paired_tests.csv", paired_tests_report(rec).to_csv(index=False)),
    ]
    if rec.perturbed:
        written.append(atomic_write_text(out_dir / "stability.csv", stability_table(rec).to_csv(index=False)))
    plots = [
        plot_success_by_object(rec, out_dir / "success_by_object.png", paper),
        plot_disp_time(rec, out_dir / "disp_time.png", paper),
    ]
    manifests = manifests or {}
    report_md = _report_markdown(rec, tables_md, plots, meta, manifests, stab, abl)
    written.append(atomic_write_text(out_dir / "report.md", report_md))
    named = {mid for mid, _ in record_environments(rec.frame)}
    kept = write_manifests(out_dir, [m for mid, m in manifests.items() if mid in named])
    return written + plots + kept
