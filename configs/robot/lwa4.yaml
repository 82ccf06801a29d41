# Schunk LWA4 (7-DOF S-R-S) with graspbench's three-finger hand: the paper's robot.
# Keys: graspbench/robot/description.py. Sources: assets/lwa4_mjcf/README.md.
name: lwa4
# The arm with the hand inline (the model the paper's studies were run on).
mjcf: lwa4_mjcf/lwa4.xml
gripper_mjcf: null
attach_site: null
arm_joints: [joint1, joint2, joint3, joint4, joint5, joint6, joint7]
grasp_site: grasp_site          # 0.15 m beyond the palm along the approach axis
gripper: three_finger
ik: srs                         # analytic S-R-S over the arm angle psi (the paper's m_a)
# Joint speeds [rad/s]: the public LWA4D URDF (ipa320/schunk_modular_robotics; reference/lwa4d.md).
velocity_limits: [0.436, 0.436, 0.419, 0.419, 0.436, 1.257, 1.257]
# Joint accelerations [rad/s^2]: no public figure; assumed full speed within 0.5 s (a = 2 v_max).
acceleration_limits: [0.872, 0.872, 0.838, 0.838, 0.872, 2.514, 2.514]
# Finger joint torque limits [N m], proximal and distal: Schunk SDH-2 product data as quoted for the
# hand (2.1, 1.4); no retrievable copy of the datasheet was found, so an assumption.
gripper_force: [2.1, 1.4]
# Preshape opening beyond the object's width [m]: graspbench's choice for the three-finger hand, whose
# 0.14 m opening leaves room for 1.5 cm each side on every paper object (the studies of results/ use it).
grasp_margin: 0.03
# Put-down as planned (the paper's protocol): the arm descends the planned distance (execute.place_stop).
place_stop: false
# Hand position [m] of the ready (home) posture, hand pointing down; every task starts and ends there.
ready_pos: [0.30, -0.45, 1.10]
