# Soft Scrub cleanser bottle (YCB 021): mass from the YCB table, body size approximate, neck estimated.
name: soft_scrub
shape: bottle
size: {x: 0.098, y: 0.065, z: 0.250, neck_diameter: 0.035, neck_height: 0.030, shoulder_height: 0.040,
       section_exponent: 0.6}
mass: 1.131
rgba: [0.95, 0.95, 0.85, 1.0]
roles: [pick_place, poured]
source: YCB table (mass); size approximate, neck estimate
