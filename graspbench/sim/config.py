"""Settings of the physics execution: solver, contacts, hand, timing limits and success thresholds.

Every number the executed verdict depends on lives in :class:`ExecConfig`, so a study can state
(and override) them in one config group. Defaults and their sources:

- Success thresholds follow the peers (``../shared/reference/physics-and-benchmarks.md``): held
  drift ≤ 1 cm and ≤ 10° (issue 11), placed within 2 cm (Isaac Lab Lift, ManiSkill PickCube
  2.5 cm), at rest below 1 cm/s (ManiSkill PlaceSphere), ≥ 90 % of 10 content particles poured
  (RLBench pours 20 drops).
- Joint velocity limits: the public LWA4D URDF (``reference/lwa4d.md``).
- Joint acceleration limits: no public LWA4D figure was found; **assumed** so that each joint
  reaches its URDF speed in 0.5 s (a = 2·v_max), see ``assets/lwa4_mjcf/README.md``.
- Finger torques: Schunk SDH-2 product data as quoted for the hand (proximal 2.1 N·m, distal
  1.4 N·m); no retrievable copy of the datasheet was found, so these are a documented
  **assumption** (see ``assets/lwa4_mjcf/README.md``, section *Physics execution*).
- Contact settings follow MuJoCo's "preventing slip" guidance: elliptic friction cones with a
  raised ``impratio``, condim 4 (torsional friction) on the finger pads; the values were chosen by
  the measurements recorded in ``assets/lwa4_mjcf/README.md``.
- Cost (chosen by measurement, ``scripts/bench_exec.py``): a 5 ms step with ``refsafe`` off keeps
  the contact time constants measured at 4 ms (0.008 s; a 0.01 s clamp would let poured grasps
  slip 1–3 mm more), and the content particles do not collide with each other (half the contact
  rows of a pour; the executed verdicts of the benchmark's plans are unchanged).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from graspbench.errors import ConfigError

GRIPPERS_WITH_EXECUTION: tuple[str, ...] = ("three_finger", "parallel_jaw")
"""Gripper kinds physics execution is set up for (robots with another gripper plan only)."""

LWA4_VELOCITY_LIMITS: tuple[float, ...] = (0.436, 0.436, 0.419, 0.419, 0.436, 1.257, 1.257)
"""Joint speed limits of the LWA4D [rad/s] (public URDF, ipa320/schunk_modular_robotics)."""

LWA4_ACCELERATION_LIMITS: tuple[float, ...] = tuple(round(2.0 * v, 3) for v in LWA4_VELOCITY_LIMITS)
"""Joint acceleration limits [rad/s²]: an assumption (full speed within 0.5 s), no public figure."""

IIWA14_VELOCITY_LIMITS: tuple[float, ...] = (1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562)
"""Joint speed limits of the KUKA LBR iiwa 14 R820 [rad/s] (KUKA data sheet: 85, 85, 100, 75, 130, 135,
135 deg/s). ``robot=iiwa14`` sets them (configs/robot/iiwa14.yaml ``velocity_limits``)."""

IIWA14_ACCELERATION_LIMITS: tuple[float, ...] = tuple(round(2.0 * v, 3) for v in IIWA14_VELOCITY_LIMITS)
"""Joint acceleration limits of the iiwa [rad/s²]: the LWA4's assumption (full speed within 0.5 s);
KUKA publishes none."""

SDH2_TORQUE_PROXIMAL_NM = 2.1
"""Largest torque of an SDH-2 proximal finger joint [N·m] (assumed from the Schunk product data)."""

SDH2_TORQUE_DISTAL_NM = 1.4
"""Largest torque of an SDH-2 distal finger joint [N·m] (assumed from the Schunk product data)."""

INTEGRATORS = ("implicitfast", "implicit", "euler", "rk4")
_POSITIVE = (
    "timestep", "tolerance", "impratio", "finger_torque_proximal", "finger_torque_distal", "finger_kp",
    "close_speed", "squeeze", "stall_speed", "close_timeout_s", "open_s", "settle_timeout_s", "settle_tol",
    "rest_timeout_s", "time_step_traj", "held_drift_m", "held_drift_deg", "drop_distance_m", "knock_m",
    "knock_deg", "place_error_m", "tilt_deg", "rest_speed", "rest_angular_speed", "rest_window_s",
    "particle_radius",
    "sleep_tolerance", "particle_density", "shell_wall", "contact_force_n", "max_sim_s", "freeze_cone_deg",
    "hold_creep_speed", "hold_creep_angular_speed",
)  # fmt: skip
_NON_NEGATIVE = (
    "pour_dwell_s", "particle_settle_s", "particle_margin", "particle_damping", "servo_ki",
    "servo_integral_max", "pour_dwell_min_s", "particle_settle_min_s",
)  # fmt: skip
SOLVERS = ("newton", "cg", "pgs")
REFSAFE_OFF_MIN_STEPS = 1.5
"""Smallest contact time constant, in time steps, accepted with ``refsafe`` off (measured: 1.6 holds
every physics test at a 5 ms step; 1.2 at 6.7 ms lets particles dropped into the receiver through)."""
CONES = ("elliptic", "pyramidal")


@dataclass(frozen=True)
class PerturbConfig:
    """Verdict stability: each executed plan runs ``k`` more times, each under a small perturbation.

    Every perturbed run draws one value of each size below, uniformly within its bounds, from a
    generator seeded by the trial's key and the run's index (see :mod:`graspbench.sim.perturb`),
    so the runs do not depend on the worker or the order of trials; the plans of one trial share
    the perturbation of each index. Sizes of 0 turn a perturbation off.

    Attributes:
        k: Perturbed executions per executed plan (0: none; the records' perturbed columns stay
            missing and the nominal execution is unchanged).
        position_m: Largest offset of the object's start position in the table plane [m] (drawn
            uniformly in the disc of this radius).
        yaw_deg: Largest rotation of the object's start pose about the vertical through its
            origin [deg] (the object keeps standing on its base).
        friction: Largest relative change of every contact's friction coefficients (0.1: a
            factor in [0.9, 1.1] on the friction of every geom, so on every contact's).
        mass: Largest relative change of the object's mass and inertia (0.05: a factor in
            [0.95, 1.05]; content particles keep theirs).
    """

    k: int = 0
    position_m: float = 0.001
    yaw_deg: float = 1.0
    friction: float = 0.10
    mass: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.k, int) or isinstance(self.k, bool) or self.k < 0:
            raise ConfigError(f"execute.perturb.k must be a non-negative integer, got {self.k!r}")
        for name in ("position_m", "yaw_deg", "friction", "mass"):
            _non_negative(f"perturb.{name}", getattr(self, name))
        for name in ("friction", "mass"):
            if getattr(self, name) >= 1.0:
                raise ConfigError(
                    f"execute.perturb.{name} must be below 1 (a relative change that keeps the factor "
                    f"positive), got {getattr(self, name)}"
                )

    @classmethod
    def from_mapping(cls, values: Mapping[str, object]) -> PerturbConfig:
        """Perturbation settings from a config section, refusing unknown keys.

        Raises:
            ConfigError: for an unknown key or a bad value.
        """
        valid = [f.name for f in fields(cls)]
        unknown = sorted(str(k) for k in values if k not in valid)
        if unknown:
            raise ConfigError(
                f"execute.perturb has no setting {', '.join(unknown)}; valid settings are: {', '.join(valid)}"
            )
        return cls(**{str(k): v for k, v in values.items()})  # type: ignore[arg-type]


@dataclass(frozen=True)
class ExecConfig:
    """Physics-execution settings (lengths [m], angles [deg], times [s], forces [N], torques [N·m]).

    Attributes:
        timestep: Simulation time step [s].
        integrator: MuJoCo integrator (implicitfast | implicit | euler | rk4).
        solver: Constraint solver (newton | cg | pgs).
        iterations: Largest number of solver iterations per step.
        ls_iterations: Largest number of line-search iterations per solver iteration.
        tolerance: Solver tolerance (early exit).
        cone: Friction cone (elliptic | pyramidal); impratio > 1 needs elliptic.
        impratio: Ratio of frictional to normal impedance (higher resists slow slip).
        noslip_iterations: Post-solve no-slip iterations while the object is carried (lift,
            transport, pour, home; 0: off). MuJoCo's guidance turns them on when
            measurements need them; they do: without, 15–18 of 28 planned white_cup pours slip
            1–2 cm in the hand while tilting; with 3 (as with 10) 3 of 28 do, at 1.5 times the
            cost of a pour step. Off while the object is put down: pressed onto the table, an
            unslipping grasp stores the arm's push and flings the object when the hand opens
            (soft_scrub by 22 mm).
        refsafe: MuJoCo's safety clamp of every contact time constant to at least two time steps.
            Off, the contacts keep their own time constants down to 1.5 time steps: the pad and
            particle contacts measured at a 4 ms step (0.008 s) stay as stiff at a 5 ms step
            (a clamp to 0.01 s lets the poured grasps slip 1–3 mm more).
        speculative: MuJoCo's speculative contacts: a geom that would cross another within one step
            gets its contact before the impact (no tunnelling of fast particles at a larger step).
        sleep: Let bodies at rest sleep (MuJoCo skips their collisions and dynamics until touched).
        sleep_tolerance: Speed below which a body may fall asleep (MuJoCo's ``sleep_tolerance``).
        pad_friction: Sliding, torsional [m] and rolling [m] friction of the finger pads.
        pad_condim: Contact dimensionality of the pads (4: with torsional friction).
        pad_solref: Contact time constant [s] and damping ratio of the pads.
        pad_solimp: Impedance (d0, dwidth, width [m]) of the pad contacts.
        pad_size: Half sizes of a pad box (thickness, width, length) [m].
        object_friction: Sliding, torsional and rolling friction of the manipulated object.
        object_condim: Contact dimensionality of the object's contacts (4: with torsional
            friction, without which a round-bottomed object set down spinning spins on forever).
            An object whose catalog entry states a ``rolling_friction`` (a soft object) gets
            condim 6 with that rolling friction instead (``graspbench.sim.model.object_contact``).
        finger_torque_proximal: Force limit of the proximal finger actuators [N·m].
        finger_torque_distal: Force limit of the distal finger actuators [N·m].
        finger_kp: Position gain of the finger servos [N·m/rad].
        close_speed: Speed of the closing finger set points [rad/s].
        squeeze: Set point beyond a finger's contact angle once it touches the object [rad].
        stall_speed: Finger joint speed below which a closed finger counts as stalled [rad/s].
        close_timeout_s: Longest closing phase [s] (exec_timeout beyond).
        open_s: Duration of the opening phase [s].
        settle_timeout_s: Longest wait for the arm to reach the end of a segment [s].
        settle_tol: Joint error [rad] within which the arm has reached a segment's end.
        rest_timeout_s: Longest wait for a released object to come to rest [s].
        pour_dwell_s: Time the poured object is held at the pouring pose [s].
        particle_settle_s: Time given to the particles to settle after the pour [s].
        velocity_limits: Joint speed limits of the arm (7 values) [rad/s].
        acceleration_limits: Joint acceleration limits of the arm (7 values) [rad/s²].
        time_step_traj: Sampling period of the timed trajectory fed to the servos [s].
        servo_ki: Integral gain of the arm's position control [1/s] (removes the steady error a
            payload leaves on the position servos; 0 turns it off).
        servo_integral_max: Largest integral correction of a joint set point [rad].
        held_drift_m: Largest drift of the object's position in the hand while held [m].
        held_drift_deg: Largest drift of the object's orientation in the hand while held [deg].
        drop_distance_m: Drift beyond which the object counts as dropped [m].
        knock_m: Largest displacement of the object by the hand before closing [m].
        knock_deg: Largest rotation of the object by the hand before closing [deg].
        place_error_m: Largest distance of the placed object from its goal position [m].
        tilt_deg: Largest tilt of the placed object's axis from its goal axis [deg].
        rest_speed: Speed below which the placed object is at rest [m/s].
        rest_angular_speed: Angular speed below which the placed object is at rest [rad/s].
        rest_window_s: Window over which the rest speeds are measured, as the object's change of
            pose over the window divided by its length [s]: sub-millimetre contact chatter does
            not count as motion. (The 0.2–0.35 rad/s once read as green_plushie's chatter at a
            standstill was the rigid model rolling round on its faceted bottom; its rolling
            friction stops that, see ``results/ablation_plushie_rolling/``.)
        pour_fraction: Smallest fraction of the particles that must end in the receiver.
        n_particles: Content particles of a poured object (0: none).
        particle_radius: Radius of a content particle [m].
        particle_density: Density of the particles [kg/m³].
        particle_friction: Sliding, torsional and rolling friction of the particles. Grains that
            do not roll stay in a container tilted less than atan μ past the horizontal: μ = 0.3
            (dry grains on plastic) runs out past 16.7°, below the least pouring tilt (20°);
            with μ = 0.5 (26.6°) the content of most planned pours stayed in the container.
        particle_margin: Contact margin of the particles (early contact against tunnelling) [m].
        particle_solref: Contact time constant [s] and damping ratio of the particles (stiff, so
            that a falling particle stops within a thin wall).
        particle_solimp: Impedance (d0, dwidth, width [m]) of the particle contacts.
        particle_condim: Contact dimensionality of the particles: 3, 4, 6 (default 3: with
            friction, a granular content) or 1 (frictionless: it runs out at any downward slope,
            but sloshes out of a receiver it is poured into).
        particle_collisions: Particles collide with each other; without, each particle touches
            only the containers and the table (a content whose grains pass through one another:
            about half the contact rows of a pour, see ``assets/lwa4_mjcf/README.md``).
        particle_rotation: Particles rotate (a free joint each); without, they only translate
            (three slide joints each: half the degrees of freedom, sliding grains that never roll).
        particle_damping: Viscous damping of each particle's motion [N·s/m] (drag of the content).
        shell_wall: Wall thickness of the hollow shell given to a closed poured object [m].
        contact_force_n: Largest force of arm or hand (per contact), or of the held object (summed
            over its contacts with one body), on table, torso, fixture or receiver [N].
        max_sim_s: Largest simulated time of one execution [s] (exec_timeout beyond).
        freeze_content: While the poured object is carried to its pre-pour pose (lift and
            transport) with its axis within ``freeze_cone_deg`` of the vertical, its content is
            frozen in place: the particles leave the simulation (no contacts, held still, asleep)
            and their mass rides with the container's body where they lay, until the tilt begins
            (or the container leaves the cone), when they are put back where the container
            carried them, moving with it (:mod:`graspbench.sim.particles`). Off (the default):
            the content is simulated throughout. On, 4 of 546 pours of the paper's conditions
            ended otherwise in their transport (``results/ablation_exec_levers/``): frozen, the
            content cannot slide to the low side as the container leans towards the pour, and a
            grasp near its limit then held or slipped otherwise.
        freeze_cone_deg: Largest angle [deg] of the container's axis from the vertical with its
            content frozen (the planner's transport cone, ``planner.transport_cone_deg``).
        smooth_pour: The tilt and the untilt are each timed as one smooth pass through their
            planned samples (shape-preserving interpolation, at rest at both ends only:
            :func:`~graspbench.sim.timing.time_parameterize` with ``corner_deg=None``). Off: the
            arm stops at every corner of them above 3° as on every other segment.
        rest_ends_waits: The dwell at the pouring pose and the content's settling at the end of a
            pour end as soon as the content is at rest (every particle's change of position over
            ``rest_window_s``, divided by it, below ``rest_speed``) and, during the dwell, the
            held object still in the hand (below ``hold_creep_speed`` and
            ``hold_creep_angular_speed``), once ``pour_dwell_min_s`` / ``particle_settle_min_s``
            have passed; they last ``pour_dwell_s`` / ``particle_settle_s`` at most. Off: they
            last exactly those.
        pour_dwell_min_s: Shortest dwell at the pouring pose with ``rest_ends_waits`` [s] (at most
            ``pour_dwell_s``).
        particle_settle_min_s: Shortest settling of the content with ``rest_ends_waits`` [s] (at
            most ``particle_settle_s``).
        hold_creep_speed: Drift speed of the held object in the hand below which it is still,
            measured over ``rest_window_s`` [m/s].
        hold_creep_angular_speed: Angular drift speed of the held object in the hand below which
            it is still [rad/s].
        perturb: Verdict stability: further executions of every plan under small physical
            perturbations (:class:`PerturbConfig`; off by default).
        place_stop: A guarded put-down: the arm stops lowering the held object (phase ``place``)
            at the first control interval in which the support carries the object's weight (its
            push on the support, summed over its contacts with one body, exceeds the weight of
            the object and its content), holds the configuration it has reached and opens the hand
            there, as a robot that feels the contact does. Off (the default, the paper's
            protocol): the put-down descends the planned distance, pressing an object that sits
            lower in the hand than planned into the support. ``robot=panda`` turns it on
            (``configs/robot/panda.yaml``, ``results/ablation_panda_grip/``).
    """

    timestep: float = 0.005
    integrator: str = "implicitfast"
    solver: str = "newton"
    iterations: int = 30
    ls_iterations: int = 10
    tolerance: float = 1e-6
    cone: str = "elliptic"
    impratio: float = 10.0
    noslip_iterations: int = 3
    refsafe: bool = False
    speculative: bool = False
    sleep: bool = True
    sleep_tolerance: float = 1e-3
    pad_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    pad_condim: int = 4
    pad_solref: tuple[float, float] = (0.008, 1.0)
    pad_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    pad_size: tuple[float, float, float] = (0.003, 0.006, 0.020)
    object_friction: tuple[float, float, float] = (0.8, 0.005, 0.0001)
    object_condim: int = 4
    finger_torque_proximal: float = SDH2_TORQUE_PROXIMAL_NM
    finger_torque_distal: float = SDH2_TORQUE_DISTAL_NM
    finger_kp: float = 20.0
    close_speed: float = 1.0
    squeeze: float = 0.15
    stall_speed: float = 0.02
    close_timeout_s: float = 3.0
    open_s: float = 0.6
    settle_timeout_s: float = 2.0
    settle_tol: float = 0.01
    rest_timeout_s: float = 3.0
    pour_dwell_s: float = 2.0
    particle_settle_s: float = 1.0
    velocity_limits: tuple[float, ...] = LWA4_VELOCITY_LIMITS
    acceleration_limits: tuple[float, ...] = LWA4_ACCELERATION_LIMITS
    time_step_traj: float = 0.02
    servo_ki: float = 5.0
    servo_integral_max: float = 0.05
    held_drift_m: float = 0.01
    held_drift_deg: float = 10.0
    drop_distance_m: float = 0.05
    knock_m: float = 0.01
    knock_deg: float = 5.0
    place_error_m: float = 0.02
    tilt_deg: float = 10.0
    rest_speed: float = 0.01
    rest_angular_speed: float = 0.1
    rest_window_s: float = 0.2
    pour_fraction: float = 0.9
    n_particles: int = 10
    particle_radius: float = 0.006
    particle_density: float = 1000.0
    particle_friction: tuple[float, float, float] = (0.3, 0.005, 0.0001)
    particle_margin: float = 0.001
    particle_solref: tuple[float, float] = (0.008, 1.0)
    particle_solimp: tuple[float, float, float] = (0.95, 0.99, 0.001)
    particle_condim: int = 3
    particle_collisions: bool = False
    particle_rotation: bool = False
    particle_damping: float = 0.002
    shell_wall: float = 0.004
    contact_force_n: float = 30.0
    max_sim_s: float = 120.0
    freeze_content: bool = False
    freeze_cone_deg: float = 30.0
    smooth_pour: bool = True
    rest_ends_waits: bool = True
    pour_dwell_min_s: float = 0.5
    particle_settle_min_s: float = 0.2
    hold_creep_speed: float = 0.001
    hold_creep_angular_speed: float = 0.01
    perturb: PerturbConfig = field(default_factory=PerturbConfig)
    place_stop: bool = False

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, list):  # configs may hand in lists: store tuples (hashable, frozen)
                object.__setattr__(self, f.name, tuple(v))
        if isinstance(self.perturb, Mapping):  # a config section
            object.__setattr__(self, "perturb", PerturbConfig.from_mapping(self.perturb))
        if not isinstance(self.perturb, PerturbConfig):
            raise ConfigError(f"execute.perturb must be perturbation settings, got {self.perturb!r}")
        _choice("integrator", self.integrator, INTEGRATORS)
        _choice("solver", self.solver, SOLVERS)
        _choice("cone", self.cone, CONES)
        for name in _POSITIVE:
            _positive(name, getattr(self, name))
        for name in _NON_NEGATIVE:
            _non_negative(name, getattr(self, name))
        for name in (
            "refsafe", "speculative", "sleep", "particle_collisions", "particle_rotation", "freeze_content",
            "smooth_pour", "rest_ends_waits", "place_stop",
        ):  # fmt: skip
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"execute.{name} must be true or false, got {getattr(self, name)!r}")
        for name in ("iterations", "ls_iterations"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) <= 0:
                raise ConfigError(f"execute.{name} must be a positive integer, got {getattr(self, name)!r}")
        for name in ("noslip_iterations", "n_particles"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 0:
                raise ConfigError(
                    f"execute.{name} must be a non-negative integer, got {getattr(self, name)!r}"
                )
        if self.timestep > 0.01:
            raise ConfigError(f"execute.timestep must be at most 0.01 s, got {self.timestep}")
        if self.time_step_traj < self.timestep:
            raise ConfigError(
                f"execute.time_step_traj ({self.time_step_traj}) must not be below execute.timestep "
                f"({self.timestep})"
            )
        steps = self.time_step_traj / self.timestep
        if abs(steps - round(steps)) > 1e-6:
            raise ConfigError(
                f"execute.time_step_traj ({self.time_step_traj}) must be a whole number of time steps "
                f"({self.timestep}): the arm's set points change between steps"
            )
        if self.rest_window_s < self.time_step_traj:
            raise ConfigError(
                f"execute.rest_window_s ({self.rest_window_s}) must not be below execute.time_step_traj "
                f"({self.time_step_traj})"
            )
        if self.freeze_cone_deg > 90.0:
            raise ConfigError(f"execute.freeze_cone_deg must be in (0, 90], got {self.freeze_cone_deg}")
        if self.cone == "pyramidal" and self.impratio > 1.0:
            raise ConfigError("execute.impratio > 1 needs execute.cone = elliptic (MuJoCo's guidance)")
        for name in ("pad_condim", "object_condim", "particle_condim"):
            if getattr(self, name) not in (1, 3, 4, 6):
                raise ConfigError(f"execute.{name} must be one of 1, 3, 4, 6, got {getattr(self, name)}")
        if not 0.0 < self.pour_fraction <= 1.0:
            raise ConfigError(f"execute.pour_fraction must be in (0, 1], got {self.pour_fraction}")
        if self.drop_distance_m <= self.held_drift_m:
            raise ConfigError(
                f"execute.drop_distance_m ({self.drop_distance_m}) must exceed execute.held_drift_m "
                f"({self.held_drift_m})"
            )
        _vector("pad_friction", self.pad_friction, 3)
        _vector("object_friction", self.object_friction, 3)
        _vector("particle_friction", self.particle_friction, 3)
        _vector("pad_solref", self.pad_solref, 2)
        _vector("particle_solref", self.particle_solref, 2)
        _vector("pad_size", self.pad_size, 3)
        _vector("velocity_limits", self.velocity_limits, 7)
        _vector("acceleration_limits", self.acceleration_limits, 7)
        for name in ("pad_solimp", "particle_solimp"):
            d0, d1, _ = (float(x) for x in _vector(name, getattr(self, name), 3))
            if not (0.0 < d0 < 1.0 and 0.0 < d1 < 1.0):
                raise ConfigError(f"execute.{name} impedances must be in (0, 1), got {getattr(self, name)}")
        least, words = (2.0, "2 times") if self.refsafe else (REFSAFE_OFF_MIN_STEPS, "1.5 times")
        for name in ("pad_solref", "particle_solref"):
            if getattr(self, name)[0] < least * self.timestep * (1.0 - 1e-9):
                raise ConfigError(
                    f"execute.{name} time constant ({getattr(self, name)[0]}) must be at least {words} the "
                    f"time step ({self.timestep})" + ("" if self.refsafe else " with execute.refsafe off")
                )

    @property
    def solver_enum(self) -> int:
        """MuJoCo's solver enum value."""
        import mujoco

        return int({"newton": mujoco.mjtSolver.mjSOL_NEWTON, "cg": mujoco.mjtSolver.mjSOL_CG,
                    "pgs": mujoco.mjtSolver.mjSOL_PGS}[self.solver])  # fmt: skip


def _choice(name: str, value: object, valid: tuple[str, ...]) -> None:
    if value not in valid:
        raise ConfigError(f"execute.{name} {value!r} is not valid; valid values are: {', '.join(valid)}")


def _positive(name: str, value: object) -> None:
    if (
        not isinstance(value, int | float)
        or isinstance(value, bool)
        or not math.isfinite(value)
        or value <= 0
    ):
        raise ConfigError(f"execute.{name} must be a positive number, got {value!r}")


def _non_negative(name: str, value: object) -> None:
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value) or value < 0:
        raise ConfigError(f"execute.{name} must be a non-negative number, got {value!r}")


def _vector(name: str, value: object, n: int) -> tuple[float, ...]:
    if not isinstance(value, tuple) or len(value) != n:
        raise ConfigError(f"execute.{name} must be {n} numbers, got {value!r}")
    for v in value:
        _positive(name, v)
    return value


def exec_overrides(items: Iterable[str]) -> dict[str, Any]:
    """``key=value`` items (each value read as YAML) as checked :class:`ExecConfig` overrides.

    For scripts that run executions under other settings (``--setting timestep=0.001 ...``).

    Raises:
        ConfigError: an item without ``=``, an unknown field or a bad value, in one line.
    """
    import yaml

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"execution settings take key=value items, got {item!r}")
        out[key.strip()] = yaml.safe_load(value)
    try:
        ExecConfig(**out)
    except (ConfigError, TypeError) as e:  # a bad value, or an unknown field
        raise ConfigError(
            f"bad execution settings {out}: {str(e).splitlines()[0]} (valid: the fields of ExecConfig)"
        ) from None
    return out
