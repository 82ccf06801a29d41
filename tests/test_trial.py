"""Tests of one trial: determinism (in and across processes), records, selections, bad keys."""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from graspbench import metric
from graspbench.errors import ConfigError, UnknownNameError
from graspbench.experiment import trial as trial_mod
from graspbench.experiment.runner import TrialKey
from graspbench.experiment.store import RECORD_COLUMNS
from graspbench.experiment.trial import (
    SELECTIONS,
    StudySettings,
    _bench,
    run_trial,
    sample_instance,
    trial_rng,
    validate_key,
)
from graspbench.planning.pipeline import PlannerConfig
from graspbench.tasks.pick_place import VARIANTS
from graspbench.tasks.pour import POURED, RECEIVERS
from graspbench.world.objects import list_objects

REPO = Path(__file__).resolve().parent.parent
# A planning budget no OMPL call of these trials comes near: then nothing is stopped by the clock
# and the records cannot depend on the load of the machine the tests share.
SETTINGS = StudySettings(planner=PlannerConfig(time_limit_s=10.0))
PP_KEY = TrialKey("pick_place", "on_table", "pringles", None, 0, 0)  # every OMPL call ends well within budget
POUR_KEY = TrialKey("pour", "", "pringles", "red_bowl", 1, 0)  # every OMPL call ends well within budget
TIMING = ("plan_time_s", "rank_time_s", "segment_times_s")


def _strip(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows without their wall-time columns, NaN made comparable."""
    out = []
    for r in rows:
        out.append(
            {
                k: ("nan" if isinstance(v, float) and math.isnan(v) else v)
                for k, v in r.items()
                if k not in TIMING
            }
        )
    return out


@pytest.fixture(scope="module")
def pp_rows() -> list[dict[str, Any]]:
    return run_trial(SETTINGS, PP_KEY)


# ---------------------------------------------------------------------------- determinism
def test_a_trial_run_twice_gives_identical_records(pp_rows: list[dict[str, Any]]) -> None:
    # No planning stage stopped by the wall clock: then the records are a pure function of the key.
    assert not any(r["failure_reason"].startswith("plan_timeout") for r in pp_rows)
    run_trial(SETTINGS, TrialKey("pick_place", "on_table", "pringles", None, 2, 0))  # another trial between
    again = run_trial(SETTINGS, PP_KEY)
    assert _strip(again) == _strip(pp_rows)


def test_a_pour_trial_run_twice_gives_identical_records() -> None:
    a = run_trial(SETTINGS, POUR_KEY)
    assert not any(r["failure_reason"].startswith("plan_timeout") for r in a)
    assert any(r["success"] for r in a)
    assert _strip(run_trial(SETTINGS, POUR_KEY)) == _strip(a)


def test_a_trial_in_a_separate_process_gives_identical_records(pp_rows: list[dict[str, Any]]) -> None:
    code = textwrap.dedent(
        f"""
        import json
        from graspbench.experiment.runner import TrialKey
        from graspbench.experiment.trial import StudySettings, run_trial
        from graspbench.planning.pipeline import PlannerConfig
        settings = StudySettings(planner=PlannerConfig(time_limit_s=10.0))
        rows = run_trial(settings, TrialKey(*{list(PP_KEY.as_tuple())!r}))
        print(json.dumps(rows))
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    other = json.loads(proc.stdout.strip().splitlines()[-1])
    assert _strip(other) == _strip(json.loads(json.dumps(pp_rows)))


def test_different_trial_indices_give_different_instances() -> None:
    arm, b = _bench(SETTINGS, PP_KEY)
    a = sample_instance(SETTINGS, PP_KEY, arm, b)
    c = sample_instance(SETTINGS, TrialKey("pick_place", "on_table", "pringles", None, 1, 0), arm, b)
    d = sample_instance(SETTINGS, TrialKey("pick_place", "on_table", "pringles", None, 0, 1), arm, b)
    assert a is not None and c is not None and d is not None
    assert not np.allclose(a.T_world_start, c.T_world_start)
    assert not np.allclose(a.T_world_start, d.T_world_start)  # the seed matters as well
    assert a.p_goal is not None and c.p_goal is not None and not np.allclose(a.p_goal, c.p_goal)
    again = sample_instance(SETTINGS, PP_KEY, arm, b)
    assert again is not None
    np.testing.assert_array_equal(again.T_world_start, a.T_world_start)
    np.testing.assert_array_equal(again.m_a_goal, a.m_a_goal)


def test_trial_rng_depends_on_every_key_field() -> None:
    base = trial_rng(PP_KEY).random(4)
    np.testing.assert_array_equal(trial_rng(PP_KEY).random(4), base)
    for k in (
        TrialKey("pick_place", "on_box", "pringles", None, 0, 0),
        TrialKey("pick_place", "on_table", "soft_scrub", None, 0, 0),
        TrialKey("pick_place", "on_table", "pringles", None, 2, 0),
        TrialKey("pick_place", "on_table", "pringles", None, 0, 7),
        TrialKey("pour", "on_table", "pringles", "red_cup", 0, 0),
    ):
        assert not np.allclose(trial_rng(k).random(4), base)


# ---------------------------------------------------------------------------- records and selections
def test_rows_have_one_entry_per_selection_and_the_record_columns(pp_rows: list[dict[str, Any]]) -> None:
    assert [r["selection"] for r in pp_rows] == list(SELECTIONS)
    for r in pp_rows:
        assert set(r) == set(RECORD_COLUMNS)
        assert {k: r[k] for k in PP_KEY.as_dict()} == PP_KEY.as_dict()
        assert r["error"] == ""
        if r["success"]:
            assert r["failure_reason"] == "" and r["hand_disp_m"] > 0
        else:
            assert r["failure_reason"] and math.isnan(r["hand_disp_m"])
        assert r["rank_time_s"] > 0 and r["plan_time_s"] > 0 and r["n_checks"] > 0
        assert isinstance(json.loads(r["segment_times_s"]), dict)
    sub = run_trial(dataclasses.replace(SETTINGS, selections=("avg", "start")), PP_KEY)
    assert [r["selection"] for r in sub] == ["avg", "start"]
    assert _strip(sub) == _strip([pp_rows[2], pp_rows[0]])


def test_selected_grasps_follow_the_metric(pp_rows: list[dict[str, Any]]) -> None:
    arm, b = _bench(SETTINGS, PP_KEY)
    inst = sample_instance(SETTINGS, PP_KEY, arm, b)
    assert inst is not None
    s, e = inst.start.m_a, inst.m_a_goal
    by = {r["selection"]: r for r in pp_rows}
    for rule in ("start", "goal", "avg"):
        assert by[rule]["grasp_id"] == metric.select(rule, s, e, b.m_g)
    assert by["worst"]["grasp_id"] == int(metric.ranking("avg", s, e, b.m_g)[-1])
    rng = np.random.default_rng([PP_KEY.seed, zlib.crc32(b"random-selection"), PP_KEY.trial])
    assert by["random"]["grasp_id"] == metric.select("random", s, e, b.m_g, rng=rng)
    for r in pp_rows:
        g = r["grasp_id"]
        assert s[g] > 0  # always from G
        assert (r["m_a_start"], r["m_a_goal"]) == (int(s[g]), int(e[g]))
        assert r["n_feasible"] == int(np.count_nonzero(s > 0))
        assert r["n_grasps"] == len(b.grasps)
    # Selections that pick the same grasp share one plan.
    for a in pp_rows:
        for c in pp_rows:
            if a["grasp_id"] == c["grasp_id"]:
                assert (a["success"], a["n_checks"], a["plan_time_s"]) == (
                    c["success"],
                    c["n_checks"],
                    c["plan_time_s"],
                )
                assert a["hand_disp_m"] == c["hand_disp_m"] or (
                    math.isnan(a["hand_disp_m"]) and math.isnan(c["hand_disp_m"])
                )


# ---------------------------------------------------------------------------- bad keys
@pytest.mark.parametrize(
    "key, kind, valid",
    [
        (TrialKey("fly", "on_table", "pringles", None, 0, 0), "task", ("pick_place", "pour")),
        (TrialKey("pick_place", "on_table", "teapot", None, 0, 0), "object", tuple(list_objects())),
        (TrialKey("pick_place", "on_shelf", "pringles", None, 0, 0), "variant", VARIANTS),
        (TrialKey("pour", "", "pringles", "sink", 0, 0), "receiver", RECEIVERS),
        (TrialKey("pour", "", "master_chef_can", "red_cup", 0, 0), "poured object", POURED),
    ],
)
def test_unknown_names_are_refused_before_any_work(
    key: TrialKey, kind: str, valid: tuple[str, ...], monkeypatch: pytest.MonkeyPatch
) -> None:
    with pytest.raises(UnknownNameError) as e:
        validate_key(key)
    msg = str(e.value)
    assert kind in msg and all(v in msg for v in valid) and "\n" not in msg

    def no_world(*args: object) -> None:
        raise AssertionError("a world was built for a bad key")

    monkeypatch.setattr(trial_mod, "_bench", no_world)
    with pytest.raises(UnknownNameError):
        run_trial(SETTINGS, key)


def test_negative_trial_index_is_refused() -> None:
    with pytest.raises(ConfigError, match="non-negative"):
        validate_key(TrialKey("pick_place", "on_table", "pringles", None, -1, 0))


def test_study_settings_refuse_bad_selections() -> None:
    with pytest.raises(UnknownNameError) as e:
        StudySettings(selections=("start", "best"))
    assert "random" in str(e.value)
    with pytest.raises(ConfigError):
        StudySettings(selections=())
