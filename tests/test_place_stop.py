"""The guarded put-down (``execute.place_stop``): on for the Panda from its robot file, off for the
LWA4 and the iiwa (the paper's protocol), and in physics it stops lowering the held object once the
table carries it, instead of pressing an object that sits lower in the jaws into the table."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from graspbench.config import register_schema, study_from_config
from graspbench.errors import ConfigError
from graspbench.experiment.settings import StudySettings
from graspbench.experiment.trial import TrialKey, bench, execute_plan, trial_result
from graspbench.planning.config import PlannerConfig
from graspbench.robot.description import RobotDescription, load_robot, read_robot_file, robot_file
from graspbench.sim.config import ExecConfig
from graspbench.sim.model import build_physics_model

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


def _execute_settings(*overrides: str) -> ExecConfig:
    register_schema()
    with initialize_config_dir(str(CONFIGS), version_base="1.3"):
        cfg = compose("config", overrides=["+experiment=smoke", *overrides])
    settings = study_from_config(cfg).settings.execute
    assert settings is not None
    return settings


def test_the_guarded_put_down_comes_from_the_robot_file() -> None:
    assert load_robot("panda").place_stop and not load_robot("lwa4").place_stop
    assert not load_robot("iiwa14").place_stop
    assert _execute_settings("robot=panda").place_stop
    assert not _execute_settings().place_stop  # the LWA4: the put-down descends the planned distance
    assert not _execute_settings("robot=iiwa14").place_stop
    assert not _execute_settings("robot=panda", "execute.place_stop=false").place_stop  # a study overrides it
    assert _execute_settings("execute.place_stop=true").place_stop


@pytest.mark.parametrize("value", ["yes", 1])
def test_a_malformed_place_stop_is_refused(value: object) -> None:
    values = read_robot_file(robot_file("panda"))
    values["place_stop"] = value
    with pytest.raises(ConfigError) as info:
        RobotDescription.from_mapping(values)
    assert "place_stop must be true or false" in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(ConfigError, match=r"execute\.place_stop must be true or false"):
        ExecConfig(place_stop=value)  # type: ignore[arg-type]


def test_the_guarded_put_down_stops_where_the_table_carries_the_object() -> None:
    """pringles, trial 2 on the Panda (one goal guess per grasp): the can settles lower in the jaws
    while carried, so the put-down that descends the planned distance presses it into the table far
    above the 30 N limit (73 N measured); guarded, the arm stops once the table carries the can and
    the put-down succeeds with its push well below the limit (19 N measured)."""
    study = StudySettings(robot="panda", planner=PlannerConfig(goal_set=False), execute=None)
    key = TrialKey(task="pick_place", variant="on_table", object="pringles", receiver=None, trial=2, seed=0)
    chosen = next(
        s for s in trial_result(study, key).selections if s.outcome is not None and s.outcome.success
    )
    assert chosen.outcome is not None and chosen.state is not None
    robot = study.robot_description
    limits = {"velocity_limits": robot.velocity_limits, "acceleration_limits": robot.acceleration_limits}
    spec = bench(study, key).world.spec
    verdicts = {}
    for guarded in (False, True):
        cfg = ExecConfig(**limits, place_stop=guarded)
        ex = execute_plan(build_physics_model(spec, cfg), key.task, chosen.outcome, chosen.state, cfg)
        verdicts[guarded] = ex
    pressed, guarded_ex = verdicts[False], verdicts[True]
    assert pressed.failure_reason == "exec_collision" and pressed.failed_phase == "place"
    assert pressed.max_object_force_n > 1.5 * 30.0
    assert guarded_ex.failure_reason != "exec_collision"
    assert guarded_ex.max_object_force_n < 0.8 * 30.0
    # Put down where the table stopped it: within the place threshold (20 mm) with room (11 mm measured).
    assert guarded_ex.place_error_m < 0.8 * ExecConfig().place_error_m
    # The two executions are the same up to the put-down: the guard changes nothing before it.
    assert pressed.phases[:4] == guarded_ex.phases[:4]
    assert pressed.slip_m == guarded_ex.slip_m
