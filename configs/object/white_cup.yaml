# White tapered cup, poured (compare YCB 025 mug: 80 mm x 82 mm).
name: white_cup
shape: cup
size: {diameter: 0.080, bottom_diameter: 0.060, height: 0.090, wall_thickness: 0.003, bottom_thickness: 0.004}
mass: 0.120
rgba: [0.95, 0.95, 0.95, 1.0]
roles: [poured]
source: estimate
