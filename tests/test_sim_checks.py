"""Tests of the executed verdict's named checks at their thresholds."""

from __future__ import annotations

from graspbench.sim import checks
from graspbench.sim.config import ExecConfig

CFG = ExecConfig()


def test_every_reason_is_listed_once() -> None:
    assert len(set(checks.EXEC_FAILURES)) == len(checks.EXEC_FAILURES) == 8
    assert all(r.startswith("exec_") for r in checks.EXEC_FAILURES)


def test_thresholds_are_inclusive_limits() -> None:
    assert checks.slipped(0.01, 10.0, CFG) == ""
    assert checks.slipped(0.0101, 0.0, CFG) == "exec_slip"
    assert checks.slipped(0.0, 10.1, CFG) == "exec_slip"
    assert checks.dropped(0.05, CFG) == "" and checks.dropped(0.051, CFG) == "exec_drop"
    assert checks.knocked(0.01, 5.0, CFG) == "" and checks.knocked(0.011, 0.0, CFG) == "exec_knocked"
    assert checks.placed_offset(0.02, CFG) == "" and checks.placed_offset(0.021, CFG) == "exec_place_offset"
    assert checks.tipped(10.0, CFG) == "" and checks.tipped(10.5, CFG) == "exec_tipped"
    assert checks.spilled(0.9, CFG) == "" and checks.spilled(0.85, CFG) == "exec_spill"
    assert checks.harmful_contact(30.0, CFG) == "" and checks.harmful_contact(30.1, CFG) == "exec_collision"
    assert checks.timed_out(2.0, 2.0) == "" and checks.timed_out(2.01, 2.0) == "exec_timeout"
    assert (
        checks.touching_after_release(True) == "exec_knocked" and checks.touching_after_release(False) == ""
    )


def test_rest_and_nan_are_judged_safely() -> None:
    assert checks.at_rest(0.005, 0.05, CFG) and not checks.at_rest(0.02, 0.0, CFG)
    nan = float("nan")
    assert checks.placed_offset(nan, CFG) == "exec_place_offset"
    assert checks.tipped(nan, CFG) == "exec_tipped"
    assert checks.spilled(nan, CFG) == "exec_spill"


def test_thresholds_follow_the_config() -> None:
    strict = ExecConfig(held_drift_m=0.002, pour_fraction=1.0)
    assert checks.slipped(0.003, 0.0, strict) == "exec_slip"
    assert checks.spilled(0.95, strict) == "exec_spill"
