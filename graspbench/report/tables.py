"""The paper's tables I–V from a records DataFrame, side by side with the published figures.

Records are flat rows, one per trial × selection (see ``REQUIRED_COLUMNS``). Everything here is a pure
function of that DataFrame (and of the published figures from ``paper_tables.csv``): a summary per
group, the paper's tables as :class:`PaperTable` values, their Markdown / LaTeX / long-CSV renderings,
and exact McNemar tests between selections on the same trials. :func:`write_report` writes them all,
together with the claim-by-claim report (:mod:`graspbench.report.claims`) and the plots
(:mod:`graspbench.report.plots`).

Hand displacement and plan time are averaged over SUCCESSFUL trials only (a failed trial has no
complete path); ``plan_time_s_mean_all`` in the summary averages plan time over all trials.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from graspbench import fileio
from graspbench.errors import AssetError, ConfigError
from graspbench.report.stats import mcnemar_exact, wilson_interval

REQUIRED_COLUMNS: tuple[str, ...] = (
    "task",
    "variant",
    "object",
    "receiver",
    "trial",
    "seed",
    "selection",
    "success",
    "failure_reason",
    "hand_disp_m",
    "plan_time_s",
    "rank_time_s",
)
GROUP_KEYS: tuple[str, ...] = ("task", "variant", "object", "receiver")
PAIR_KEYS: tuple[str, ...] = (*GROUP_KEYS, "trial", "seed")

SELECTIONS: tuple[str, ...] = ("start", "goal", "avg", "worst", "random")
PAPER_SELECTIONS: tuple[str, ...] = ("goal", "start", "avg")  # column order of the paper's tables
PAP_OBJECTS: tuple[str, ...] = (
    "master_chef_can",
    "green_plushie",
    "pringles",
    "soft_scrub",
    "sun_maid",
    "yellow_cone",
)
POUR_OBJECTS: tuple[str, ...] = ("pringles", "white_cup", "soft_scrub")
RECEIVERS: tuple[str, ...] = ("red_cup", "red_plate", "red_bowl")
VARIANTS: tuple[str, ...] = ("on_table", "on_box", "in_box", "pour")
TASKS: tuple[str, ...] = ("pick_place", "pour")
POUR_TABLES: dict[str, str] = {"red_cup": "III", "red_plate": "IV", "red_bowl": "V"}

DISPLAY_NAMES: dict[str, str] = {
    "master_chef_can": "Master Chef",
    "green_plushie": "Green plushie",
    "pringles": "Pringles",
    "soft_scrub": "Soft Scrub",
    "sun_maid": "Sun maid",
    "yellow_cone": "Yellow cone",
    "white_cup": "White cup",
    "red_cup": "Red cup",
    "red_plate": "Red plate",
    "red_bowl": "Red bowl",
    "start": "Start",
    "goal": "Goal",
    "avg": "Avg",
    "worst": "Worst",
    "random": "Random",
}

BLOCKS: tuple[tuple[str, str], ...] = (
    ("success", "Success"),
    ("hand_disp_m", "Hand Disp.(m)"),
    ("plan_time_s", "Plan time (s)"),
)
DASH = "\u2013"  # en dash of ranges such as [49-94]
MEANS_NOTE = "Hand displacement and plan time are means over successful trials."
PAPER_TRIALS = 250

_PAPER_COLUMNS = ("table", "task", "object", "receiver", "selection", "success", "hand_disp_m", "plan_time_s")
_PAPER_CSV = Path("reference") / "paper_tables.csv"


# ----------------------------------------------------------------------------- inputs


def display_name(name: str) -> str:
    """Human-readable name of an object, receiver or selection as the paper prints it."""
    return DISPLAY_NAMES.get(name, name.replace("_", " ").capitalize())


def _rank(value: str, order: Sequence[str]) -> tuple[int, str]:
    return (order.index(value), "") if value in order else (len(order), value)


def group_sort_key(key: Sequence[str]) -> tuple[Any, ...]:
    """Sort key of a (task, variant, object, receiver[, selection]) tuple: the paper's order, then by name."""
    task, variant, obj, receiver = key[:4]
    objects = PAP_OBJECTS + tuple(o for o in POUR_OBJECTS if o not in PAP_OBJECTS)
    out: tuple[Any, ...] = (
        _rank(task, TASKS),
        _rank(variant, VARIANTS),
        _rank(receiver, RECEIVERS),
        _rank(obj, objects),
    )
    if len(key) > 4:
        out += (_rank(key[4], SELECTIONS),)
    return out


def prepare_records(records: pd.DataFrame) -> pd.DataFrame:
    """Validated copy of ``records`` with canonical dtypes.

    ``receiver`` becomes ``""`` where missing (pick-and-place), ``success`` bool, ``failure_reason``
    a string; duplicated (trial × selection) rows keep the last occurrence.

    Args:
        records: One row per trial × selection.

    Returns:
        The normalized copy.
    """
    missing = [c for c in REQUIRED_COLUMNS if c not in records.columns]
    if missing:
        raise ConfigError(f"records lack columns {missing}; required: {', '.join(REQUIRED_COLUMNS)}")
    df = records.copy()
    for col in ("task", "variant", "object", "selection"):
        df[col] = df[col].astype(str)
    df["receiver"] = df["receiver"].astype(object).where(df["receiver"].notna(), "").astype(str)
    df["success"] = df["success"].fillna(False).astype(bool)
    df["failure_reason"] = df["failure_reason"].astype(object).where(df["failure_reason"].notna(), "")
    df["failure_reason"] = df["failure_reason"].astype(str)
    for col in ("hand_disp_m", "plan_time_s", "rank_time_s"):
        df[col] = pd.to_numeric(df[col], errors="coerce").astype(float)
    df = df.drop_duplicates(subset=[*PAIR_KEYS, "selection"], keep="last")
    return df.reset_index(drop=True)


def _default_paper_paths() -> list[Path]:
    roots: list[Path] = []
    try:
        from graspbench.paths import assets_dir

        roots.append(assets_dir().parent)
    except AssetError:
        pass
    roots.append(Path(__file__).resolve().parents[2])
    out: list[Path] = []
    for root in roots:
        out += [root.parent / "shared" / _PAPER_CSV, root / "results" / _PAPER_CSV]
    return list(dict.fromkeys(out))


def load_paper_tables(path: str | Path | None = None) -> pd.DataFrame:
    """The paper's published figures, one row per (table, task, object, receiver, selection).

    Args:
        path: CSV file; by default ``../shared/reference/paper_tables.csv`` beside the repository,
            falling back to the copy shipped in ``results/reference/paper_tables.csv``.

    Returns:
        Columns table, task, object, receiver (``""`` for pick-and-place), selection, success
        [fraction], hand_disp_m [m], plan_time_s [s], trials.
    """
    if path is None:
        candidates = _default_paper_paths()
        found = [p for p in candidates if p.is_file()]
        if not found:
            raise AssetError(f"paper_tables.csv not found (tried {', '.join(map(str, candidates))})")
        path = found[0]
    path = Path(path)
    if not path.is_file():
        raise AssetError(f"paper tables file {path} does not exist")
    paper = pd.read_csv(path, comment="#")
    missing = [c for c in _PAPER_COLUMNS if c not in paper.columns]
    if missing:
        raise ConfigError(f"{path} lacks columns {missing}; required: {', '.join(_PAPER_COLUMNS)}")
    paper["receiver"] = paper["receiver"].astype(object).where(paper["receiver"].notna(), "").astype(str)
    for col in ("table", "task", "object", "selection"):
        paper[col] = paper[col].astype(str)
    if "trials" not in paper.columns:
        paper["trials"] = PAPER_TRIALS
    return paper


# ----------------------------------------------------------------------------- summary


def _reason_counts(reasons: pd.Series, top: int = 3) -> str:
    counts = reasons[reasons != ""].value_counts().sort_index()
    counts = counts.sort_values(ascending=False, kind="stable")  # ties in name order
    parts = [f"{reason} ({count})" for reason, count in counts.head(top).items()]
    if len(counts) > top:
        parts.append(f"+{int(counts.iloc[top:].sum())} other")
    return "; ".join(parts)


def summary(records: pd.DataFrame) -> pd.DataFrame:
    """Per (task, variant, object, receiver, selection): success with its Wilson 95% interval and means.

    Args:
        records: One row per trial × selection.

    Returns:
        Columns task, variant, object, receiver, selection, n, successes, success_rate, success_low,
        success_high, hand_disp_m_mean [m] and plan_time_s_mean / plan_time_s_median [s] over
        successful trials, plan_time_s_mean_all [s] over all trials, rank_time_s_mean [s], n_errors,
        failure_reasons (the top reasons with counts).
    """
    df = prepare_records(records)
    rows = []
    for key, g in df.groupby([*GROUP_KEYS, "selection"], sort=False):
        ok = g["success"].to_numpy()
        won = g[ok]
        errors = g["error"].fillna("").astype(str) if "error" in g.columns else pd.Series([], dtype=str)
        rows.append(
            {
                **dict(zip((*GROUP_KEYS, "selection"), key, strict=True)),
                "n": len(g),
                "successes": int(ok.sum()),
                "hand_disp_m_mean": float(won["hand_disp_m"].mean()) if len(won) else np.nan,
                "plan_time_s_mean": float(won["plan_time_s"].mean()) if len(won) else np.nan,
                "plan_time_s_median": float(won["plan_time_s"].median()) if len(won) else np.nan,
                "plan_time_s_mean_all": float(g["plan_time_s"].mean()),
                "rank_time_s_mean": float(g["rank_time_s"].mean()),
                "n_errors": int((errors != "").sum()),
                "failure_reasons": _reason_counts(g.loc[~ok, "failure_reason"]),
            }
        )
    columns = [
        *GROUP_KEYS,
        "selection",
        "n",
        "successes",
        "success_rate",
        "success_low",
        "success_high",
        "hand_disp_m_mean",
        "plan_time_s_mean",
        "plan_time_s_median",
        "plan_time_s_mean_all",
        "rank_time_s_mean",
        "n_errors",
        "failure_reasons",
    ]
    if not rows:
        return pd.DataFrame(columns=columns)
    rows.sort(key=lambda r: group_sort_key([r[k] for k in (*GROUP_KEYS, "selection")]))
    out = pd.DataFrame(rows)
    n = out["n"].to_numpy()
    k = out["successes"].to_numpy()
    low, high = wilson_interval(k, n)
    out["success_rate"] = k / n
    out["success_low"] = low
    out["success_high"] = high
    return out[columns]


# ----------------------------------------------------------------------------- tables


@dataclass(frozen=True)
class PaperTable:
    """One table, ours beside the paper's.

    Attributes:
        key: Short name, e.g. ``"I"`` or ``"III"``.
        caption: One-paragraph caption (states what is averaged over what).
        cells: Display strings; index = row labels (one or two levels), columns = (block, sub) pairs.
        long: Machine-readable numbers, one row per (row, selection, metric) with ours and the paper's.
    """

    key: str
    caption: str
    cells: pd.DataFrame
    long: pd.DataFrame

    @property
    def empty(self) -> bool:
        """Whether the table has no rows (no matching records)."""
        return self.cells.shape[0] == 0


LONG_COLUMNS: tuple[str, ...] = (
    "table",
    "task",
    "variant",
    "object",
    "receiver",
    "selection",
    "ours_selection",
    "metric",
    "ours",
    "ours_low",
    "ours_high",
    "ours_n",
    "ours_successes",
    "paper",
    "paper_trials",
)


def _paper_row(paper: pd.DataFrame, table: str, obj: str, receiver: str, selection: str) -> pd.Series | None:
    hit = paper[
        (paper["table"] == table)
        & (paper["object"] == obj)
        & (paper["receiver"] == receiver)
        & (paper["selection"] == selection)
    ]
    return None if hit.empty else hit.iloc[0]


def _fmt_pct(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{100.0 * x:.0f}%"


def _fmt_num(x: float) -> str:
    return "—" if not np.isfinite(x) else f"{x:.2f}"


def _with_paper(ours: str, paper: str | None) -> str:
    return ours if paper is None else f"{ours} ({paper})"


def _success_cell(row: pd.Series, paper: pd.Series | None, as_count: bool) -> str:
    if as_count:
        ours = f"{int(row['successes'])}/{int(row['n'])}"
        ref = None
        if paper is not None:
            trials = int(paper.get("trials", PAPER_TRIALS))
            ref = f"{round(float(paper['success']) * trials)}/{trials}"
        return _with_paper(ours, ref)
    lo, hi = 100.0 * row["success_low"], 100.0 * row["success_high"]
    ours = f"{_fmt_pct(row['success_rate'])} [{lo:.0f}{DASH}{hi:.0f}]"
    return _with_paper(ours, None if paper is None else _fmt_pct(float(paper["success"])))


def _metric_cell(row: pd.Series, paper: pd.Series | None, metric: str) -> str:
    ours = _fmt_num(float(row[f"{metric}_mean"]))
    return _with_paper(ours, None if paper is None else _fmt_num(float(paper[metric])))


def _long_rows(
    table: str,
    row: pd.Series,
    paper: pd.Series | None,
    selection: str,
) -> list[dict[str, Any]]:
    out = []
    for metric, _ in BLOCKS:
        if metric == "success":
            ours, lo, hi = row["success_rate"], row["success_low"], row["success_high"]
        else:
            ours, lo, hi = row[f"{metric}_mean"], np.nan, np.nan
        out.append(
            {
                "table": table,
                "task": row["task"],
                "variant": row["variant"],
                "object": row["object"],
                "receiver": row["receiver"],
                "selection": selection,
                "ours_selection": row["selection"],
                "metric": metric,
                "ours": float(ours),
                "ours_low": float(lo),
                "ours_high": float(hi),
                "ours_n": int(row["n"]),
                "ours_successes": int(row["successes"]),
                "paper": np.nan if paper is None else float(paper[metric]),
                "paper_trials": np.nan if paper is None else float(paper.get("trials", PAPER_TRIALS)),
            }
        )
    return out


def _objects_in(summ: pd.DataFrame, order: Sequence[str]) -> list[str]:
    present = list(dict.fromkeys(summ["object"]))
    return [o for o in order if o in present] + sorted(o for o in present if o not in order)


def _block_table(
    key: str,
    caption: str,
    summ: pd.DataFrame,
    paper: pd.DataFrame,
    object_order: Sequence[str],
    as_count: bool,
) -> PaperTable:
    """Rows = objects, column blocks Success | Hand Disp. | Plan time, each with Goal, Start, Avg."""
    selections = [s for s in PAPER_SELECTIONS if s in set(summ["selection"])]
    objects = _objects_in(summ, object_order)
    columns = pd.MultiIndex.from_tuples(
        [(label, display_name(s)) for _, label in BLOCKS for s in selections], names=["block", "selection"]
    )
    cells: list[list[str]] = []
    long: list[dict[str, Any]] = []
    for obj in objects:
        line = []
        for metric, _ in BLOCKS:
            for sel in selections:
                hit = summ[(summ["object"] == obj) & (summ["selection"] == sel)]
                if hit.empty:
                    line.append("—")
                    continue
                row = hit.iloc[0]
                ref = _paper_row(paper, key, obj, row["receiver"], sel)
                if metric == "success":
                    line.append(_success_cell(row, ref, as_count))
                    long += _long_rows(key, row, ref, sel)
                else:
                    line.append(_metric_cell(row, ref, metric))
        cells.append(line)
    index = pd.Index([display_name(o) for o in objects], name="Object")
    frame = pd.DataFrame(cells, index=index, columns=columns) if cells else pd.DataFrame(columns=columns)
    if not cells:
        frame.index.name = "Object"
    return PaperTable(key=key, caption=caption, cells=frame, long=_long_frame(long))


def _long_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=list(LONG_COLUMNS))


def _resolve(records: pd.DataFrame, paper: pd.DataFrame | None) -> tuple[pd.DataFrame, pd.DataFrame]:
    summ = records if "success_rate" in records.columns else summary(records)
    return summ, load_paper_tables() if paper is None else paper


def table_I(records: pd.DataFrame, paper: pd.DataFrame | None = None) -> PaperTable:
    """Table I: pick-and-place on the table, m_ag measured at the goal, at the start and averaged.

    Args:
        records: Records (or their :func:`summary`).
        paper: Published figures (:func:`load_paper_tables`); loaded by default.

    Returns:
        Rows = objects in the paper's order; cells "ours [Wilson 95%] (paper)".
    """
    summ, paper = _resolve(records, paper)
    part = summ[(summ["task"] == "pick_place") & (summ["variant"] == "on_table")]
    n = sorted(set(part["n"].astype(int)))
    caption = (
        f"Pick-and-place on the table: success rate [Wilson 95% interval] over {_n_text(n)} trials per "
        f"object, paper's figure in parentheses (250 trials). {MEANS_NOTE}"
    )
    return _block_table("I", caption, part, paper, PAP_OBJECTS, as_count=False)


def table_II(records: pd.DataFrame, paper: pd.DataFrame | None = None) -> PaperTable:
    """Table II: best (ranked first by the average m_ag, i.e. selection ``avg``) vs worst (ranked last).

    The paper's "best" rows repeat its Table I *goal* column although its caption says "average"; the
    paper's figures are shown as published, ours use the ``avg`` selection.

    Args:
        records: Records (or their :func:`summary`).
        paper: Published figures; loaded by default.

    Returns:
        Rows = (object, best|worst); columns Success, Hand Disp.(m), Plan time (s).
    """
    summ, paper = _resolve(records, paper)
    part = summ[(summ["task"] == "pick_place") & (summ["variant"] == "on_table")]
    objects = _objects_in(part, PAP_OBJECTS)
    ranks = [("best", "avg"), ("worst", "worst")]
    columns = pd.Index([label for _, label in BLOCKS], name="block")
    cells: list[list[str]] = []
    labels: list[tuple[str, str]] = []
    long: list[dict[str, Any]] = []
    for obj in objects:
        for rank, sel in ranks:
            hit = part[(part["object"] == obj) & (part["selection"] == sel)]
            if hit.empty:
                continue
            row = hit.iloc[0]
            ref = _paper_row(paper, "II", obj, "", rank)
            line = [_success_cell(row, ref, as_count=False)]
            line += [_metric_cell(row, ref, metric) for metric, _ in BLOCKS[1:]]
            cells.append(line)
            labels.append((display_name(obj), f"{rank} ({sel})" if rank != sel else rank))
            long += _long_rows("II", row, ref, rank)
    index = pd.MultiIndex.from_tuples(labels, names=["Object", "Grasp"]) if labels else None
    frame = pd.DataFrame(cells, index=index, columns=columns)
    if not labels:
        frame.index = pd.MultiIndex.from_tuples([], names=["Object", "Grasp"])
    caption = (
        "Pick-and-place on the table: grasp ranked best (ours: the avg selection) vs worst by the "
        "average m_ag; success [Wilson 95%], paper's figure in parentheses. The paper's best rows repeat "
        f"its Table I goal column, not its avg column. {MEANS_NOTE}"
    )
    return PaperTable(key="II", caption=caption, cells=frame, long=_long_frame(long))


def table_pour(
    records: pd.DataFrame, paper: pd.DataFrame | None = None, receiver: str = "red_cup"
) -> PaperTable:
    """Tables III (red_cup), IV (red_plate), V (red_bowl): pouring into one receiver.

    Args:
        records: Records (or their :func:`summary`).
        paper: Published figures; loaded by default.
        receiver: ``red_cup``, ``red_plate`` or ``red_bowl``.

    Returns:
        Rows = poured objects (pringles, white_cup, soft_scrub); success cells "k/n (paper k/250)".
    """
    if receiver not in POUR_TABLES:
        raise ConfigError(f"unknown receiver {receiver!r}; valid receivers are: {', '.join(POUR_TABLES)}")
    summ, paper = _resolve(records, paper)
    part = summ[(summ["task"] == "pour") & (summ["receiver"] == receiver)]
    caption = (
        f"Pouring into the {display_name(receiver).lower()}: successes/trials, paper's figure in "
        f"parentheses. {MEANS_NOTE}"
    )
    return _block_table(POUR_TABLES[receiver], caption, part, paper, POUR_OBJECTS, as_count=True)


def table_all(records: pd.DataFrame) -> PaperTable:
    """Success of every selection in every group of the study (beyond the paper: variants, random, worst).

    Args:
        records: Records (or their :func:`summary`).

    Returns:
        Rows = (task, variant, object, receiver); one column per selection present; cells
        "rate [Wilson 95%] k/n".
    """
    summ = records if "success_rate" in records.columns else summary(records)
    selections = [s for s in SELECTIONS if s in set(summ["selection"])]
    selections += sorted(set(summ["selection"]) - set(selections))
    groups = sorted({tuple(r) for r in summ[list(GROUP_KEYS)].itertuples(index=False)}, key=group_sort_key)
    cells, labels = [], []
    for g in groups:
        mask = np.logical_and.reduce([summ[k] == v for k, v in zip(GROUP_KEYS, g, strict=True)])
        part = summ[mask]
        line = []
        for sel in selections:
            hit = part[part["selection"] == sel]
            if hit.empty:
                line.append("—")
                continue
            row = hit.iloc[0]
            lo, hi = 100.0 * row["success_low"], 100.0 * row["success_high"]
            counts = f"{row['successes']}/{row['n']}"
            line.append(f"{_fmt_pct(row['success_rate'])} [{lo:.0f}{DASH}{hi:.0f}] {counts}")
        cells.append(line)
        labels.append((g[0], g[1], display_name(g[2]), display_name(g[3]) if g[3] else "—"))
    columns = pd.Index([display_name(s) for s in selections], name="selection")
    names = ["Task", "Variant", "Object", "Receiver"]
    index = (
        pd.MultiIndex.from_tuples(labels, names=names)
        if labels
        else pd.MultiIndex.from_tuples([], names=names)
    )
    frame = (
        pd.DataFrame(cells, index=index, columns=columns)
        if cells
        else pd.DataFrame(index=index, columns=columns)
    )
    caption = "Success of every selection in every group of this study: rate [Wilson 95%] successes/trials."
    return PaperTable(key="S1", caption=caption, cells=frame, long=_long_frame([]))


def paper_tables(records: pd.DataFrame, paper: pd.DataFrame | None = None) -> list[PaperTable]:
    """Tables I, II, III, IV, V (possibly empty) and the all-selections table S1, in that order."""
    summ, paper = _resolve(records, paper)
    out = [table_I(summ, paper), table_II(summ, paper)]
    out += [table_pour(summ, paper, r) for r in POUR_TABLES]
    return [*out, table_all(summ)]


def _n_text(ns: Sequence[int]) -> str:
    if not ns:
        return "0"
    return str(ns[0]) if len(ns) == 1 else f"{ns[0]}{DASH}{ns[-1]}"


# ----------------------------------------------------------------------------- renderers


def _header_rows(cells: pd.DataFrame) -> tuple[list[str], list[list[str]]]:
    index_names = [str(n) if n is not None else "" for n in cells.index.names]
    cols = cells.columns
    if isinstance(cols, pd.MultiIndex):
        levels = [[str(c[i]) for c in cols] for i in range(cols.nlevels)]
    else:
        levels = [[str(c) for c in cols]]
    return index_names, levels


def _row_labels(cells: pd.DataFrame) -> list[list[str]]:
    if isinstance(cells.index, pd.MultiIndex):
        return [[str(v) for v in t] for t in cells.index]
    return [[str(v)] for v in cells.index]


def to_markdown(table: PaperTable) -> str:
    """GitHub-flavoured Markdown: a bold caption line, then a pipe table (multi-level headers joined)."""

    def esc(s: str) -> str:
        return s.replace("|", "\\|")

    index_names, levels = _header_rows(table.cells)
    headers = index_names + [" ".join(dict.fromkeys(parts)).strip() for parts in zip(*levels, strict=True)]
    lines = [f"**Table {table.key}.** {table.caption}", ""]
    if table.empty:
        return "\n".join([*lines, "_No matching records._", ""])
    lines.append("| " + " | ".join(esc(h) for h in headers) + " |")
    lines.append(
        "|" + "|".join([":--"] * len(index_names) + ["--:"] * (len(headers) - len(index_names))) + "|"
    )
    for labels, values in zip(_row_labels(table.cells), table.cells.itertuples(index=False), strict=True):
        lines.append("| " + " | ".join(esc(str(v)) for v in [*labels, *values]) + " |")
    return "\n".join([*lines, ""])


_LATEX_ESCAPES = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
    DASH: "--",
    "—": "---",
}


def latex_escape(text: str) -> str:
    """Escape LaTeX special characters (and spell en/em dashes as ``--``/``---``)."""
    return "".join(_LATEX_ESCAPES.get(ch, ch) for ch in str(text))


def to_latex(table: PaperTable) -> str:
    """A booktabs ``table`` environment (\\toprule, \\midrule, \\bottomrule), every cell escaped."""
    index_names, levels = _header_rows(table.cells)
    n_idx = len(index_names)
    n_val = len(levels[0]) if levels else 0
    lines = [
        r"\begin{table}[h]",
        r"\centering",
        rf"\caption{{{latex_escape(table.caption)}}}",
        rf"\label{{tab:graspbench_{table.key}}}",
        r"\begin{tabular}{" + "l" * n_idx + "c" * n_val + "}",
        r"\toprule",
    ]
    if len(levels) > 1:
        top, spans, start = [], [], n_idx + 1
        groups: list[tuple[str, int]] = []
        for name in levels[0]:
            if groups and groups[-1][0] == name:
                groups[-1] = (name, groups[-1][1] + 1)
            else:
                groups.append((name, 1))
        for name, width in groups:
            top.append(
                rf"\multicolumn{{{width}}}{{c}}{{{latex_escape(name)}}}" if width > 1 else latex_escape(name)
            )
            spans.append(rf"\cmidrule(lr){{{start}-{start + width - 1}}}")
            start += width
        lines.append(" & ".join([""] * n_idx + top) + r" \\")
        lines.append(" ".join(spans))
        lines.append(
            " & ".join([latex_escape(n) for n in index_names] + [latex_escape(s) for s in levels[-1]])
            + r" \\"
        )
    else:
        lines.append(" & ".join(latex_escape(h) for h in index_names + levels[0]) + r" \\")
    lines.append(r"\midrule")
    if table.empty:
        lines.append(rf"\multicolumn{{{n_idx + n_val}}}{{c}}{{no matching records}} \\")
    for labels, values in zip(_row_labels(table.cells), table.cells.itertuples(index=False), strict=True):
        lines.append(" & ".join(latex_escape(str(v)) for v in [*labels, *values]) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
    return "\n".join(lines)


def to_long(tables: Iterable[PaperTable]) -> pd.DataFrame:
    """Long, machine-readable numbers of several tables: ours and the paper's in separate columns."""
    parts = [t.long for t in tables if not t.long.empty]
    return pd.concat(parts, ignore_index=True) if parts else _long_frame([])


# ----------------------------------------------------------------------------- paired tests

PAIRS: tuple[tuple[str, str], ...] = (
    ("avg", "start"),
    ("goal", "start"),
    ("avg", "goal"),
    ("avg", "worst"),
    ("avg", "random"),
    ("start", "random"),
)

PAIRED_COLUMNS: tuple[str, ...] = (
    "a",
    "b",
    "n_pairs",
    "a_successes",
    "b_successes",
    "a_rate",
    "b_rate",
    "b01",
    "b10",
    "p_value",
)


def paired_tests(
    records: pd.DataFrame,
    pairs: Sequence[tuple[str, str]] = PAIRS,
    by: Sequence[str] = ("task", "variant", "object", "receiver"),
) -> pd.DataFrame:
    """Exact McNemar tests between selections on the same trials.

    A pair of rows is the same (task, variant, object, receiver, trial, seed) under selections a and b;
    groups are formed by ``by`` (pass ``("task",)`` to pool over objects and receivers).

    Args:
        records: One row per trial × selection.
        pairs: (a, b) selection pairs.
        by: Grouping columns, a subset of task, variant, object, receiver.

    Returns:
        One row per group × pair present: the ``by`` columns, a, b, n_pairs, a_successes, b_successes,
        a_rate, b_rate, b01 (a failed, b succeeded), b10 (a succeeded, b failed), p_value.
    """
    bad = [k for k in by if k not in GROUP_KEYS]
    if bad:
        raise ConfigError(f"cannot group paired tests by {bad}; valid keys are: {', '.join(GROUP_KEYS)}")
    df = prepare_records(records)
    wide = df.pivot_table(index=list(PAIR_KEYS), columns="selection", values="success", aggfunc="last")
    wide = wide.reset_index()
    rows = []
    for key, g in wide.groupby(list(by), sort=False) if len(by) else [((), wide)]:
        key = key if isinstance(key, tuple) else (key,)
        for a, b in pairs:
            if a not in g.columns or b not in g.columns:
                continue
            both = g[[a, b]].dropna()
            if both.empty:
                continue
            x = both[a].astype(bool).to_numpy()
            y = both[b].astype(bool).to_numpy()
            res = mcnemar_exact(x, y)
            rows.append(
                {
                    **dict(zip(by, key, strict=True)),
                    "a": a,
                    "b": b,
                    "n_pairs": len(x),
                    "a_successes": int(x.sum()),
                    "b_successes": int(y.sum()),
                    "a_rate": float(x.mean()),
                    "b_rate": float(y.mean()),
                    "b01": res.b01,
                    "b10": res.b10,
                    "p_value": res.p_value,
                }
            )
    columns = [*by, *PAIRED_COLUMNS]
    if not rows:
        return pd.DataFrame(columns=columns)
    if len(by) == len(GROUP_KEYS):
        order = {p: i for i, p in enumerate(pairs)}
        rows.sort(key=lambda r: (group_sort_key([r[k] for k in GROUP_KEYS]), order[(r["a"], r["b"])]))
    return pd.DataFrame(rows)[columns]


def paired_tests_report(records: pd.DataFrame) -> pd.DataFrame:
    """Per-group McNemar tests followed by tests pooled per task (object and receiver ``"all"``)."""
    per_group = paired_tests(records)
    pooled = paired_tests(records, by=("task",))
    if not pooled.empty:
        pooled = pooled.assign(variant="all", object="all", receiver="all")[list(per_group.columns)]
    parts = [p for p in (per_group, pooled) if not p.empty]
    return pd.concat(parts, ignore_index=True) if parts else per_group


# ----------------------------------------------------------------------------- report


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :mod:`graspbench.fileio`)."""
    return fileio.atomic_write_text(path, text)


def _trial_counts(df: pd.DataFrame) -> str:
    if df.empty:
        return "no records"
    trials = df.drop_duplicates(list(PAIR_KEYS))
    parts = []
    for (task, variant), g in trials.groupby(["task", "variant"], sort=False):
        parts.append(f"{task}/{variant}: {len(g)} trials over {g['object'].nunique()} object(s)")
    return f"{len(df)} records, {len(trials)} trials — " + "; ".join(parts)


def write_report(
    records: pd.DataFrame,
    out_dir: Path,
    paper: pd.DataFrame | None = None,
    meta: dict[str, Any] | None = None,
) -> list[Path]:
    """Write every table, the paired tests, the claims report and the plots into ``out_dir``.

    Files: tables.md, tables.tex, summary.csv, tables_long.csv, paired_tests.csv, report.md,
    success_by_object.png, disp_time.png. Each is written atomically (temporary file + os.replace).

    Args:
        records: One row per trial × selection.
        out_dir: Output folder (created if missing).
        paper: Published figures; loaded by default.
        meta: Facts about the run printed at the top of report.md (command, machine, wall time, ...).

    Returns:
        The paths written.
    """
    from graspbench.report.claims import claims as make_claims
    from graspbench.report.claims import claims_markdown
    from graspbench.report.plots import plot_disp_time, plot_success_by_object

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paper = load_paper_tables() if paper is None else paper
    df = prepare_records(records)
    summ = summary(df)
    tables = paper_tables(summ, paper)
    shown = [t for t in tables if not t.empty]
    omitted = [t.key for t in tables if t.empty]
    omitted_text = f"Tables without matching records (omitted): {', '.join(omitted)}.\n" if omitted else ""
    tables_md = "\n".join(to_markdown(t) for t in shown) + ("\n" + omitted_text if omitted_text else "")

    written = [
        atomic_write_text(out_dir / "tables.md", "# Tables\n\n" + tables_md),
        atomic_write_text(
            out_dir / "tables.tex", "% requires \\usepackage{booktabs}\n" + "\n".join(map(to_latex, shown))
        ),
        atomic_write_text(out_dir / "summary.csv", summ.to_csv(index=False)),
        atomic_write_text(out_dir / "tables_long.csv", to_long(tables).to_csv(index=False)),
        atomic_write_text(out_dir / "paired_tests.csv", paired_tests_report(df).to_csv(index=False)),
    ]
    plots = [
        plot_success_by_object(df, out_dir / "success_by_object.png", paper),
        plot_disp_time(df, out_dir / "disp_time.png", paper),
    ]

    lines = ["# graspbench report: grasp selection for two-step tasks", ""]
    lines += ["## Run", ""]
    for k, v in (meta or {}).items():
        lines.append(f"- **{k}**: {v}")
    lines += [f"- **records**: {_trial_counts(df)}", ""]
    lines += ["## The paper's claims", "", claims_markdown(make_claims(df)), ""]
    lines += ["## Tables", "", tables_md, ""]
    lines += ["## Plots", ""]
    lines += [f"![{p.stem}]({p.name})" for p in plots]
    lines += [
        "",
        "Success with Wilson 95% intervals per object and selection; the paper's figures as black "
        "diamonds. Hand displacement and plan time over successful trials; the paper's mean over the "
        "same objects as black diamonds.",
        "",
    ]
    written.append(atomic_write_text(out_dir / "report.md", "\n".join(lines)))
    return written + plots
