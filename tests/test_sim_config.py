"""Tests of the physics-execution settings: defaults, validation, one-line errors."""

from __future__ import annotations

import dataclasses

import pytest

from graspbench.errors import ConfigError
from graspbench.sim.config import LWA4_ACCELERATION_LIMITS, LWA4_VELOCITY_LIMITS, ExecConfig


def test_defaults_are_valid_and_state_the_thresholds() -> None:
    cfg = ExecConfig()
    assert cfg.held_drift_m == 0.01 and cfg.held_drift_deg == 10.0
    assert cfg.place_error_m == 0.02 and cfg.tilt_deg == 10.0 and cfg.rest_speed == 0.01
    assert cfg.pour_fraction == 0.9 and cfg.n_particles == 20
    assert cfg.cone == "elliptic" and cfg.impratio > 1 and cfg.pad_condim == 4
    assert cfg.velocity_limits == LWA4_VELOCITY_LIMITS
    assert all(
        a == pytest.approx(2 * v, abs=1e-3)
        for a, v in zip(LWA4_ACCELERATION_LIMITS, LWA4_VELOCITY_LIMITS, strict=True)
    )
    assert dataclasses.is_dataclass(cfg)
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.timestep = 0.001  # type: ignore[misc]


def test_lists_from_a_config_file_become_tuples() -> None:
    cfg = ExecConfig(pad_friction=[0.9, 0.005, 0.0001], velocity_limits=[0.4] * 7)  # type: ignore[arg-type]
    assert cfg.pad_friction == (0.9, 0.005, 0.0001)
    assert isinstance(cfg.velocity_limits, tuple)
    hash(cfg)


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"timestep": 0.0}, "exec.timestep"),
        ({"timestep": 0.02}, "exec.timestep"),
        ({"solver": "lbfgs"}, "valid values are: newton, cg, pgs"),
        ({"integrator": "verlet"}, "exec.integrator"),
        ({"cone": "pyramidal"}, "elliptic"),
        ({"iterations": 0}, "exec.iterations"),
        ({"n_particles": -1}, "exec.n_particles"),
        ({"pad_condim": 2}, "exec.pad_condim"),
        ({"pad_friction": (1.0, 0.005)}, "exec.pad_friction"),
        ({"pad_solref": (0.002, 1.0)}, "twice the time step"),
        ({"pad_solimp": (1.5, 0.99, 0.001)}, "exec.pad_solimp"),
        ({"velocity_limits": (0.4,) * 6}, "exec.velocity_limits"),
        ({"acceleration_limits": (1.0,) * 6 + (-1.0,)}, "exec.acceleration_limits"),
        ({"pour_fraction": 1.5}, "exec.pour_fraction"),
        ({"held_drift_m": float("nan")}, "exec.held_drift_m"),
        ({"drop_distance_m": 0.005}, "exec.drop_distance_m"),
        ({"time_step_traj": 0.001}, "exec.time_step_traj"),
        ({"contact_force_n": -1.0}, "exec.contact_force_n"),
        ({"servo_ki": -1.0}, "exec.servo_ki"),
    ],
)
def test_bad_values_are_refused_with_one_line(change: dict[str, object], fragment: str) -> None:
    with pytest.raises(ConfigError) as exc:
        ExecConfig(**change)  # type: ignore[arg-type]
    msg = str(exc.value)
    assert fragment in msg
    assert "\n" not in msg
