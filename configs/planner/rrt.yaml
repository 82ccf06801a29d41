# OMPL RRT, the planner of the paper: RRTConnect's settings with a larger budget.
defaults:
  - rrtconnect
  - _self_

name: RRT
time_limit_s: 60.0         # wall-time safety cap of a segment [s]; max_checks is the budget
max_checks: 80000           # planning budget of a segment: validity checks (a count: reproducible)
