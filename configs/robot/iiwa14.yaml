# KUKA LBR iiwa 14 R820 (7-DOF S-R-S) with the LWA4's three-finger hand.
# Keys: graspbench/robot/description.py. Sources: assets/iiwa14_mjcf/README.md.
name: iiwa14
# The arm alone; the hand is attached at its flange with MjSpec.attach.
mjcf: iiwa14_mjcf/iiwa14.xml
gripper_mjcf: three_finger_hand_mjcf/hand.xml
attach_site: attachment_site
arm_joints: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
grasp_site: grasp_site          # 0.15 m beyond the flange along the approach axis
gripper: three_finger
ik: srs                         # analytic S-R-S over the arm angle psi
# Joint speeds [rad/s]: KUKA's data sheet, 85, 85, 100, 75, 130, 135, 135 deg/s.
velocity_limits: [1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562]
# Joint accelerations [rad/s^2]: KUKA publishes none; the LWA4's assumption, full speed within 0.5 s.
acceleration_limits: [2.967, 2.967, 3.491, 2.618, 4.538, 4.712, 4.712]
# Finger joint torque limits [N m], proximal and distal: the same hand as the LWA4's (SDH-2, assumed).
gripper_force: [2.1, 1.4]
# Preshape opening beyond the object's width [m]: the same hand as the LWA4's, the same margin.
grasp_margin: 0.03
# Put-down as planned (the paper's protocol): the arm descends the planned distance (execute.place_stop).
place_stop: false
# Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
ready_pos: [0.30, -0.45, 1.10]
