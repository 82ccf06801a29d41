"""The executed verdict's checks: each a named pure function of measured values and the thresholds.

They take numbers measured during or after a simulated execution and an
:class:`~graspbench.sim.config.ExecConfig`, and return the failure reason they detect or ``""``.
Keeping them free of MuJoCo makes the criteria readable and testable on their own.

Failure reasons (the record vocabulary's ``exec_*`` values):

- ``exec_knocked``: the hand moved the object before closing, or still touches it after release.
- ``exec_collision``: arm or hand pushed the table, torso, fixture or receiver above the threshold.
- ``exec_drop``: the object left the hand while held.
- ``exec_slip``: the object's pose in the hand drifted beyond the held thresholds.
- ``exec_place_offset``: the released object rests too far from its goal position.
- ``exec_tipped``: the released object rests tilted beyond the threshold.
- ``exec_spill``: too few content particles ended in the receiver.
- ``exec_timeout``: a phase did not finish in its time (arm not converged, fingers not stalled,
  object not at rest, simulated-time budget exhausted).
"""

from __future__ import annotations

from graspbench.sim.config import ExecConfig
from graspbench.vocabulary import EXEC_FAILURE_REASONS, failure_reason

EXEC_FAILURES: tuple[str, ...] = EXEC_FAILURE_REASONS
"""Failure reasons of an execution (``""`` on success): the record vocabulary's ``exec_*`` reasons."""

_SLIP, _DROP, _KNOCKED, _COLLISION, _OFFSET, _TIPPED, _SPILL, _TIMEOUT = (
    failure_reason(n)
    for n in (
        "exec_slip", "exec_drop", "exec_knocked", "exec_collision", "exec_place_offset", "exec_tipped",
        "exec_spill", "exec_timeout",
    )
)  # fmt: skip


def knocked(displacement_m: float, rotation_deg: float, cfg: ExecConfig) -> str:
    """``exec_knocked`` if the hand moved the object before closing beyond ``knock_m`` / ``knock_deg``."""
    return _KNOCKED if displacement_m > cfg.knock_m or rotation_deg > cfg.knock_deg else ""


def touching_after_release(touching: bool) -> str:
    """``exec_knocked`` if the hand still touches the object at the end of a pick-and-place."""
    return _KNOCKED if touching else ""


def harmful_contact(force_n: float, cfg: ExecConfig) -> str:
    """``exec_collision`` if arm or hand pressed on the environment above ``contact_force_n``."""
    return _COLLISION if force_n > cfg.contact_force_n else ""


def dropped(drift_m: float, cfg: ExecConfig) -> str:
    """``exec_drop`` if the held object moved more than ``drop_distance_m`` from its place in the hand."""
    return _DROP if drift_m > cfg.drop_distance_m else ""


def slipped(drift_m: float, drift_deg: float, cfg: ExecConfig) -> str:
    """``exec_slip`` if the held object's pose in the hand drifted beyond the held thresholds.

    The thresholds are ``held_drift_m`` [m] and ``held_drift_deg`` [deg].
    """
    return _SLIP if drift_m > cfg.held_drift_m or drift_deg > cfg.held_drift_deg else ""


def placed_offset(error_m: float, cfg: ExecConfig) -> str:
    """``exec_place_offset`` if the released object rests more than ``place_error_m`` from its goal."""
    return _OFFSET if not error_m <= cfg.place_error_m else ""


def tipped(tilt_deg: float, cfg: ExecConfig) -> str:
    """``exec_tipped`` if the released object's axis is tilted more than ``tilt_deg`` from its goal axis."""
    return _TIPPED if not tilt_deg <= cfg.tilt_deg else ""


def at_rest(speed: float, angular_speed: float, cfg: ExecConfig) -> bool:
    """True if the object moves slower than ``rest_speed`` [m/s] and ``rest_angular_speed`` [rad/s]."""
    return speed < cfg.rest_speed and angular_speed < cfg.rest_angular_speed


def spilled(poured_fraction: float, cfg: ExecConfig) -> str:
    """``exec_spill`` if less than ``pour_fraction`` of the particles ended in the receiver."""
    return _SPILL if not poured_fraction >= cfg.pour_fraction else ""


def timed_out(elapsed_s: float, limit_s: float) -> str:
    """``exec_timeout`` if a phase took longer than its limit."""
    return _TIMEOUT if elapsed_s > limit_s else ""
