# Yellow cone (solid tapered cylinder).
name: yellow_cone
shape: cone
size: {bottom_diameter: 0.110, top_diameter: 0.030, height: 0.180}
mass: 0.150
rgba: [0.95, 0.8, 0.1, 1.0]
roles: [pick_place]
source: estimate
