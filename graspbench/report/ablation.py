"""Protocol ablations: which of a study's protocol choices decides a claim.

An *ablation* is the same study with one protocol choice changed (e.g. one goal guess per grasp,
``planner.goal_set=false``; the paper's tilt alone, ``task.pour.tilt_to_empty=false``), run on a
subset of the study's trials (the same trial keys: task, variant, object, receiver, index, seed).
Both are restricted to the trials they share (:func:`common_trials`), every claim is decided on
each (:func:`compare_claims`), on every verdict both hold, and a claim whose decision differs is
*decided by* that choice. :func:`ablations_markdown` writes this as a section of ``report.md``: the
pooled success per task, verdict and selection under each setting, the claims side by side, and one
sentence per ablation naming the claims it changes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import pandas as pd

from graspbench.errors import ConfigError
from graspbench.report.claims import Claim, verdict
from graspbench.report.names import SELECTION_ORDER, display_name, ordered
from graspbench.report.records import PAIR_KEYS, Records, prepare_records
from graspbench.report.stability import Decide


def _trial_keys(df: pd.DataFrame) -> pd.Series:
    return df[list(PAIR_KEYS)].fillna({"receiver": ""}).apply(tuple, axis=1)


def common_trials(a: pd.DataFrame, b: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The rows of both studies whose trial (task, variant, object, receiver, index, seed) both hold.

    Args:
        a: Records of one study (one row per trial × selection).
        b: Records of the other.

    Returns:
        The rows of ``a`` and of ``b`` on the shared trials, each re-indexed from 0.
    """
    ka, kb = _trial_keys(a), _trial_keys(b)
    both = set(ka) & set(kb)
    return a[ka.isin(both)].reset_index(drop=True), b[kb.isin(both)].reset_index(drop=True)


@dataclass(frozen=True)
class ClaimChange:
    """One claim decided on the shared trials under the study's protocol and under an ablation's.

    Attributes:
        key: The claim's key ("C6", ...).
        verdict: The success both were decided on (``planned`` or ``executed``).
        study: The claim under the study's protocol.
        ablation: The claim under the ablation's.
    """

    key: str
    verdict: str
    study: Claim
    ablation: Claim

    @property
    def changed(self) -> bool:
        """Whether the two decisions differ (SUPPORTED, NOT SUPPORTED or NOT ENOUGH DATA)."""
        return verdict(self.study) != verdict(self.ablation)


@dataclass(frozen=True)
class Ablation:
    """A study and one ablation of it, on the trials both hold.

    Attributes:
        name: The ablation's name (what it changes, e.g. ``one_guess``).
        study: The study's records on the shared trials.
        ablation: The ablation's records on the shared trials.
        n_trials: Shared trials.
    """

    name: str
    study: Records
    ablation: Records
    n_trials: int

    @property
    def verdicts(self) -> tuple[str, ...]:
        """The verdicts both hold, in order."""
        return tuple(v for v in self.study.verdicts if v in self.ablation.verdicts)


def pair_ablation(name: str, study: pd.DataFrame | Records, ablation: pd.DataFrame | Records) -> Ablation:
    """The study and the ablation restricted to their shared trials.

    Raises:
        ConfigError: They share no trial.
    """
    a = study.frame if isinstance(study, Records) else study
    b = ablation.frame if isinstance(ablation, Records) else ablation
    ra, rb = common_trials(a, b)
    if ra.empty:
        raise ConfigError(
            f"ablation {name!r}: its records share no trial with the study's (the same task, variant, "
            "object, receiver, trial index and seed); run it on the study's trials, e.g. trials=25"
        )
    n = len(ra.drop_duplicates(list(PAIR_KEYS)))
    return Ablation(name, prepare_records(ra), prepare_records(rb), n)


def compare_claims(pair: Ablation, decide: Decide) -> list[ClaimChange]:
    """Every claim of ``decide`` under both protocols, on each verdict both hold, in order."""
    out = []
    for v in pair.verdicts:
        for ca, cb in zip(decide(pair.study, verdict=v), decide(pair.ablation, verdict=v), strict=True):
            out.append(ClaimChange(ca.key, v, ca, cb))
    return out


def pooled_success(pair: Ablation) -> pd.DataFrame:
    """Pooled success per task, verdict, setting and selection on the shared trials.

    Returns:
        Columns ``task``, ``verdict``, ``setting`` (``study`` or the ablation's name), then one
        column per selection (a share in [0, 1]).
    """
    rows = []
    for setting, rec in (("study", pair.study), (pair.name, pair.ablation)):
        for v in pair.verdicts:
            df = rec.frame.assign(_ok=rec.success(v).fillna(False).astype(float).to_numpy())
            for task, g in df.groupby("task", sort=False):
                rates = g.groupby("selection")["_ok"].mean()
                rows.append({"task": task, "verdict": v, "setting": setting, **rates.to_dict()})
    table = pd.DataFrame(rows)
    sels = ordered([c for c in table.columns if c not in ("task", "verdict", "setting")], SELECTION_ORDER)
    return table[["task", "verdict", "setting", *sels]]


def _decided_by(name: str, changes: Sequence[ClaimChange]) -> str:
    moved = [c for c in changes if c.changed]
    if not moved:
        return f"No claim's decision depends on `{name}` on these trials."
    parts = [
        f"{c.key} on {c.verdict} success ({verdict(c.study)} here, {verdict(c.ablation)} with `{name}`)"
        for c in moved
    ]
    return f"Decided by `{name}`: " + "; ".join(parts) + "."


def pair_ablations(
    study: pd.DataFrame | Records, ablations: Mapping[str, pd.DataFrame | Records]
) -> list[Ablation]:
    """:func:`pair_ablation` for each named ablation, in order.

    Raises:
        ConfigError: An ablation shares no trial with the study.
    """
    return [pair_ablation(name, study, records) for name, records in ablations.items()]


def ablations_markdown(pairs: Sequence[Ablation], decide: Decide) -> list[str]:
    """A report section: for each ablation, success and claims beside the study's on shared trials.

    Args:
        pairs: The study paired with each ablation (:func:`pair_ablations`).
        decide: The claims function (:func:`~graspbench.report.claims.claims`).

    Returns:
        Markdown lines (none without ablations).
    """
    if not pairs:
        return []
    lines = [
        "## Protocol choices",
        "",
        "Each ablation is this study with one protocol choice changed, run on some of its trials. "
        "Both are compared on the trials they share; a claim whose decision differs between them is "
        "decided by that choice.",
        "",
    ]
    for pair in pairs:
        name = pair.name
        table = pooled_success(pair)
        sels = [c for c in table.columns if c not in ("task", "verdict", "setting")]
        lines += [f"### `{name}` ({pair.n_trials} shared trials)", ""]
        lines += ["| task | verdict | setting | " + " | ".join(display_name(s) for s in sels) + " |"]
        lines += ["|---|---|---|" + "---:|" * len(sels)]
        order = {v: i for i, v in enumerate(pair.verdicts)}
        table = table.sort_values(
            ["task", "verdict"], key=lambda c: c.map(order) if c.name == "verdict" else c
        )
        for _, r in table.iterrows():
            cells = " | ".join("" if pd.isna(r[s]) else f"{r[s]:.1%}" for s in sels)
            lines.append(f"| {r['task']} | {r['verdict']} | {r['setting']} | {cells} |")
        changes = compare_claims(pair, decide)
        head = " | ".join(f"{v}: study | {v}: `{name}`" for v in pair.verdicts)
        lines += ["", f"| claim | {head} |", "|---|" + "---|---|" * len(pair.verdicts)]
        for key in dict.fromkeys(c.key for c in changes):
            decisions: list[str] = []
            for c in (c for c in changes if c.key == key):
                decisions += [verdict(c.study), verdict(c.ablation) + (" (changed)" if c.changed else "")]
            lines.append(f"| {key} | " + " | ".join(decisions) + " |")
        lines += ["", _decided_by(name, changes), ""]
    return lines
