# Red plate (YCB 029), pouring receiver; flat-bottom diameter estimated.
name: red_plate
shape: plate
size: {diameter: 0.258, height: 0.024, bottom_diameter: 0.155, wall_thickness: 0.004, bottom_thickness: 0.004}
mass: 0.279
rgba: [0.85, 0.1, 0.1, 1.0]
roles: [receiver]
source: YCB table (Calli et al. 2015); bottom diameter and thicknesses estimate
