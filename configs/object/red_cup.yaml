# Red open cup, pouring receiver.
name: red_cup
shape: cup
size: {diameter: 0.090, height: 0.080, wall_thickness: 0.003, bottom_thickness: 0.004}
mass: 0.050
rgba: [0.85, 0.1, 0.1, 1.0]
roles: [receiver]
source: estimate (size and mass)
