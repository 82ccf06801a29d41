# French's mustard bottle (YCB 006), poured in the physical demo; neck estimated.
name: mustard
shape: bottle
size: {x: 0.050, y: 0.085, z: 0.175, neck_diameter: 0.025, neck_height: 0.025, shoulder_height: 0.030,
       section_exponent: 0.6}
mass: 0.603
rgba: [0.95, 0.85, 0.1, 1.0]
roles: [poured]
source: YCB table (Calli et al. 2015); neck estimate
