# The paper's workcell: the right arm of a torso, a table in front (lengths [m], angles [rad]).
mount_pos: [0.0, -0.10, 1.02]
mount_rpy: [-1.5707963267948966, 0.0, 3.141592653589793]
table_center: [0.60, -0.20]
table_size: [0.70, 1.20]
table_height: 0.72
table_thickness: 0.04
torso_center: [-0.06, 0.0, 0.60]
torso_half_extents: [0.09, 0.09, 0.56]
box_half_extents: [0.10, 0.10, 0.075]
open_box_inner: [0.13, 0.13, 0.06]
open_box_wall: 0.01
clearance: 0.002
