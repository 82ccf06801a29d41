"""Studies: one deterministic trial (:mod:`~graspbench.experiment.trial`), the parallel, resumable
runner (:mod:`~graspbench.experiment.runner`) and the append-only record store
(:mod:`~graspbench.experiment.store`).

Typical use::

    from graspbench.experiment import StudySettings, TrialKey, trial_result

    result = trial_result(StudySettings(), TrialKey("pick_place", "on_table", "pringles", None, 0, 0))
    plan = result.selection("avg").outcome  # segments with joint paths [rad] and held flags
    verdict = result.selection("avg").execution  # the plan executed in physics (None: not executed)

:class:`TrialKey` loads nothing heavy; the other names load MuJoCo and OMPL (trial) or the runner's
dependencies when first used, so that reading records does not.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from graspbench._lazy import lazy_getattr
from graspbench.experiment.key import TrialKey

if TYPE_CHECKING:
    from graspbench.experiment.runner import StudySummary, run_study
    from graspbench.experiment.settings import StudySettings
    from graspbench.experiment.store import RecordStore
    from graspbench.experiment.trial import (
        Bench,
        PlanState,
        Ranking,
        SelectionResult,
        TrialResult,
        bench,
        draw_instance,
        execute_plan,
        physics_model,
        plan_grasp,
        rows_of,
        run_trial,
        trial_result,
    )

__all__ = [
    "Bench",
    "PlanState",
    "Ranking",
    "RecordStore",
    "SelectionResult",
    "StudySettings",
    "StudySummary",
    "TrialKey",
    "TrialResult",
    "bench",
    "draw_instance",
    "execute_plan",
    "physics_model",
    "plan_grasp",
    "rows_of",
    "run_study",
    "run_trial",
    "trial_result",
]

_LAZY = {
    "StudySummary": "runner",
    "run_study": "runner",
    "StudySettings": "settings",
    "RecordStore": "store",
    "Bench": "trial",
    "PlanState": "trial",
    "Ranking": "trial",
    "SelectionResult": "trial",
    "TrialResult": "trial",
    "bench": "trial",
    "draw_instance": "trial",
    "execute_plan": "trial",
    "physics_model": "trial",
    "plan_grasp": "trial",
    "rows_of": "trial",
    "run_trial": "trial",
    "trial_result": "trial",
}


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
