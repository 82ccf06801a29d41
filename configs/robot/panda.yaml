# Franka Emika Panda (7-DOF, offset elbow, non-spherical wrist) with the Franka hand (parallel jaws).
# Keys: graspbench/robot/description.py. Sources: assets/panda_mjcf/README.md.
name: panda
# Arm and hand in one file: kinematics, ranges, masses and servos from MuJoCo Menagerie's panda.xml.
mjcf: panda_mjcf/panda.xml
gripper_mjcf: null
attach_site: null
arm_joints: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
grasp_site: grasp_site          # between the finger pads, 0.1034 m beyond the flange (Franka's TCP)
gripper: parallel_jaw
ik: panda                       # analytic IK over joint 7 (He & Liu, 2021)
# Joint speeds [rad/s]: Franka's published limits (Panda datasheet, "Robot and interface specifications"):
# 2.175 rad/s for joints 1-4, 2.61 rad/s for joints 5-7.
velocity_limits: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]
# Joint accelerations [rad/s^2]: MoveIt's Panda configuration (panda_moveit_config joint_limits.yaml), a
# quarter of Franka's published 15, 7.5, 10, 12.5, 15, 20, 20; at Franka's own the simulated arm's
# wrist servos (12 N m) saturate and the hand knocks the object on the approach (measured, 2 trials).
acceleration_limits: [3.75, 1.875, 2.5, 3.125, 3.75, 5.0, 5.0]
# Grip force [N]: the Franka hand's continuous force, 70 N (Franka Emika, Panda datasheet).
gripper_force: [70.0]
# Preshape opening beyond the object's width [m]: 2.5 mm each side, 25 times the Panda's pose
# repeatability (+-0.1 mm, Panda datasheet); the hand opens 83 mm (the finger joints' 2 x 40 mm stroke,
# Menagerie's panda.xml, plus the 3 mm pad gap), so a 75 mm pringles can still fits (0.03 fits only 53 mm).
grasp_margin: 0.005
# Guarded put-down: the arm stops lowering the held object once the table carries its weight, and opens
# there (execute.place_stop). The Franka hand's object settles a few mm lower in the jaws than planned,
# and a put-down that descends the planned distance presses it into the table (results/ablation_panda_grip/);
# a real Panda put-down stops at the contact it senses (its external-force estimate).
place_stop: true
# Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
ready_pos: [0.30, -0.45, 1.10]
