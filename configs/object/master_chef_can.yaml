# Master Chef coffee can (YCB 002).
name: master_chef_can
shape: cylinder
size: {diameter: 0.102, height: 0.139}
mass: 0.414
rgba: [0.2, 0.3, 0.8, 1.0]
roles: [pick_place]
source: YCB table (Calli et al. 2015)
