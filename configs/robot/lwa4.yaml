# Schunk LWA4 (7-DOF S-R-S) with a three-finger hand: assets/lwa4_mjcf/lwa4.xml.
name: lwa4
# Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
ready_pos: [0.30, -0.45, 1.10]
