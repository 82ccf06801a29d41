# Execute every successful plan in MuJoCo physics and judge it by the object's end state (the
# executed verdict, beside the planned one). Units: lengths [m], angles [deg], times [s], forces [N].
#
# The verdict's thresholds are stated here (defaults from the peers: ManiSkill, Isaac Lab, RLBench;
# issue 11). Every other field of graspbench.sim.config.ExecConfig (time step, solver, contacts,
# finger torques, joint limits, content particles, ...) keeps its documented default there and is
# overridden the same way: execute.timestep=0.002, execute.n_particles=20, execute.impratio=20.
# `graspbench --cfg job` prints them all. execute.perturb.k=5 runs each plan 5 more times under small
# perturbations (verdict stability; +experiment=verdict_stability).
# Execution levers of a pour (results/ablation_exec_levers/): on by default, execute.smooth_pour (tilt and
# untilt timed as one pass through their samples, no stop at each corner) and execute.rest_ends_waits (the
# dwell and the content's settling end once it is at rest); =false turns one off. Off by default,
# execute.freeze_content (the content frozen in the container while carried upright to the pour): it
# changed 4 of 546 executed verdicts there.
# The put-down: execute.place_stop (a guarded put-down that stops once the support carries the held object)
# is the robot file's place_stop unless set here: off for the LWA4 and the iiwa (the paper's protocol, the
# arm descends the planned distance), on for the Panda (results/ablation_panda_grip/).
held_drift_m: 0.01           # object's drift in the hand while carried (lift, transport, pour, home) -> exec_slip
held_drift_deg: 10.0
drop_distance_m: 0.05        # drift beyond which the object counts as dropped -> exec_drop
knock_m: 0.01                # object moved by the hand before closing -> exec_knocked
knock_deg: 5.0
place_error_m: 0.02          # released object from its goal position -> exec_place_offset
tilt_deg: 10.0               # released object's axis from its goal axis -> exec_tipped
rest_speed: 0.01             # [m/s] the placed object must come to rest below these speeds
rest_angular_speed: 0.1      # [rad/s]
pour_fraction: 0.9           # share of the content particles that must end in the receiver -> exec_spill
contact_force_n: 30.0        # arm/hand or the held object pushing table, torso, fixture, receiver -> exec_collision
max_sim_s: 120.0             # simulated-time budget of one execution -> exec_timeout
