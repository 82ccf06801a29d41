# Pringles can (YCB 001); poured from its top.
name: pringles
shape: cylinder
size: {diameter: 0.075, height: 0.250}
mass: 0.205
rgba: [0.85, 0.15, 0.1, 1.0]
roles: [pick_place, poured]
source: YCB table (Calli et al. 2015)
