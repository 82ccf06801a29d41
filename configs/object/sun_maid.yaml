# Sun-Maid raisins box.
name: sun_maid
shape: box
size: {x: 0.092, y: 0.041, z: 0.139}
mass: 0.350
rgba: [0.8, 0.1, 0.15, 1.0]
roles: [pick_place]
source: estimate
