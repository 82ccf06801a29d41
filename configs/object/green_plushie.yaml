# Green plush toy modelled as a soft superquadric (flattened top and bottom).
name: green_plushie
shape: superquadric
size: {x: 0.110, y: 0.110, z: 0.115, e1: 0.8, e2: 1.0}
mass: 0.080
rgba: [0.25, 0.7, 0.25, 1.0]
roles: [pick_place]
source: estimate
