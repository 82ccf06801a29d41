# OMPL RRT* (asymptotically optimal; uses its whole time budget): RRTConnect's other settings.
defaults:
  - rrtconnect
  - _self_

name: RRTstar
