"""Execution of a planned task in MuJoCo physics: the executed verdict.

Phases, in order (pouring has no release: its plan carries the object home):

``approach`` (reach + approach segments) → ``close`` → ``lift`` → ``transport`` → ``place`` or
``pour`` → ``open`` → ``retreat`` → ``home``. A multi-step task (pour, then put down) runs
``pour`` → ``carry`` → ``place`` and is judged on both: the content poured and the object placed.

The arm tracks each segment's joint path, timed under the joint velocity and acceleration limits
(:mod:`graspbench.sim.timing`), with its position servos and gravity compensation: every control
interval (``time_step_traj``) holds the reference at the interval's middle plus a velocity
feed-forward that cancels the joint damping's lag, and a slow integral term removes the steady
error a payload leaves. After a segment the arm must converge to the segment's end within
``settle_timeout_s``. The hand closes by moving its finger set points
from the preshape towards the closed hand; a finger that touches the object keeps a set point
``squeeze`` beyond its angle at contact (the force-limited servo then presses with up to the
SDH-2 torque), and closing ends when the fingers stall. Throughout, the checks of
:mod:`graspbench.sim.checks` watch the object and the contacts; a final ``settle`` phase waits
for the released object to come to rest (pick-and-place) or the content to settle (pouring)
before the end state is judged.

A pour whose plan turns on from the pouring pose to empty the container (segment ``empty``) runs
that turn in steps of :data:`EMPTY_STEP_DEG` of the object's tilt, each timed from rest to rest
and followed by a wait of up to ``pour_dwell_min_s`` for the content to come to rest; it stops
after the step at whose end the content has left the container (no particle in its cavity), or
at the plan's end. The dwell follows there, and the untilt comes back along the planned path from
there. The tilt at which the content was first found to have left the container is recorded
(``emptied_tilt_deg``), checked at the end of the tilt, after every step of the turn and every
control interval of the waits at the pouring pose and after each step (with ``rest_ends_waits``;
without, at their ends): points of the plan and of simulated time, the same whether or not the
execution is recorded.

The set points of a timed segment, of a hold, of the hand's opening and of the arm's settling are
known before they start: they are stepped as blocks of control intervals
(:mod:`graspbench.sim.rollout`, the integral action updated between intervals as the servos do),
and the checks of every interval run over each chunk of a block at once
(:mod:`graspbench.sim.trace_checks`), finding the values and the interval of a failure the
checks would find interval by interval; a chunk that a failure ends early is stepped again to
that interval, so the state judged is the one at the failure. The closing hand, which reacts to
its contacts, and the wait for the object to come to rest step one interval at a time.

Most checks end the execution when they fail. Some let their phases run on, so that their
quantity is measured over the whole phase and the verdict's margin says how clearly it failed:
a slip lets the held phases run on (a drop that follows is reported as ``exec_drop``); a knock (the
object moved before closing) and a force above the threshold (``exec_collision``) let their phase
finish, and whatever fails after them in that phase is reported as them, its cause (so the
verdict is the one an execution stopped at the first failure would give).

A :class:`~graspbench.sim.model.PhysicsModel` holds one simulation state: use one per worker.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import mujoco
import numpy as np
import numpy.typing as npt

from graspbench import spatial
from graspbench.errors import ConfigError
from graspbench.robot.hand import closed_hand_qpos
from graspbench.sim import checks
from graspbench.sim import trace_checks as tc
from graspbench.sim.config import ExecConfig
from graspbench.sim.model import N_ARM, PhysicsModel, in_container, object_pose, particle_positions, reset
from graspbench.sim.particles import ContentRest, FrozenContent
from graspbench.sim.rollout import Stepper, Trace
from graspbench.sim.timing import time_parameterize
from graspbench.tasks.pour import tilt_below_horizontal

PHASES: tuple[str, ...] = (
    "approach",
    "close",
    "lift",
    "transport",
    "place",
    "pour",
    "carry",
    "open",
    "retreat",
    "home",
)
"""Phases of an execution, in order (a task uses ``place`` or ``pour``; a multi-step task pours,
carries the emptied object on and places it: ``pour`` → ``carry`` → ``place``)."""

PHASE_OF_SEGMENT: dict[str, str] = {
    "reach": "approach",
    "approach": "approach",
    "lift": "lift",
    "transport": "transport",
    "place": "place",
    "tilt": "pour",
    "empty": "pour",
    "untilt": "pour",
    "carry": "carry",
    "retreat": "retreat",
    "return": "home",
}
"""Phase of each planned segment name (pipeline segment names)."""

# Held phases in the air, where the grasp's drift is judged (slip and drop): a pour carries the
# container home in the hand. Not ``place``: there the support takes the object's weight.
JAW_CLOSE_SPEED = 0.05
"""Speed [m/s] at which a parallel jaw's set points close (an assumption: about half the Franka
hand's fastest jaw speed, 0.1 m/s, as the fingers of the three-finger hand close at ``close_speed``)."""

_CARRIED_PHASES = ("lift", "transport", "pour", "carry", "home")
_SETTLE_S = 0.3  # rest of the scene before the arm moves [s]
_CHUNK_TICKS = 25  # control intervals stepped before their checks run (a failure stops within them)
_SETTLE_FIRST_TICKS = 2  # the first chunk of a settling arm (it grows while the arm has not settled)
_TASKS = ("pick_place", "pour", "multi_step")

EMPTY_STEP_DEG = 5.0
"""Step [deg] of the poured object's tilt in which the turn that empties the container is run."""


class SegmentLike(Protocol):
    """What execution needs of a planned segment (``planning.pipeline.Segment`` fits)."""

    @property
    def name(self) -> str:
        """Segment name (see :data:`PHASE_OF_SEGMENT`)."""
        ...

    @property
    def path(self) -> np.ndarray:
        """``(n, 7)`` joint path [rad]."""
        ...

    @property
    def held(self) -> bool:
        """Whether the object is held during the segment."""
        ...


@dataclass(frozen=True)
class PhaseRecord:
    """What happened in one phase.

    Attributes:
        name: Phase name (:data:`PHASES`).
        sim_s: Simulated duration [s].
        tracking_error_rad: Largest joint error of the arm against its timed set point [rad].
        tracking_error_m: Largest distance of ``grasp_site`` from its set-point pose [m].
    """

    name: str
    sim_s: float
    tracking_error_rad: float
    tracking_error_m: float


@dataclass(frozen=True)
class Execution:
    """The executed verdict of one planned task.

    Attributes:
        success: Every phase completed and every check passed.
        failure_reason: ``""`` or one of :data:`~graspbench.sim.checks.EXEC_FAILURES`.
        failed_phase: Phase in which the failure was detected (``""`` on success).
        slip_m: Largest drift of the object's position in the hand while held [m].
        slip_deg: Largest drift of its orientation in the hand while held [deg].
        place_error_m: Distance of the released object from its goal position [m] (NaN: none).
        tilt_deg: Tilt of the released object's axis from its goal axis [deg] (NaN: none).
        poured_fraction: Share of the particles in the receiver at the end (NaN: no particles).
        spilled_fraction: Share of the particles neither in the receiver nor in the container.
        spilled_transport_fraction: Share spilled before the pour (lift, transport).
        spilled_tilting_fraction: Share spilled from the pour on.
        emptied_tilt_deg: Tilt of the poured object's main axis below the horizontal when the
            content was first found to have left it during the pour [deg] (NaN: it never did, or
            no particles).
        grasp_shift_m: Distance of the object in the closed hand from its planned place in the
            hand [m] (how far closing pushed it; NaN if the hand never closed).
        max_lift_m: Largest rise of the object above its start height [m].
        max_contact_force_n: Largest normal force of one contact of arm or hand on the environment [N].
        tracking_error_rad: Largest joint tracking error over the motion phases [rad].
        exec_sim_s: Simulated time [s].
        exec_wall_s: Wall time of the execution [s].
        phases: One record per phase executed.
        max_object_force_n: Largest normal force of the held object on one environment body [N]
            (summed over its contacts with that body; see :func:`~graspbench.sim.checks.harmful_contact`).
        margin: Signed margin of the deciding check to its threshold (fraction; positive: passed
            with room; NaN: a yes/no check failed), see :func:`~graspbench.sim.checks.margin`.
        margin_check: The deciding check (:data:`~graspbench.vocabulary.MARGIN_CHECKS`): the
            failed one, or for a success the one with the smallest margin.
    """

    success: bool
    failure_reason: str
    failed_phase: str
    slip_m: float
    slip_deg: float
    place_error_m: float
    tilt_deg: float
    poured_fraction: float
    spilled_fraction: float
    spilled_transport_fraction: float
    spilled_tilting_fraction: float
    grasp_shift_m: float
    max_lift_m: float
    max_contact_force_n: float
    tracking_error_rad: float
    exec_sim_s: float
    exec_wall_s: float
    phases: tuple[PhaseRecord, ...] = field(default=(), repr=False)
    max_object_force_n: float = 0.0
    margin: float = float("nan")
    margin_check: str = ""
    emptied_tilt_deg: float = float("nan")

    def record(self) -> dict[str, Any]:
        """The record columns of this execution, flat and JSON-ready.

        Every executed record column (:data:`~graspbench.vocabulary.EXEC_COLUMNS`).
        """
        return {
            "exec_success": self.success,
            "exec_failure_reason": self.failure_reason,
            "slip_m": self.slip_m,
            "slip_deg": self.slip_deg,
            "grasp_shift_m": self.grasp_shift_m,
            "place_error_m": self.place_error_m,
            "tilt_deg": self.tilt_deg,
            "poured_fraction": self.poured_fraction,
            "spilled_fraction": self.spilled_fraction,
            "exec_sim_s": self.exec_sim_s,
            "exec_wall_s": self.exec_wall_s,
            "spilled_transport_fraction": self.spilled_transport_fraction,
            "spilled_tilting_fraction": self.spilled_tilting_fraction,
            "exec_failed_phase": self.failed_phase,
            "exec_tracking_error_rad": self.tracking_error_rad,
            "exec_contact_force_n": self.max_contact_force_n,
            "exec_object_force_n": self.max_object_force_n,
            "exec_margin": self.margin,
            "exec_margin_check": self.margin_check,
            "emptied_tilt_deg": self.emptied_tilt_deg,
        }


class _Failed(Exception):
    """A failed check: its reason, and the margin check and measured value that decided it."""

    def __init__(self, reason: str, check: str, value: float) -> None:
        super().__init__(reason)
        self.reason = reason
        self.check = check
        self.value = value


def _hand_object_kin(pm: PhysicsModel) -> np.ndarray:
    """Pose of the object in ``grasp_site`` from the last step's kinematics (as the checks see it)."""
    d, b, sid = pm.data, pm.object_body, pm.grasp_site
    R_h = d.site_xmat[sid].reshape(3, 3)
    return spatial.make_T(R_h.T @ d.xmat[b].reshape(3, 3), R_h.T @ (d.xpos[b] - d.site_xpos[sid]))


def _norm(v: np.ndarray) -> float:
    """Euclidean norm of a short vector (cheaper than ``np.linalg.norm`` on the per-tick path)."""
    return math.sqrt(float(v @ v))


def _axis_angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(float(a @ b), -1.0, 1.0))))


class _Run:
    """State of one execution (the simulation, the checks' running values, the phase records)."""

    def __init__(self, pm: PhysicsModel, cfg: ExecConfig, task: str) -> None:
        self.pm = pm
        self.cfg = cfg
        self.task = task
        m = pm.model
        self.m, self.d = m, pm.data
        self.dt = float(m.opt.timestep)
        self.kp = m.actuator_gainprm[:N_ARM, 0].copy()
        # Velocity feed-forward against the joint damping and the servos' own damping (an affine
        # actuator's velocity bias; 0 for a position servo without kv).
        self.ff = (m.dof_damping[:N_ARM] - m.actuator_biasprm[:N_ARM, 2]) / self.kp
        self.is_object = np.zeros(m.ngeom, dtype=bool)
        self.is_object[pm.object_geoms] = True
        self.finger_of = np.full(m.ngeom, -1, dtype=int)
        for k, gs in enumerate(pm.finger_geoms):
            self.finger_of[gs] = k
        self.is_hand = np.zeros(m.ngeom, dtype=bool)
        self.is_hand[pm.hand_geoms] = True
        self.hand_target = np.zeros(pm.hand_qpos.size)
        self.phases: list[PhaseRecord] = []
        self.phase = ""
        self.phase_t0 = 0.0
        self.track_rad = 0.0
        self.track_m = 0.0
        self.max_force = 0.0
        self.max_object_force = 0.0
        self.lifted_off = False  # the held object has left its support since the hand closed
        self.max_lift = 0.0
        self.knock_m = 0.0  # largest motion of the object before closing [m], [deg]
        self.knock_deg = 0.0
        self.deferred_reason = ""  # the first failure that lets its phase run on, and its check
        self.deferred_check = ""
        self.margins: dict[str, float] = {}  # margin of each check evaluated (the smallest so far)
        self.T_start: np.ndarray | None = None
        self.T_hand_object: np.ndarray | None = None
        self.slip_m = 0.0
        self.slip_deg = 0.0
        self.slip_reason = ""
        self.grasp_shift = float("nan")
        self._pouring = False
        self.out_before_pour: np.ndarray | None = None  # particles outside the container as the pour began
        self.kin = mujoco.MjData(m)  # kinematics of the set points (Cartesian tracking error)
        self.stepper = Stepper(pm, cfg)
        self.q_cmd = self.q_ref = pm.data.qpos[:N_ARM].copy()
        self.qd_cmd = np.zeros(N_ARM)
        self.recorder: Callable[[mujoco.MjData], None] | None = None
        self.content = FrozenContent(pm, cfg)  # the poured content, frozen while carried upright
        self.watch_empty = False  # in the waits of the pour: note the tilt at which the content has left
        self.emptied_tilt = float("nan")
        # The held object's weight with its content [N]: what a guarded put-down's support carries.
        self.weight = float(m.body_subtreemass[pm.object_body] * np.linalg.norm(m.opt.gravity))
        self.guard_n: float | None = None  # a guarded put-down's stopping force [N] (None: not guarded)
        self.touched = False  # the guarded put-down felt the support: the segment ends there

    # ------------------------------------------------------------------ phases and stepping
    def begin(self, name: str) -> None:
        """End the current phase and begin the next; a failure found in the phase is raised first."""
        if (found := self.deferred()) is not None:
            raise found
        self.end()
        self.phase = name
        self.phase_t0 = float(self.d.time)
        self.track_rad = 0.0
        self.track_m = 0.0

    def end(self) -> None:
        if self.phase:
            self.phases.append(
                PhaseRecord(self.phase, float(self.d.time) - self.phase_t0, self.track_rad, self.track_m)
            )
            self.phase = ""

    def set_arm(self, q: np.ndarray, qd: np.ndarray, q_ref: np.ndarray | None = None) -> None:
        """Command the arm: set point ``q`` [rad], feed-forward velocity ``qd`` [rad/s].

        ``q_ref`` is where the arm should be at the end of the coming interval (default ``q``):
        the servos' integral action works on the error against it.
        """
        self.q_cmd, self.qd_cmd = q, qd
        self.q_ref = q if q_ref is None else q_ref

    def set_hand(self, q_hand: np.ndarray) -> None:
        self.hand_target = np.asarray(q_hand, dtype=float).copy()
        self.d.ctrl[list(self.pm.hand_ctrl)] = self.pm.hand_ctrl_of(self.hand_target)

    def advance(self, seconds: float) -> None:
        """Step one control interval of ``seconds`` [s] (whole steps) holding the set points, then check."""
        n = max(1, round(seconds / self.dt))
        self.step_block((self.q_cmd + self.ff * self.qd_cmd)[None], self.q_ref[None], np.array([n]))

    def hold(self, seconds: float) -> None:
        """Hold the current set points for ``seconds`` [s] in control intervals, checking each."""
        n = max(1, round(seconds / self.cfg.time_step_traj))
        per = max(1, round(self.cfg.time_step_traj / self.dt))
        arm = np.broadcast_to(self.q_cmd + self.ff * self.qd_cmd, (n, N_ARM))
        self.step_block(arm, np.broadcast_to(self.q_ref, (n, N_ARM)), np.full(n, per))

    def step_block(
        self,
        arm: np.ndarray,
        q_ref: np.ndarray,
        steps: np.ndarray,
        hand: np.ndarray | None = None,
        track: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Step control intervals with known set points, in chunks checked as each one ends.

        Args:
            arm: ``(k, 7)`` arm set points with their feed-forward [rad].
            q_ref: ``(k, 7)`` where the arm should be at the end of each interval [rad] (the
                integral action's reference).
            steps: ``(k,)`` time steps of each interval.
            hand: ``(k, 6)`` finger set points [rad] (``None``: as they are).
            track: ``(q, p)``: the set points ``(k, 7)`` [rad] and ``grasp_site`` positions
                ``(k, 3)`` [m] the phase's tracking errors are measured against.
        """
        total, pos = int(steps.size), 0
        # Frozen content is watched after every interval: leaving the upright cone thaws it there.
        chunk = 1 if self.recorder is not None or self.content.frozen else _CHUNK_TICKS
        while pos < total and not self.touched:
            end = min(total, pos + chunk)
            part = slice(pos, end)
            self._chunk(
                arm[part],
                q_ref[part],
                steps[part],
                None if hand is None else hand[part],
                None if track is None else (track[0][part], track[1][part]),
            )
            pos = end

    def _chunk(
        self,
        arm: np.ndarray,
        q_ref: np.ndarray,
        steps: np.ndarray,
        hand: np.ndarray | None = None,
        track: tuple[np.ndarray, np.ndarray] | None = None,
        settle: tuple[np.ndarray, float] | None = None,
    ) -> bool:
        """Step one chunk, check it, and end it where a failure (or the arm settling) stops it.

        The state is that of the tick where the chunk ended (a chunk that ends early is stepped
        again from its start up to that tick). Returns whether the arm settled (``settle``: the
        segment's end and the time the settling began [s]).
        """
        n = int(steps.size)
        held = self.T_hand_object is not None and self.phase != "open"
        if n > 1:
            self.stepper.save()
        tr = self.stepper.run(arm, q_ref, steps, hand, held)
        assert tr is not None
        if self.recorder is not None:
            self.recorder(self.d)
        kept, failure, settled = self.judge(tr, track, settle)
        if kept < n - 1:
            self.stepper.restore()
            k = kept + 1
            self.stepper.run(arm[:k], q_ref[:k], steps[:k], None if hand is None else hand[:k], held, False)
        if hand is not None:
            self.hand_target = np.array(hand[kept], dtype=float)
        if self.content.frozen:  # out of the upright cone: the content is simulated again
            self.content.watch(self.d.xmat[self.pm.object_body].reshape(3, 3))
        if failure is not None:
            raise failure
        return settled

    def note_emptied(self) -> bool:
        """Whether the content has left the container; the first time, keep the object's tilt then."""
        if not math.isnan(self.emptied_tilt):
            return True
        if not self.pm.n_particles or bool(np.any(in_container(self.pm))):
            return False
        R = self.d.xmat[self.pm.object_body].reshape(3, 3)
        self.emptied_tilt = float(np.degrees(tilt_below_horizontal(R)))
        return True

    # ------------------------------------------------------------------ the checks of every tick
    def judge(
        self,
        tr: Trace,
        track: tuple[np.ndarray, np.ndarray] | None = None,
        settle: tuple[np.ndarray, float] | None = None,
    ) -> tuple[int, _Failed | None, bool]:
        """Run the checks of every tick of a chunk (see :mod:`graspbench.sim.trace_checks`).

        The checks' running values are updated as far as the tick-by-tick checks would have got:
        up to the tick where the simulated-time budget ran out (its checks do not run), the
        object dropped (its slip is not counted) or the arm settled or timed out settling.

        Returns:
            ``(kept, failure, settled)``: the tick whose state ends the chunk, the failure that
            stops the execution there (``None``: none), whether the arm settled there.
        """
        cfg, n = self.cfg, len(tr)
        budget = tc.sim_budget(tr, cfg)
        drifting = self.T_hand_object is not None and self.phase in _CARRIED_PHASES
        drop = n
        if drifting:
            assert self.T_hand_object is not None
            drift_m, drift_deg, drop = tc.held_drift(tr, self.T_hand_object, cfg)
        ending, err = n, np.zeros(0)
        if settle is not None:
            q_end, t0 = settle
            err = tc.joint_error(tr, q_end)
            ending = tc.first((err <= cfg.settle_tol) | ((tr.t - t0) > cfg.settle_timeout_s))
        failure: _Failed | None = None
        settled = False
        if budget < n and budget <= min(drop, ending):
            kept = checked = budget
            t = float(tr.t[budget])
            failure = _Failed(checks.timed_out(t, cfg.max_sim_s), "sim_budget", t)
        elif drop < n and drop <= ending:
            kept, checked = drop, drop + 1
            dp = float(drift_m[drop])
            failure = _Failed(checks.dropped(dp, cfg), "drop", dp)
        elif ending < n:
            kept = ending
            checked = ending + 1
            settled = bool(err[ending] <= cfg.settle_tol)
            if not settled:
                reason = checks.timed_out(float(tr.t[ending]) - settle[1], cfg.settle_timeout_s)  # type: ignore[index]
                failure = _Failed(reason, "arm_settle", float(err[ending]))
        else:
            kept, checked = n - 1, n
        if self.guard_n is not None and failure is None and self.T_hand_object is not None:
            # A guarded put-down ends at the tick the held object presses on its support enough.
            touch = tc.first(tr.pressed & (np.nan_to_num(tr.object_force) > self.guard_n))
            if touch < checked:
                kept, checked, self.touched = touch, touch + 1, True
        found: list[tuple[int, int, str, str]] = []  # (tick, order in a tick, reason, check)
        if checked and tr.n_robot_contacts:
            largest, over = tc.robot_force(tr, self.max_force, cfg)
            self.max_force = float(largest[checked - 1])
            if over < checked:
                found.append((over, 0, checks.harmful_contact(self.max_force, cfg), "contact_force"))
        held = self.T_hand_object is not None and self.phase != "open"
        if checked and held:
            judged, lifted, over = tc.object_force(tr, self.max_object_force, self.lifted_off, cfg)
            self.max_object_force = float(judged[checked - 1])
            self.lifted_off = bool(lifted[checked - 1])
            if over < checked:
                found.append((over, 1, checks.harmful_contact(self.max_object_force, cfg), "object_force"))
        if checked and self.T_start is not None:
            self.max_lift = max(self.max_lift, float(tc.lift(tr, float(self.T_start[2, 3]))[:checked].max()))
        if checked and self.T_hand_object is None:
            if self.T_start is not None and self.phase == "approach" and tr.awake[:checked].any():
                dp_k, da_k, knocked = tc.knock(tr, self.T_start, cfg)
                self.knock_m = max(self.knock_m, float(np.nanmax(dp_k[:checked])))
                self.knock_deg = max(self.knock_deg, float(np.nanmax(da_k[:checked])))
                if knocked < checked:
                    reason = checks.knocked(float(dp_k[knocked]), float(da_k[knocked]), cfg)
                    found.append((knocked, 2, reason, "knock_m"))
        elif drifting and (slipping := min(checked, drop)):
            self.slip_m = max(self.slip_m, float(drift_m[:slipping].max()))
            self.slip_deg = max(self.slip_deg, float(drift_deg[:slipping].max()))
            self.slip_reason = self.slip_reason or checks.slipped(self.slip_m, self.slip_deg, cfg)
        if found:
            _, _, reason, check = min(found)
            self.defer(reason, check)
        if track is not None and (tracked := kept if failure is not None else checked):
            q_set, p_set = track
            self.track_rad = max(self.track_rad, float(tc.joint_error(tr, q_set)[:tracked].max()))
            self.track_m = max(self.track_m, float(tc.site_error(tr, p_set)[:tracked].max()))
        return kept, failure, settled

    def contacts(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.d.ncon
        geom = self.d.contact.geom[:n] if n else np.zeros((0, 2), dtype=int)
        return geom[:, 0], geom[:, 1]

    def defer(self, reason: str, check: str) -> None:
        """Note a failure that lets its phase run on (the first one found is kept)."""
        if not self.deferred_reason:
            self.deferred_reason, self.deferred_check = reason, check

    def deferred(self) -> _Failed | None:
        """The failure noted by :meth:`defer`, with its quantity measured up to now (``None``: none)."""
        if not self.deferred_reason:
            return None
        if self.deferred_check == "knock_m":  # decided by the worse of the motion and the turn
            knock = {"knock_m": self.knock_m, "knock_deg": self.knock_deg}
            return _worst(self.deferred_reason, knock, self.cfg)
        force = self.max_force if self.deferred_check == "contact_force" else self.max_object_force
        return _Failed(self.deferred_reason, self.deferred_check, force)

    def raise_found(self) -> None:
        """Raise a failure found earlier whose phases are over: a deferred one, else a slip.

        A slip is decided by the worse of its drift's position and angle.
        """
        if (found := self.deferred()) is not None:
            raise found
        if self.slip_reason:
            raise _worst(self.slip_reason, {"slip_m": self.slip_m, "slip_deg": self.slip_deg}, self.cfg)

    def evaluated(self, check: str, value: float) -> None:
        """Keep the margin of a check that passed (the smallest over the execution)."""
        m = checks.margin(check, value, self.cfg)
        self.margins[check] = min(m, self.margins.get(check, m))

    @property
    def pouring(self) -> bool:
        """Whether the pour has begun (the spill from then on counts as spilled while tilting)."""
        return self._pouring

    @pouring.setter
    def pouring(self, value: bool) -> None:
        if value and not self._pouring:
            self.out_before_pour = ~in_container(self.pm)
        self._pouring = value

    def touching(self, mask: np.ndarray) -> bool:
        """True if a geom of ``mask`` touches the object."""
        g1, g2 = self.contacts()
        return bool(np.any((mask[g1] & self.is_object[g2]) | (self.is_object[g1] & mask[g2])))

    def fingers_touching(self) -> np.ndarray:
        """(n_fingers,) which fingers (or jaws) touch the object."""
        g1, g2 = self.contacts()
        out = np.zeros(len(self.pm.finger_geoms), dtype=bool)
        f = np.concatenate([self.finger_of[g1][self.is_object[g2]], self.finger_of[g2][self.is_object[g1]]])
        out[f[f >= 0]] = True
        return out

    # ------------------------------------------------------------------ the motions
    def site_frames(self, Q: np.ndarray, rotations: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """World positions ``(m, 3)`` [m] of ``grasp_site`` at arm configurations ``Q`` (m, 7), and
        with ``rotations`` its rotations ``(m, 3, 3)`` (else ``None``), by MuJoCo's kinematics."""
        kin, sid = self.kin, self.pm.grasp_site
        p = np.empty((Q.shape[0], 3))
        R = np.empty((Q.shape[0], 3, 3)) if rotations else None
        for i, q in enumerate(Q):
            kin.qpos[:N_ARM] = q
            mujoco.mj_kinematics(self.m, kin)
            p[i] = kin.site_xpos[sid]
            if R is not None:
                R[i] = kin.site_xmat[sid].reshape(3, 3)
        return p, R

    def site_positions(self, Q: np.ndarray) -> np.ndarray:
        """``(m, 3)`` world positions of ``grasp_site`` at arm configurations ``Q`` (m, 7) [m]."""
        return self.site_frames(Q)[0]

    def follow(self, path: np.ndarray, smooth: bool = False, guard_n: float | None = None) -> None:
        """Track one planned segment, then wait for the arm to settle at its end.

        ``smooth``: timed as one pass through its samples, stopping at its ends only (else the
        arm stops at its corners, see :func:`~graspbench.sim.timing.time_parameterize`).
        ``guard_n``: a guarded put-down: the segment ends at the first control interval in which
        the held object presses on the environment with more than this force [N]; the arm then
        holds the configuration it has reached and settles there.
        """
        cfg = self.cfg
        corner = None if smooth else 3.0
        tp = time_parameterize(
            path, cfg.velocity_limits, cfg.acceleration_limits, cfg.time_step_traj, corner_deg=corner
        )
        p_ref = self.site_positions(tp.q)
        # Each control interval holds the reference at its middle: the best constant stand-in for
        # the moving reference (the servos with velocity feed-forward follow their set point with
        # almost no lag, so a set point at the interval's end would run the arm ahead).
        q_cmd = 0.5 * (tp.q[1:] + tp.q[:-1])
        qd_cmd = 0.5 * (tp.qd[1:] + tp.qd[:-1])
        steps = np.array(
            [max(1, round(float(b - a) / self.dt)) for a, b in zip(tp.t[:-1], tp.t[1:], strict=True)]
        )
        self.guard_n, self.touched = guard_n, False
        try:
            self.step_block(q_cmd + self.ff * qd_cmd, tp.q[1:], steps, track=(tp.q[1:], p_ref[1:]))
        finally:
            self.guard_n = None
        q_end = self.d.qpos[:N_ARM].copy() if self.touched else tp.q[-1]
        self.touched = False
        self.set_arm(q_end, np.zeros(N_ARM))
        self.settle(q_end)

    def empty(self, path: np.ndarray, smooth: bool) -> int:
        """Run the turn that empties the container in steps until the content has left it.

        The path is cut at every :data:`EMPTY_STEP_DEG` of the held object's tilt (from the
        kinematics of its rows and the grasp found after closing); each step is followed as a
        segment (:meth:`follow`), then the content is given up to ``pour_dwell_min_s`` to come
        to rest (:meth:`wait_content`).

        A container found empty already (at the end of the tilt) does not turn at all.

        Returns:
            The row of ``path`` where the turn stopped.
        """
        assert self.T_hand_object is not None
        if self.note_emptied():
            return 0
        _, R_world_hand = self.site_frames(path, rotations=True)
        assert R_world_hand is not None
        tilt = tilt_below_horizontal(R_world_hand @ self.T_hand_object[:3, :3])
        level = np.floor(np.degrees(tilt - tilt[0]) / EMPTY_STEP_DEG + 1e-9).astype(int)
        ends = [*np.nonzero(np.diff(level) > 0)[0] + 1, path.shape[0] - 1]
        start = 0
        for end in ends:
            if end <= start:
                continue
            self.follow(path[start : end + 1], smooth=smooth)
            self.wait_content(0.0, self.cfg.pour_dwell_min_s, hold=True)
            start = end
            if self.note_emptied():
                break
        return start

    def settle(self, q_end: np.ndarray) -> None:
        """Hold ``q_end`` until the arm is within ``settle_tol`` of it (``settle_timeout_s`` at most).

        Stepped in chunks that grow from :data:`_SETTLE_FIRST_TICKS` intervals: most segments
        end settled within a few intervals.
        """
        cfg = self.cfg
        t0 = float(self.d.time)
        if float(np.max(np.abs(self.d.qpos[:N_ARM] - q_end))) <= cfg.settle_tol:
            return
        per = max(1, round(cfg.time_step_traj / self.dt))
        arm = self.q_cmd + self.ff * self.qd_cmd
        size = 1 if self.recorder is not None else _SETTLE_FIRST_TICKS
        while True:
            shape = (size, N_ARM)
            ref = np.broadcast_to(self.q_ref, shape)
            if self._chunk(np.broadcast_to(arm, shape), ref, np.full(size, per), settle=(q_end, t0)):
                return
            if self.recorder is None:
                size = min(2 * size, _CHUNK_TICKS)

    def close(self, preshape: np.ndarray) -> None:
        """Close the fingers until they stall on the object (see the module docstring)."""
        cfg, d, pm = self.cfg, self.d, self.pm
        q_closed = closed_hand_qpos() if pm.closed_hand is None else pm.closed_hand
        direction = np.sign(q_closed - preshape)
        first = [js[0] for js in pm.finger_joints]  # each finger's proximal joint (a jaw's slide)
        span = float(np.max(np.abs(q_closed - preshape)[first]))
        speed = cfg.close_speed if pm.closed_hand is None else JAW_CLOSE_SPEED
        lam_rate = speed / max(span, 1e-6)
        lam = 0.0
        frozen = np.zeros(len(pm.finger_joints), dtype=bool)
        target = preshape.copy()
        t0 = float(d.time)
        still = 0.0
        speeds: list[float] = []  # finger speeds over the stall window [rad/s]
        window = max(1, round(0.1 / cfg.time_step_traj))
        while True:
            touching = self.fingers_touching()
            for k in np.nonzero(touching & ~frozen)[0]:
                j = list(pm.finger_joints[k])
                target[j] = d.qpos[pm.hand_qpos[j]] + cfg.squeeze * direction[j]
                frozen[k] = True
            lam = min(1.0, lam + lam_rate * cfg.time_step_traj)
            ramp = preshape + lam * (q_closed - preshape)
            for k in np.nonzero(~frozen)[0]:
                j = list(pm.finger_joints[k])
                target[j] = ramp[j]
            self.set_hand(target)
            self.advance(cfg.time_step_traj)
            speed = float(np.max(np.abs(d.qvel[pm.hand_dof])))
            speeds = [*speeds[1 - window :], speed] if window > 1 else [speed]
            done_moving = bool(np.all(frozen)) or lam >= 1.0
            still = still + cfg.time_step_traj if (done_moving and speed < cfg.stall_speed) else 0.0
            if still >= 0.1:
                return
            if reason := checks.timed_out(float(d.time) - t0, cfg.close_timeout_s):
                raise _Failed(reason, "finger_stall", max(speeds))

    def open(self, preshape: np.ndarray) -> None:
        """Move the finger set points back to the preshape over ``open_s``."""
        cfg = self.cfg
        start = self.hand_target.copy()
        n = max(1, round(cfg.open_s / cfg.time_step_traj))
        hand = start + (preshape - start) * np.arange(1, n + 1)[:, None] / n
        per = max(1, round(cfg.time_step_traj / self.dt))
        arm = np.broadcast_to(self.q_cmd + self.ff * self.qd_cmd, (n, N_ARM))
        self.step_block(arm, np.broadcast_to(self.q_ref, (n, N_ARM)), np.full(n, per), hand=hand)

    def wait(self, seconds: float) -> None:
        self.hold(seconds)

    def wait_content(self, min_s: float, max_s: float, hold: bool) -> None:
        """Wait ``max_s`` [s], or with ``rest_ends_waits`` until the content is at rest after ``min_s``.

        ``hold``: the held object must be still in the hand too (the dwell at the pouring pose,
        where the grasp's drift is judged). See :class:`~graspbench.sim.particles.ContentRest`.
        """
        cfg = self.cfg
        if not cfg.rest_ends_waits:
            self.wait(max_s)
            return
        pm, d = self.pm, self.d
        n_max = max(1, round(max_s / cfg.time_step_traj))
        n_min = min(n_max, round(min_s / cfg.time_step_traj))
        rest = ContentRest(cfg)
        rest.add(float(d.time), particle_positions(pm), _hand_object_kin(pm) if hold else None)
        for k in range(1, n_max + 1):
            self.advance(cfg.time_step_traj)
            if self.watch_empty:
                self.note_emptied()
            still = rest.add(float(d.time), particle_positions(pm), _hand_object_kin(pm) if hold else None)
            if still and k >= n_min:
                return

    def wait_rest(self) -> None:
        """Wait until the object is at rest (``rest_timeout_s`` at most).

        At rest: its change of pose over the last ``rest_window_s``, divided by the window, is
        below ``rest_speed`` and ``rest_angular_speed`` (a mean over the window, which the
        solver's contact chatter at a standstill does not reach).
        """
        cfg, pm = self.cfg, self.pm
        t0 = float(self.d.time)
        history: list[tuple[float, np.ndarray]] = [(t0, object_pose(pm))]
        speed = angular = float("nan")
        while True:
            if reason := checks.timed_out(float(self.d.time) - t0, cfg.rest_timeout_s):
                raise _worst(reason, {"rest_speed": speed, "rest_angular_speed": angular}, cfg)
            self.advance(cfg.time_step_traj)
            t, T = float(self.d.time), object_pose(pm)
            history.append((t, T))
            while len(history) > 1 and t - history[1][0] >= cfg.rest_window_s - 1e-9:
                history.pop(0)
            t_a, T_a = history[0]
            if t - t_a < cfg.rest_window_s - 1e-9:
                continue
            speed = _norm(T[:3, 3] - T_a[:3, 3]) / (t - t_a)
            angular = spatial.rotation_angle(T_a[:3, :3], T[:3, :3]) / (t - t_a)
            if checks.at_rest(speed, angular, cfg):
                return


def _worst(reason: str, values: Mapping[str, float], cfg: ExecConfig) -> _Failed:
    """A failure decided by whichever of ``values`` (check -> measured quantity) has the smaller margin."""
    margins = {c: checks.margin(c, v, cfg) for c, v in values.items()}
    check = checks.deciding_margin(margins)[0] or next(iter(values))
    return _Failed(reason, check, values[check])


def execute(
    pm: PhysicsModel,
    segments: Sequence[SegmentLike],
    task: str,
    T_world_start: npt.ArrayLike,
    T_world_goal: npt.ArrayLike | None,
    T_object_hand: npt.ArrayLike,
    preshape: npt.ArrayLike,
    cfg: ExecConfig | None = None,
    *,
    T_world_fixture: npt.ArrayLike | None = None,
    T_world_receiver: npt.ArrayLike | None = None,
    T_world_put_downs: Sequence[npt.ArrayLike] = (),
    dwell_s: Mapping[str, float] | None = None,
    recorder: Callable[[mujoco.MjData], None] | None = None,
) -> Execution:
    """Execute a planned task in physics and judge it by the object's physical end state.

    Args:
        pm: The physics model of the task's world (:func:`~graspbench.sim.model.build_physics_model`).
        segments: The planned segments in order (``Outcome.segments``); the first starts at home.
        task: ``pick_place``, ``pour`` or ``multi_step``.
        T_world_start: Object pose at the start [m].
        T_world_goal: Object pose where it is put down (pick-and-place, the last step of a
            multi-step task) or the pouring pose; may be ``None``
            for pouring.
        T_object_hand: The planned grasp (pose of ``grasp_site`` in the object frame). The held
            pose that slip is measured against is the one found after closing; the planned one
            gives ``grasp_shift_m``.
        preshape: Finger preshape (the three-finger hand's 6 [rad], a parallel jaw's 2 [m]).
        cfg: Thresholds and timing (default: the settings the model was built with). Solver and
            contact settings are those compiled into ``pm``.
        T_world_fixture: Fixture pose, if the world has one.
        T_world_receiver: Receiver pose (pouring).
        T_world_put_downs: Object poses where the plan releases the object, in order (a
            multi-step task that puts it down and grasps it again): before each regrasp the object
            must come to rest there, upright and within the place thresholds (else
            ``exec_tipped`` / ``exec_place_offset`` in phase ``settle``). The last release is
            judged against ``T_world_goal``.
        dwell_s: Extra time [s] the arm holds still at the end of the named segments (e.g.
            ``{"lift": 2.0}`` holds the lifted object for 2 s); pouring always dwells
            ``cfg.pour_dwell_s`` at the pouring pose.
        recorder: Called with the simulation state after the reset and after every control
            interval (at most ``cfg.time_step_traj``), e.g. to keep ``(data.time, data.qpos)`` for
            a replay; it must not change the state. ``None`` (default): nothing is recorded.

    Returns:
        The :class:`Execution` verdict. Execution stops at the first failure (a slip lets the
        held phases run on, so that a drop that follows is reported as ``exec_drop``; a knock
        lets the approach finish, see the module docstring).

    Raises:
        ConfigError: for an unknown task, no segments, or a pick-and-place without a goal.
    """
    wall0 = time.perf_counter()
    cfg = cfg or pm.cfg
    if task not in _TASKS:
        raise ConfigError(f"task must be one of {', '.join(_TASKS)}, got {task!r}")
    if not segments:
        raise ConfigError("nothing to execute: the plan has no segments")
    placing = task == "pick_place" or (not segments[-1].held and any(s.held for s in segments))
    if placing and T_world_goal is None:
        raise ConfigError(f"a {task} execution that puts the object down needs the pose it goes to")
    pre = np.asarray(preshape, dtype=float).reshape(pm.hand_qpos.size)
    T_s = spatial.validate_T(T_world_start, "T_world_start")
    T_ho_planned = spatial.inv_T(spatial.validate_T(T_object_hand, "T_object_hand"))
    run = _Run(pm, cfg, task)
    pm.model.opt.noslip_iterations = 0  # on only while the object is carried (below)
    reset(pm, np.asarray(segments[0].path[0], dtype=float), pre, T_s, T_world_fixture, T_world_receiver)
    run.set_arm(np.asarray(segments[0].path[0], dtype=float), np.zeros(N_ARM))
    run.set_hand(pre)
    run.recorder = run.content.recorder(recorder)
    if recorder is not None:
        recorder(pm.data)
    failure: _Failed | None = None
    held = False
    names = [s.name for s in segments]
    dwell_after = "empty" if "empty" in names else "tilt" if "tilt" in names else "transport"
    pours = task == "pour" or "tilt" in names
    releases = 0
    skip_untilt = 0  # rows of the untilt beyond where the turn that empties the container stopped
    try:
        run.begin("approach")
        run.wait(_SETTLE_S)
        run.T_start = object_pose(pm)
        for seg in segments:
            if not held and not seg.held and releases and seg.name == "approach" and run.phase != "approach":
                # A regrasp: the put-down before it is judged where the object came to rest.
                run.begin("settle")
                run.wait_rest()
                _place_checks(run, T_world_put_downs[releases - 1], raising=True)
                run.T_start = object_pose(pm)
            if seg.held and not held:
                run.begin("close")
                run.close(pre)
                run.T_hand_object = _hand_object_kin(pm)
                run.lifted_off = False
                run.grasp_shift = float(np.linalg.norm(run.T_hand_object[:3, 3] - T_ho_planned[:3, 3]))
                held = True
            elif held and not seg.held:
                if run.slip_reason:
                    run.raise_found()
                run.begin("open")
                run.open(pre)
                run.T_hand_object = None
                held = False
                releases += 1
            phase = PHASE_OF_SEGMENT.get(seg.name, seg.name)
            if run.slip_reason and phase not in _CARRIED_PHASES:
                run.raise_found()  # the held phases are over: the grasp slipped
            if phase != run.phase:
                run.begin(phase)
            if pours and held and phase in ("lift", "transport") and not run.pouring:
                run.content.freeze()  # carried upright to the pour: the content rides frozen
            else:
                run.content.thaw()
            # No-slip iterations while the object is carried in the air only: pressed onto the
            # table (place) an unslipping grasp stores the arm's push and flings the object when
            # the hand opens.
            pm.model.opt.noslip_iterations = cfg.noslip_iterations if held and phase in _CARRIED_PHASES else 0
            if phase == "pour":
                run.pouring = True
                run.watch_empty = seg.name != "untilt"
            path = np.asarray(seg.path, dtype=float)
            smooth = cfg.smooth_pour and seg.name in ("tilt", "empty", "untilt")
            if seg.name == "empty":
                skip_untilt = path.shape[0] - 1 - run.empty(path, smooth)
            elif seg.name == "untilt":
                run.follow(path[skip_untilt:], smooth=smooth)
            else:
                guard = run.weight if cfg.place_stop and held and phase == "place" else None
                run.follow(path, smooth=smooth, guard_n=guard)
            if phase == "pour" and seg.name != "untilt":
                run.note_emptied()
            if dwell_s and dwell_s.get(seg.name, 0.0) > 0:
                run.wait(float(dwell_s[seg.name]))
            if pours and seg.name == dwell_after:
                if run.phase != "pour":
                    run.begin("pour")
                run.content.thaw()
                run.pouring = True
                run.watch_empty = True
                run.wait_content(cfg.pour_dwell_min_s, cfg.pour_dwell_s, hold=True)
                run.note_emptied()
                run.watch_empty = False
        run.raise_found()
        run.begin("settle")
        if placing:
            run.wait_rest()
        else:
            run.wait_content(cfg.particle_settle_min_s, cfg.particle_settle_s, hold=False)
    except _Failed as f:
        # A failure found earlier in the phase (a knock, a force) caused what failed after it.
        found = run.deferred()
        failure = found if found is not None else f
    finally:
        run.content.thaw()  # the content where the container holds it, and the model as built
    failed_phase = run.phase if failure is not None else ""
    pm.model.opt.noslip_iterations = cfg.noslip_iterations
    run.end()
    wall_s = time.perf_counter() - wall0
    return _verdict(run, placing, pours, T_world_goal, T_world_receiver, failure, failed_phase, wall_s)


def _place_checks(
    run: _Run, T_world_goal: npt.ArrayLike, raising: bool = False
) -> tuple[float, float, _Failed | None]:
    """``(place_error_m, tilt_deg, failure)`` of the released object against its goal pose now.

    The margins of the checks that pass are kept; with ``raising``, a failure is raised.
    """
    T_obj, T_g = object_pose(run.pm), np.asarray(T_world_goal, dtype=float)
    place_err = float(np.linalg.norm(T_obj[:3, 3] - T_g[:3, 3]))
    tilt = _axis_angle_deg(T_obj[:3, 2], T_g[:3, 2])
    found = (
        (checks.tipped(tilt, run.cfg), "tilt", tilt),
        (checks.placed_offset(place_err, run.cfg), "place_error", place_err),
        (checks.touching_after_release(run.touching(run.is_hand)), "touching", float("nan")),
    )
    for reason, check, value in found:
        if reason:
            if raising:
                raise _Failed(reason, check, value)
            return place_err, tilt, _Failed(reason, check, value)
    run.evaluated("tilt", tilt)
    run.evaluated("place_error", place_err)
    return place_err, tilt, None


def _verdict(
    run: _Run,
    placing: bool,
    pours: bool,
    T_world_goal: npt.ArrayLike | None,
    T_world_receiver: npt.ArrayLike | None,
    failure: _Failed | None,
    failed_phase: str,
    wall_s: float,
) -> Execution:
    pm, cfg = run.pm, run.cfg
    nan = float("nan")
    place_err = tilt = nan
    poured = spilled = sp_t = sp_p = nan
    T_obj = object_pose(pm)
    place_failure: _Failed | None = None
    if placing and T_world_goal is not None and failure is None:
        place_err, tilt, place_failure = _place_checks(run, T_world_goal)
    if pm.n_particles:
        P = particle_positions(pm)
        in_rec = np.zeros(pm.n_particles, dtype=bool)
        if T_world_receiver is not None and pm.receiver_cavity is not None:
            T_r = np.asarray(T_world_receiver, dtype=float)
            local = (P - T_r[:3, 3]) @ T_r[:3, :3]
            in_rec = pm.receiver_cavity.contains(local, margin=cfg.particle_radius, above=cfg.particle_radius)
        assert pm.cavity is not None
        local = (P - T_obj[:3, 3]) @ T_obj[:3, :3]
        in_cont = pm.cavity.contains(local, margin=cfg.particle_radius + cfg.particle_margin) & ~in_rec
        out = ~in_rec & ~in_cont
        n = float(pm.n_particles)
        poured = float(np.count_nonzero(in_rec)) / n
        spilled = float(np.count_nonzero(out)) / n
        # Spilled in transport: already out of the container when the pour began (or it never began).
        before = run.out_before_pour if run.out_before_pour is not None else np.ones(pm.n_particles, bool)
        sp_t = float(np.count_nonzero(out & before)) / n
        sp_p = spilled - sp_t
        if pours and failure is None:
            if reason := checks.spilled(poured, cfg):  # a multi-step task poured before it placed
                failure, failed_phase = _Failed(reason, "poured", poured), "settle"
            else:
                run.evaluated("poured", poured)
    if place_failure is not None and failure is None:
        failure, failed_phase = place_failure, "settle"
    if failure is None:
        margin_check, margin = checks.deciding_margin(_success_margins(run))
    else:
        margin_check = failure.check
        margin = checks.failure_margin(failure.check, failure.value, cfg)
    reason = failure.reason if failure is not None else ""
    moving = [p for p in run.phases if p.name not in ("close", "open", "settle")]
    return Execution(
        success=not reason,
        failure_reason=reason,
        failed_phase=failed_phase,
        slip_m=run.slip_m,
        slip_deg=run.slip_deg,
        place_error_m=place_err,
        tilt_deg=tilt,
        poured_fraction=poured,
        spilled_fraction=spilled,
        spilled_transport_fraction=sp_t,
        spilled_tilting_fraction=sp_p,
        grasp_shift_m=run.grasp_shift,
        max_lift_m=run.max_lift,
        max_contact_force_n=run.max_force,
        tracking_error_rad=max((p.tracking_error_rad for p in moving), default=0.0),
        exec_sim_s=float(run.d.time),
        exec_wall_s=wall_s,
        max_object_force_n=run.max_object_force,
        margin=margin,
        margin_check=margin_check,
        phases=tuple(run.phases),
        emptied_tilt_deg=run.emptied_tilt,
    )


def _success_margins(run: _Run) -> dict[str, float]:
    """The margin of every check a successful execution passed (see :mod:`graspbench.sim.checks`).

    The object's motion before closing, the force of arm and hand, and once the hand has closed
    the held object's force and drift (its drop is implied by the drift, whose threshold is
    lower); then the put-downs' and the pour's end states kept by :meth:`_Run.evaluated`.
    """
    out = dict(run.margins)
    measured = {"knock_m": run.knock_m, "knock_deg": run.knock_deg, "contact_force": run.max_force}
    if not math.isnan(run.grasp_shift):  # the hand closed on the object
        measured |= {"object_force": run.max_object_force, "slip_m": run.slip_m, "slip_deg": run.slip_deg}
    for check, value in measured.items():
        out[check] = min(out.get(check, math.inf), checks.margin(check, value, run.cfg))
    return out
