# Red bowl (YCB 024), pouring receiver; foot diameter estimated.
name: red_bowl
shape: bowl
size: {diameter: 0.159, height: 0.053, bottom_diameter: 0.080, wall_thickness: 0.004, bottom_thickness: 0.005}
mass: 0.147
rgba: [0.85, 0.1, 0.1, 1.0]
roles: [receiver]
source: YCB table (Calli et al. 2015); foot diameter and thicknesses estimate
