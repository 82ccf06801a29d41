# Cheez-It cracker box (YCB 003).
name: cheezit
shape: box
size: {x: 0.060, y: 0.158, z: 0.210}
mass: 0.411
rgba: [0.9, 0.25, 0.1, 1.0]
roles: [pick_place]
source: YCB table (Calli et al. 2015)
