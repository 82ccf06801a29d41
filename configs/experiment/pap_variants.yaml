# @package _global_
# Beyond the paper's table I: the variants of its figure 1 (on top of a box, inside an open box).
name: pap_variants
studies:
  - task: pick_place
    variant: on_box
    objects: [master_chef_can, pringles, sun_maid]
    receivers: []
  - task: pick_place
    variant: in_box
    objects: [master_chef_can, pringles, sun_maid]
    receivers: []
