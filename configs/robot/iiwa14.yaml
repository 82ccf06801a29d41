# KUKA LBR iiwa 14 R820 (7-DOF S-R-S) with the same three-finger hand: assets/iiwa14_mjcf/iiwa14.xml.
# Planning only for now: physics execution is set up for the LWA4 (use execute=none).
name: iiwa14
# Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
ready_pos: [0.30, -0.45, 1.10]
