# @package _global_
# Table I and II of the paper: 6 objects, 250 random pick-and-place trials each, goal on the table.
name: paper_pick_place
studies:
  - task: pick_place
    variant: on_table
    objects: [master_chef_can, green_plushie, pringles, soft_scrub, sun_maid, yellow_cone]
    receivers: []
