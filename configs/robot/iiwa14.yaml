# @package _global_
# KUKA LBR iiwa 14 R820 (7-DOF S-R-S) with the same three-finger hand: assets/iiwa14_mjcf/iiwa14.xml.
robot:
  name: iiwa14
  # Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
  ready_pos: [0.30, -0.45, 1.10]
# The arm's own limits for the executed trajectories (with execute=none these are dropped):
# speeds from KUKA's data sheet (85, 85, 100, 75, 130, 135, 135 deg/s); accelerations are an
# assumption, full speed within 0.5 s, as for the LWA4 (KUKA publishes none).
execute:
  velocity_limits: [1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562]
  acceleration_limits: [2.967, 2.967, 3.491, 2.618, 4.538, 4.712, 4.712]
