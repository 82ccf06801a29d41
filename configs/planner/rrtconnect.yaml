# OMPL RRTConnect in joint space (the default: fast and bidirectional).
name: RRTConnect
time_limit_s: 30.0         # wall-time safety cap of a segment [s]; max_checks is the budget
max_checks: 40000           # planning budget of a segment: validity checks (a count: reproducible)
simplify: true
simplify_checks: 2000        # validity checks spent shortcutting the OMPL path (a count, not a clock: reproducible)
simplify_time_s: 10.0        # safety cap of the shortcutting [s]
resolution: 0.005          # OMPL motion-check resolution (fraction of the joint-space extent, ~0.07 rad)
validate_step_rad: 0.02
pregrasp_distance: 0.10
lift_height: 0.10
psi_step_deg: 10.0
max_goal_configs: 8
pour_tilt_deg: 0.0          # extra tilt beyond the pouring pose [deg] (0: the paper's task)
return_home: true
